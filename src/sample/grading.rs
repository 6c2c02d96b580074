//! Grading → size classes with area fractions (docs/theory.md §7.1, eqs. 1–3).
//!
//! A size class `i` is a diameter range `[d_min, d_max]` (what a pair of sieves gives) with a mass
//! fraction `w_i`; with one density for all particles the mass fraction is an area fraction, so the
//! solid area of class `i` in a box `W × H` of porosity `n` is (eqs. 1–3)
//!
//! ```text
//! V = W·H,        A_solid = (1 − n) V,        V_i = w_i (1 − n) V,        Σ w_i = 1.
//! ```
//!
//! Classes are handed on coarsest first: particles are drawn from the coarsest class to the finest
//! (see [`crate::sample::polygon_gen::draw_particles`]).

/// One size class: particle diameters in `[d_min, d_max]` (m) and its area (= mass) fraction `w_i`.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeClass {
    pub d_min: f64,
    pub d_max: f64,
    pub fraction: f64,
}

/// Classes ready for drawing: sorted coarsest first, fines below `d_min_cut` removed, fractions
/// normalised to `Σ w_i = 1`.
///
/// * Sorting is by `d_max` descending (ties: `d_min` descending), stable.
/// * If `d_min_cut > 0`: a class with `d_max ≤ d_min_cut` is removed; a class straddling the cut
///   (`d_min < d_min_cut < d_max`) becomes `[d_min_cut, d_max]` and keeps the part of its fraction
///   proportional to the remaining diameter range (sizes are uniform in diameter inside a class):
///   `w' = w (d_max − d_min_cut)/(d_max − d_min)`.
/// * The removed fraction is given to the remaining classes in proportion to their fractions, i.e.
///   `w_i ← w_i / Σ_j w_j` — so the fractions sum to 1 (to rounding) also when the input did not.
/// * Classes with zero fraction are dropped. If nothing remains the result is empty.
pub fn prepare_classes(classes: &[SizeClass], d_min_cut: f64) -> Vec<SizeClass> {
    let mut out: Vec<SizeClass> = classes
        .iter()
        .filter_map(|c| {
            if d_min_cut > 0.0 && c.d_min < d_min_cut {
                if c.d_max <= d_min_cut {
                    return None;
                }
                let keep = (c.d_max - d_min_cut) / (c.d_max - c.d_min);
                return Some(SizeClass {
                    d_min: d_min_cut,
                    d_max: c.d_max,
                    fraction: c.fraction * keep,
                });
            }
            Some(c.clone())
        })
        .filter(|c| c.fraction > 0.0)
        .collect();
    out.sort_by(|x, y| {
        y.d_max
            .total_cmp(&x.d_max)
            .then_with(|| y.d_min.total_cmp(&x.d_min))
    });
    let total: f64 = out.iter().map(|c| c.fraction).sum();
    if total > 0.0 && total.is_finite() {
        for c in &mut out {
            c.fraction /= total;
        }
    } else {
        out.clear();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn sc(d_min: f64, d_max: f64, fraction: f64) -> SizeClass {
        SizeClass {
            d_min,
            d_max,
            fraction,
        }
    }

    #[test]
    fn prepare_sorts_and_cuts_straddling_class() {
        let c = [
            sc(0.002, 0.01, 0.2),
            sc(0.04, 0.06, 0.4),
            sc(0.001, 0.002, 0.1),
            sc(0.01, 0.04, 0.3),
        ];
        let p = prepare_classes(&c, 0.005);
        assert_eq!(p.len(), 3);
        assert_eq!((p[0].d_min, p[0].d_max), (0.04, 0.06));
        assert_eq!((p[1].d_min, p[1].d_max), (0.01, 0.04));
        assert_eq!((p[2].d_min, p[2].d_max), (0.005, 0.01));
        // straddling class keeps (0.01−0.005)/(0.01−0.002) = 5/8 of 0.2 = 0.125
        let total = 0.4 + 0.3 + 0.125;
        assert!((p[0].fraction - 0.4 / total).abs() < 1e-12);
        assert!((p[1].fraction - 0.3 / total).abs() < 1e-12);
        assert!((p[2].fraction - 0.125 / total).abs() < 1e-12);
        let s: f64 = p.iter().map(|c| c.fraction).sum();
        assert!((s - 1.0).abs() < 1e-12);
        // no cut: only sorted
        let q = prepare_classes(&c, 0.0);
        assert_eq!(q.len(), 4);
        assert!(q.windows(2).all(|w| w[0].d_max >= w[1].d_max));
        // cut above everything: empty, no panic
        assert!(prepare_classes(&c, 1.0).is_empty());
    }

    proptest! {
        #[test]
        fn prepare_fractions_sum_to_one(
            raw in proptest::collection::vec((0.001f64..0.1, 0.0001f64..0.05, 0.01f64..1.0), 1..12),
            cut in prop_oneof![Just(0.0), 0.0f64..0.08],
        ) {
            let s: f64 = raw.iter().map(|r| r.2).sum();
            let c: Vec<SizeClass> = raw.iter().map(|&(lo, w, f)| sc(lo, lo + w, f / s)).collect();
            let p = prepare_classes(&c, cut);
            prop_assert!(p.windows(2).all(|w| w[0].d_max >= w[1].d_max));
            for q in &p {
                prop_assert!(q.d_min < q.d_max && q.fraction > 0.0);
                prop_assert!(cut <= 0.0 || q.d_min >= cut);
            }
            if !p.is_empty() {
                let t: f64 = p.iter().map(|c| c.fraction).sum();
                prop_assert!((t - 1.0).abs() < 1e-12);
            }
            // classes wholly above the cut keep their relative proportions
            let kept: Vec<&SizeClass> = c.iter().filter(|q| q.d_min >= cut).collect();
            if kept.len() >= 2 {
                let find = |q: &SizeClass| p.iter().find(|r| **r == SizeClass { fraction: r.fraction, ..q.clone() }).map(|r| r.fraction);
                if let (Some(f0), Some(f1)) = (find(kept[0]), find(kept[1])) {
                    prop_assert!((f0 / f1 - kept[0].fraction / kept[1].fraction).abs() < 1e-9 * (kept[0].fraction / kept[1].fraction));
                }
            }
        }
    }
}
