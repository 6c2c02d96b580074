//! The statistics of one quantity over the replicas that have it: mean, sample standard
//! deviation (n − 1) and standard error of the mean.

use serde::Serialize;

/// `{ "mean", "sd", "se", "n" }` of one quantity.
///
/// With `n` values x₁ … xₙ (summed in the order given, which the collector makes seed order):
/// mean = Σxᵢ / n, sd = √(Σ(xᵢ − mean)² / (n − 1)), se = sd / √n. The mean needs n ≥ 1, the
/// spread n ≥ 2; below that they are `None` (`null` in JSON, empty in CSV).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stat {
    pub mean: Option<f64>,
    pub sd: Option<f64>,
    pub se: Option<f64>,
    pub n: usize,
}

impl Stat {
    /// The statistics of the values that are present (the `None`s are replicas without the
    /// quantity and do not count in `n`).
    pub fn of(values: impl IntoIterator<Item = Option<f64>>) -> Stat {
        let xs: Vec<f64> = values.into_iter().flatten().collect();
        let n = xs.len();
        if n == 0 {
            return Stat {
                mean: None,
                sd: None,
                se: None,
                n,
            };
        }
        let mean = xs.iter().sum::<f64>() / n as f64;
        let (sd, se) = if n >= 2 {
            // two passes: the deviations from the mean, not Σx² − n·mean², which cancels badly
            let ss: f64 = xs.iter().map(|x| (x - mean) * (x - mean)).sum();
            let sd = (ss / (n - 1) as f64).sqrt();
            (Some(sd), Some(sd / (n as f64).sqrt()))
        } else {
            (None, None)
        };
        Stat {
            mean: Some(mean),
            sd,
            se,
            n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Stat;

    fn close(a: Option<f64>, b: f64) {
        let a = a.expect("a value");
        assert!((a - b).abs() <= 1e-15 * b.abs(), "{a} vs {b}");
    }

    #[test]
    fn four_values_by_hand() {
        // 1, 2, 3, 4: mean 2.5; squared deviations 2.25 + 0.25 + 0.25 + 2.25 = 5;
        // sd = √(5/3) = 1.2909944487358056; se = sd/√4 = 0.6454972243679028
        let s = Stat::of([1.0, 2.0, 3.0, 4.0].map(Some));
        assert_eq!(s.n, 4);
        close(s.mean, 2.5);
        close(s.sd, 1.2909944487358056);
        close(s.se, 0.6454972243679028);
    }

    #[test]
    fn missing_values_do_not_count() {
        // 10 and 14 (two replicas lack the quantity): mean 12, sd = √((4 + 4)/1) = 2.8284271247461903,
        // se = sd/√2 = 2
        let s = Stat::of([Some(10.0), None, Some(14.0), None]);
        assert_eq!(s.n, 2);
        close(s.mean, 12.0);
        close(s.sd, 2.8284271247461903);
        close(s.se, 2.0);
    }

    #[test]
    fn one_value_has_a_mean_but_no_spread_and_none_has_nothing() {
        let s = Stat::of([Some(3.5)]);
        assert_eq!((s.mean, s.sd, s.se, s.n), (Some(3.5), None, None, 1));
        let s = Stat::of([None, None]);
        assert_eq!((s.mean, s.sd, s.se, s.n), (None, None, None, 0));
    }

    #[test]
    fn large_offset_does_not_cancel() {
        // 1e9 + {1, 2, 3}: sd exactly 1 (the one-pass formula loses it)
        let s = Stat::of([1e9 + 1.0, 1e9 + 2.0, 1e9 + 3.0].map(Some));
        close(s.mean, 1e9 + 2.0);
        close(s.sd, 1.0);
        close(s.se, 1.0 / 3f64.sqrt());
    }
}
