//! The ensemble's stress–strain curve: at each strain of a grid, the replicas' stresses
//! (interpolated as in [`super::curve::stress_at`]) summarised as a [`Stat`], so that the mean
//! curve and its band mean ± SE can be drawn and tabulated (`NAME_curve.csv`, `NAME.png`).

use super::curve;
use super::{Replica, Stat};

/// Grid points of the band.
pub const POINTS: usize = 201;

/// The band over the strains 0 … ε_max, where ε_max is the smallest of the replicas' largest
/// strains (so that every replica with a curve counts at every point), at [`POINTS`] equal
/// steps. Empty when no replica has a curve that reaches beyond zero strain.
pub fn band(replicas: &[Replica]) -> Vec<(f64, Stat)> {
    let curves: Vec<&[(f64, f64)]> = replicas
        .iter()
        .map(|r| &r.curve[..])
        .filter(|c| !c.is_empty())
        .collect();
    let reach = curves
        .iter()
        .map(|c| c.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max))
        .fold(f64::INFINITY, f64::min);
    if curves.is_empty() || !(reach.is_finite() && reach > 0.0) {
        return Vec::new();
    }
    (0..POINTS)
        .map(|i| {
            let e = reach * i as f64 / (POINTS - 1) as f64;
            (e, Stat::of(curves.iter().map(|c| curve::stress_at(c, e))))
        })
        .collect()
}

/// `NAME_curve.csv`: `strain,mean,sd,se,n`, one row per grid point; empty fields where a
/// statistic is undefined (n < 2 for sd and se).
pub fn to_csv(band: &[(f64, Stat)]) -> String {
    let num = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x:e}"));
    let mut out = String::from("strain,mean,sd,se,n\n");
    for (e, s) in band {
        out.push_str(&format!(
            "{e:e},{},{},{},{}\n",
            num(s.mean),
            num(s.sd),
            num(s.se),
            s.n
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn replica(seed: u64, slope: f64, reach: f64) -> Replica {
        Replica {
            seed,
            folder: format!("seed_{seed:04}"),
            values: Vec::new(),
            curve: (0..=10)
                .map(|i| (reach * i as f64 / 10.0, slope * reach * i as f64 / 10.0))
                .collect(),
        }
    }

    #[test]
    fn the_band_spans_the_shortest_curve_with_the_replicas_statistics() {
        let reps = [
            replica(1, 1e9, 0.02),
            replica(2, 3e9, 0.01),
            replica(3, 2e9, 0.03),
        ];
        let b = band(&reps);
        assert_eq!(b.len(), POINTS);
        assert_eq!(b.last().unwrap().0, 0.01);
        // at 1 %: stresses 1e7, 3e7, 2e7: mean 2e7, sd 1e7, se 1e7/√3
        let s = b.last().unwrap().1;
        assert_eq!(s.n, 3);
        assert!((s.mean.unwrap() - 2e7).abs() < 1e-6 * 2e7, "{s:?}");
        assert!((s.sd.unwrap() - 1e7).abs() < 1e-6 * 1e7, "{s:?}");
        assert!(
            (s.se.unwrap() - 1e7 / 3f64.sqrt()).abs() < 1e-6 * 1e7,
            "{s:?}"
        );
        let csv = to_csv(&b);
        assert!(
            csv.starts_with("strain,mean,sd,se,n\n0e0,0e0,0e0,0e0,3\n"),
            "{csv}"
        );
        assert_eq!(csv.lines().count(), 1 + POINTS);
    }

    #[test]
    fn no_curve_no_band() {
        let mut r = replica(1, 1e9, 0.02);
        r.curve.clear();
        assert!(band(&[r]).is_empty());
        assert!(band(&[]).is_empty());
    }
}
