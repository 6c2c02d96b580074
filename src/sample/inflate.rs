//! Inflation of the shrunken sample to the target porosity (docs/theory.md §7.4, eqs. 14–21).
//!
//! After placement the particles are still shrunk by `ω`; their total area is `Σ S_old`. Scaling
//! every particle about its own circle centre by `λ` multiplies its area by `λ²`, so the porosity
//! after inflation is `n = 1 − λ² Σ S_old / A`, which gives `λ` (eq. 20) from the porosity `n0`
//! of the shrunken sample (eq. 14). Computing `λ` from `n0` (rather than `λ = 1/ω`) makes the final
//! porosity exact even though the drawn solid area only approximates `(1 − n) A`.

use crate::geom::Vec2;

/// Porosity of a 2-D sample (eq. 14): `n0 = 1 − Σ S / (W·H)`, with `solid_area = Σ S` and
/// `box_area = W·H` (unit thickness). A non-positive box area gives a non-finite result.
pub fn porosity(solid_area: f64, box_area: f64) -> f64 {
    1.0 - solid_area / box_area
}

/// Radius (length) factor of the inflation (eq. 20): `λ = √((1 − n)/(1 − n0))`, where `n` is the
/// target porosity and `n0` the porosity of the shrunken sample. Then `λ² (1 − n0) = 1 − n`.
/// With `n0 ≥ 1` (no solid) the result is infinite or NaN; callers check `n0 < 1`.
pub fn inflation_factor(n_target: f64, n0: f64) -> f64 {
    ((1.0 - n_target) / (1.0 - n0)).sqrt()
}

/// Scales points about a centre, in place (eq. 21): `x' = x_O + λ (x − x_O)`,
/// `y' = y_O + λ (y − y_O)`, with `centre = (x_O, y_O)` and `factor = λ`.
pub fn scale_about(points: &mut [Vec2], centre: Vec2, factor: f64) {
    for p in points {
        p[0] = centre[0] + factor * (p[0] - centre[0]);
        p[1] = centre[1] + factor * (p[1] - centre[1]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::signed_area;
    use crate::rng::SeedTree;
    use crate::sample::placement::place;
    use crate::sample::polygon_gen::draw_particles;

    #[test]
    fn formulas() {
        assert!((porosity(0.5, 2.0) - 0.75).abs() < 1e-15);
        let n0 = porosity(0.85 * 0.04, 1.0);
        let lam = inflation_factor(0.15, n0);
        assert!((lam - 5.0).abs() < 1e-12); // ω = 0.2 exactly ⇒ λ = 1/ω
        assert!((lam * lam * (1.0 - n0) - 0.85).abs() < 1e-12);
        let mut p = [[1.0, 2.0], [3.0, -1.0]];
        scale_about(&mut p, [1.0, 1.0], 2.0);
        assert_eq!(p, [[1.0, 3.0], [5.0, -3.0]]);
    }

    #[test]
    fn inflated_sample_has_target_porosity() {
        let (w, h, n, omega) = (0.30, 0.60, 0.15, 0.2);
        let (classes, shape) = crate::sample::paper_like();
        let tree = SeedTree::new(42);
        let ps = draw_particles(&classes, (1.0 - n) * w * h, &shape, &tree);
        let radii: Vec<f64> = ps.iter().map(|p| omega * p.a).collect();
        let centres = place(&radii, w, h, 10_000, &tree).unwrap();
        // shrunken polygons at their centres (eq. 12–13), area × ω²
        let mut polys: Vec<Vec<Vec2>> = ps
            .iter()
            .zip(&centres)
            .map(|(p, o)| {
                let mut v: Vec<Vec2> = p.local.iter().map(|q| [q[0] + o[0], q[1] + o[1]]).collect();
                scale_about(&mut v, *o, omega);
                v
            })
            .collect();
        let s_old: f64 = polys.iter().map(|v| signed_area(v)).sum();
        let s_direct: f64 = ps.iter().map(|p| p.area * omega * omega).sum();
        assert!((s_old / s_direct - 1.0).abs() < 1e-12);
        let n0 = porosity(s_old, w * h);
        let lam = inflation_factor(n, n0);
        assert!((lam * omega - 1.0).abs() < 0.01, "λω = {}", lam * omega);
        for (v, o) in polys.iter_mut().zip(&centres) {
            scale_about(v, *o, lam);
        }
        let s_new: f64 = polys.iter().map(|v| signed_area(v)).sum();
        let target = (1.0 - n) * w * h;
        assert!((s_new / target - 1.0).abs() < 1e-9, "{s_new} vs {target}");
        assert!((porosity(s_new, w * h) - n).abs() < 1e-9);
    }
}
