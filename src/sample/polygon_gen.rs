//! Convex polygon particles with their vertices on random ellipses (docs/theory.md §7.2, eqs. 4–12), and
//! drawing them class by class until each class's area budget is met (§1, eqs. 1–3).

use crate::geom::{signed_area, Vec2};
use crate::rng::SeedTree;
use crate::sample::grading::SizeClass;
use rand::RngExt;
use rand_pcg::Pcg64;
use std::f64::consts::{FRAC_PI_6, TAU};

/// Shape parameters of the polygon generator.
#[derive(Clone, Debug)]
pub struct ShapeParams {
    /// Range of the number of sides `n`, inclusive (drawn uniformly); see [`side_range`] for
    /// how values below 3 or a reversed range are read.
    pub sides: (u32, u32),
    /// Least ellipticity `e ∈ (0, 1]`: the semi-axes satisfy `b/a ≥ e` (eq. 6).
    pub min_ellipticity: f64,
    /// Angle-increment jitter `δ ∈ [0, 1)` of eq. 7.
    pub angle_jitter: f64,
}

/// One polygon particle, generated at the origin.
///
/// Its drawn parameters `b`, `alpha`, `beta` and `sides` are kept for the tests, which check the
/// vertices against them; the generation itself only needs `a`, `local` and `area`.
#[derive(Clone, Debug)]
#[cfg_attr(not(test), allow(dead_code))]
pub struct Particle {
    /// Index into the class list the particle was drawn for.
    pub class: u32,
    /// Semi-major axis `a` (eq. 5); the circumscribed circle about the ellipse centre has `R = a`.
    pub a: f64,
    /// Semi-minor axis `b` (eq. 6), `e·a ≤ b ≤ a`.
    pub b: f64,
    /// Phase `α ∈ [0, π/6]` of the first vertex (eq. 9).
    pub alpha: f64,
    /// Rotation `β ∈ [0, 2π)` of the ellipse (eq. 11).
    pub beta: f64,
    /// Number of sides `n`.
    pub sides: u32,
    /// Counter-clockwise vertices, full size, about the ellipse centre `(0, 0)`, rotated by `β`
    /// (eqs. 10–11; the shift to the centre, eq. 12, is the placement's).
    pub local: Vec<Vec2>,
    /// Polygon area (shoelace formula of `local`), `> 0`.
    pub area: f64,
}

/// Smallest admitted value of the raw increment factor `1 + (2U − 1)δ` of eq. 7. It only matters
/// for `δ > 0.9999`, and keeps consecutive vertices far enough apart that the computed polygon is
/// strictly convex (a turn of three vertices scales with the cube of the increment).
const MIN_INCREMENT_FACTOR: f64 = 1e-4;

/// The inclusive side-count range actually used: `lo = max(3, sides.0)`, `hi = max(lo, sides.1)`.
pub fn side_range(shape: &ShapeParams) -> (u32, u32) {
    let lo = shape.sides.0.max(3);
    (lo, shape.sides.1.max(lo))
}

/// `e` clamped into `(0, 1]` (a non-finite or non-positive value is read as 1, a circle-like
/// ellipse), and `δ` clamped into `[0, 1)`.
fn clamped(shape: &ShapeParams) -> (f64, f64) {
    let e = shape.min_ellipticity;
    let e = if e > 0.0 && e.is_finite() {
        e.min(1.0)
    } else {
        1.0
    };
    let d = shape.angle_jitter;
    let d = if d > 0.0 {
        d.min(1.0 - MIN_INCREMENT_FACTOR)
    } else {
        0.0
    };
    (e, d)
}

/// Normalised parametric angle increments `θ_1 … θ_n` (eqs. 7–8):
/// `θ̄_k = 2π(1 + (2U_k − 1)δ)/n`, `θ_k = θ̄_k · 2π / Σ_j θ̄_j`, so `Σ θ_k = 2π`.
fn increments(rng: &mut Pcg64, n: u32, delta: f64) -> Vec<f64> {
    let raw: Vec<f64> = (0..n)
        .map(|_| {
            let u: f64 = rng.random();
            let f = (1.0 + (2.0 * u - 1.0) * delta).max(MIN_INCREMENT_FACTOR);
            TAU * f / n as f64
        })
        .collect();
    let sum: f64 = raw.iter().sum();
    raw.iter().map(|t| t * TAU / sum).collect()
}

/// One polygon on a random ellipse, for the class of circumscribed radii `[r1, r2]`
/// (`R1 = d_min/2`, `R2 = d_max/2`).
///
/// Draws, in this order, from `rng` (each `U` uniform in `[0, 1)`):
/// * `a = R1 + (R2 − R1) U` (eq. 5);
/// * `b = e·a + a(1 − e) U`, i.e. `b/a = e + (1 − e)U ∈ [e, 1)` (eq. 6);
/// * `n` uniform in the side range (**Decision**, `docs/decisions.md`);
/// * `n` raw increments `θ̄_k = 2π(1 + (2U − 1)δ)/n` (eq. 7), normalised to sum `2π` (eq. 8);
/// * `α` uniform in `[0, π/6]`; the vertex parameters are `θ̃_k = α + Σ_{i≤k} θ_i` (eq. 9) for
///   `k = 1 … n`; since `θ̃_n = α + 2π`, the vertex `k = n` is stored first, at parameter `α`;
/// * `β` uniform in `[0, 2π)`.
///
/// Vertex `k` is `(a cos θ̃_k, b sin θ̃_k)` (eq. 10), rotated by `β`:
/// `x = x̂ cos β − ŷ sin β`, `y = x̂ sin β + ŷ cos β` (eq. 11). The parameters increase, so the
/// polygon is counter-clockwise, and points taken in order on an ellipse form a convex polygon.
/// Its area is the shoelace area of the stored vertices (analytically `½ab Σ sin θ_k`).
pub fn polygon_on_ellipse(
    rng: &mut Pcg64,
    class: u32,
    r1: f64,
    r2: f64,
    shape: &ShapeParams,
) -> Particle {
    let (e, delta) = clamped(shape);
    let (lo, hi) = side_range(shape);
    let a = r1 + (r2 - r1) * rng.random::<f64>();
    let ratio = (e + (1.0 - e) * rng.random::<f64>()).min(1.0);
    let b = a * ratio;
    let n: u32 = rng.random_range(lo..=hi);
    let theta = increments(rng, n, delta);
    let alpha = FRAC_PI_6 * rng.random::<f64>();
    let beta = TAU * rng.random::<f64>();
    let (sb, cb) = beta.sin_cos();
    let mut local = Vec::with_capacity(n as usize);
    let mut t = alpha;
    for th in theta.iter().take(n as usize) {
        let (s, c) = t.sin_cos();
        let (x, y) = (a * c, b * s);
        local.push([x * cb - y * sb, x * sb + y * cb]);
        t += th;
    }
    let area = signed_area(&local);
    Particle {
        class,
        a,
        b,
        alpha,
        beta,
        sides: n,
        local,
        area,
    }
}

/// Draws the particles of a sample, class by class (classes given coarsest first, as
/// [`crate::sample::grading::prepare_classes`] returns them).
///
/// Class `i` has the budget `V_i = w_i · A_solid` (eqs. 1–3) plus the signed carry `c` of the
/// classes before it. Candidates are drawn for the class while its remainder
/// `r = V_i + c − (area kept so far)` is positive:
/// * a candidate of area `S ≤ r` is kept and drawing goes on;
/// * a candidate with `S > r` ends the class; it is kept only if that brings the class area closer
///   to its budget than stopping would, i.e. iff `S − r < r`.
///
/// The signed remainder becomes the next class's carry. At the end of a class `|r| ≤ S/2` of its
/// last candidate, so the total area is within half a (finest-class) particle of `A_solid`.
/// A class whose `V_i + c` is below half its smallest particle gets no particle (the carry goes
/// on), and `A_solid ≤ 0` (or non-finite) gives no particles. The particle count is about
/// `Σ_i w_i A_solid / E[S_i]` ([`expected_particle_area`]); bounding it is the caller's job.
///
/// **Decision** (randomness): candidate number `k` (a global counter over all classes) is drawn
/// from `tree.stream("polygon", k)`; a rejected last candidate uses up its stream, so that the next
/// class's first particle is not drawn from the same, conditioned, numbers. Kept particles are thus
/// numbered consecutively but their stream index may be larger by the number of rejected
/// candidates before them (at most one per class).
pub fn draw_particles(
    classes: &[SizeClass],
    solid_area: f64,
    shape: &ShapeParams,
    tree: &SeedTree,
) -> Vec<Particle> {
    let mut out = Vec::new();
    if !(solid_area > 0.0 && solid_area.is_finite()) {
        return out;
    }
    let mut k: u64 = 0;
    let mut carry = 0.0;
    for (ci, c) in classes.iter().enumerate() {
        let (r1, r2) = (0.5 * c.d_min, 0.5 * c.d_max);
        let budget = c.fraction * solid_area + carry;
        let mut achieved = 0.0;
        while budget - achieved > 0.0 {
            let remaining = budget - achieved;
            let p = polygon_on_ellipse(&mut tree.stream("polygon", k), ci as u32, r1, r2, shape);
            k += 1;
            if p.area.is_nan() || p.area <= 0.0 {
                // degenerate class (zero size): nothing can fill it
                break;
            }
            if p.area <= remaining {
                achieved += p.area;
                out.push(p);
            } else {
                if p.area - remaining < remaining {
                    achieved += p.area;
                    out.push(p);
                }
                break;
            }
        }
        carry = budget - achieved;
    }
    out
}

/// Mean `E[½ Σ_k sin θ_k]` over side counts and normalised increments (eqs. 7–8), estimated from a
/// fixed sample of 4096 draws (stream `"expected_area"`, seed 0), so it is deterministic.
fn mean_unit_polygon_factor(shape: &ShapeParams) -> f64 {
    let (_, delta) = clamped(shape);
    let (lo, hi) = side_range(shape);
    let mut rng = SeedTree::new(0).stream("expected_area", 0);
    const N: usize = 4096;
    let mut s = 0.0;
    for _ in 0..N {
        let n: u32 = rng.random_range(lo..=hi);
        s += 0.5
            * increments(&mut rng, n, delta)
                .iter()
                .map(|t| t.sin())
                .sum::<f64>();
    }
    s / N as f64
}

/// Expected polygon area of a class with circumscribed radii `[r1, r2]`.
///
/// A polygon inscribed in the ellipse at parameters `θ̃_k` is the affine image (`x̂ = a cos`,
/// `ŷ = b sin`) of a polygon inscribed in the unit circle, so its area is `S = ab · ½ Σ sin θ_k`.
/// `a`, `b/a` and the increments are independent, hence
/// `E[S] = E[a²] · E[b/a] · E[½ Σ sin θ_k]` with `E[a²] = (R1² + R1R2 + R2²)/3` (eq. 5) and
/// `E[b/a] = (1 + e)/2` (eq. 6); the last factor (`½ n sin(2π/n)` averaged over `n` when `δ = 0`)
/// is estimated from a fixed sample (see the source). Used to estimate particle counts.
pub fn expected_particle_area(r1: f64, r2: f64, shape: &ShapeParams) -> f64 {
    let (e, _) = clamped(shape);
    let ea2 = (r1 * r1 + r1 * r2 + r2 * r2) / 3.0;
    ea2 * 0.5 * (1.0 + e) * mean_unit_polygon_factor(shape)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::is_convex_ccw;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    pub(crate) fn paper_classes() -> Vec<SizeClass> {
        let c = |d_min, d_max, fraction| SizeClass {
            d_min,
            d_max,
            fraction,
        };
        vec![
            c(0.04, 0.06, 0.35),
            c(0.02, 0.04, 0.35),
            c(0.005, 0.02, 0.30),
        ]
    }
    pub(crate) fn paper_shape() -> ShapeParams {
        ShapeParams {
            sides: (5, 10),
            min_ellipticity: 0.5,
            angle_jitter: 0.5,
        }
    }

    /// Asserts every invariant of one generated polygon.
    fn check_polygon(p: &Particle, r1: f64, r2: f64, shape: &ShapeParams) {
        let e = shape.min_ellipticity;
        assert!(
            p.a >= r1 && p.a <= r2.max(r1),
            "a = {} not in [{r1}, {r2}]",
            p.a
        );
        assert!(
            p.b <= p.a && p.b / p.a >= e * (1.0 - 1e-15),
            "b/a = {} < e = {e}",
            p.b / p.a
        );
        assert!(p.sides >= shape.sides.0 && p.sides <= shape.sides.1);
        assert_eq!(p.local.len(), p.sides as usize);
        assert!((0.0..=PI / 6.0).contains(&p.alpha));
        assert!((0.0..2.0 * PI).contains(&p.beta));
        assert!(is_convex_ccw(&p.local), "not convex CCW: {:?}", p.local);
        assert!(p.area > 0.0 && p.area == signed_area(&p.local));
        let (s, c) = p.beta.sin_cos();
        for v in &p.local {
            let (x, y) = (v[0] * c + v[1] * s, -v[0] * s + v[1] * c);
            let q = (x / p.a).powi(2) + (y / p.b).powi(2);
            assert!((q - 1.0).abs() < 1e-12, "vertex off its ellipse: {q}");
        }
        // the first vertex is the one at parameter α (near the end of the major axis)
        let (x, y) = (
            p.local[0][0] * c + p.local[0][1] * s,
            -p.local[0][0] * s + p.local[0][1] * c,
        );
        assert!(((y / p.b).atan2(x / p.a) - p.alpha).abs() < 1e-9);
        // analytic area ½ab Σ sin θ_k
        assert!(p.area <= PI * p.a * p.b * (1.0 + 1e-12));
    }

    proptest! {
        #![proptest_config(ProptestConfig {
        // fixed seed, no regression files: the same cases on every run and in CI
        rng_seed: proptest::test_runner::RngSeed::Fixed(400),
        failure_persistence: None,
        ..ProptestConfig::with_cases(400)
    })]
        #[test]
        fn polygons_are_convex_ccw_on_their_ellipse(
            seed in any::<u64>(), idx in 0u64..1000,
            r1 in 1e-4f64..0.05, dr in 0.0f64..0.05,
            lo in 3u32..12, dn in 0u32..8,
            e in 0.05f64..=1.0, delta in prop_oneof![Just(0.0), 0.0f64..0.999, Just(0.9999999)],
        ) {
            let shape = ShapeParams { sides: (lo, lo + dn), min_ellipticity: e, angle_jitter: delta };
            let mut rng = SeedTree::new(seed).stream("polygon", idx);
            let p = polygon_on_ellipse(&mut rng, 2, r1, r1 + dr, &shape);
            prop_assert_eq!(p.class, 2);
            check_polygon(&p, r1, r1 + dr, &shape);
        }
    }

    #[test]
    fn many_paper_polygons_are_valid_and_reproducible() {
        let shape = paper_shape();
        let tree = SeedTree::new(11);
        for k in 0..5000 {
            let p = polygon_on_ellipse(&mut tree.stream("polygon", k), 0, 0.01, 0.03, &shape);
            check_polygon(&p, 0.01, 0.03, &shape);
        }
        let p = polygon_on_ellipse(&mut tree.stream("polygon", 7), 0, 0.01, 0.03, &shape);
        let q = polygon_on_ellipse(&mut tree.stream("polygon", 7), 0, 0.01, 0.03, &shape);
        assert_eq!(p.local, q.local);
    }

    #[test]
    fn no_jitter_circle_gives_regular_polygon() {
        let shape = ShapeParams {
            sides: (6, 6),
            min_ellipticity: 1.0,
            angle_jitter: 0.0,
        };
        let mut rng = SeedTree::new(1).stream("polygon", 0);
        let p = polygon_on_ellipse(&mut rng, 0, 0.02, 0.02, &shape);
        assert_eq!((p.a, p.b, p.sides), (0.02, 0.02, 6));
        let exact = 0.5 * 6.0 * 0.02f64.powi(2) * (PI / 3.0).sin();
        assert!((p.area - exact).abs() < 1e-15);
        // degenerate, reversed or too-small side ranges never panic
        let odd = ShapeParams {
            sides: (9, 2),
            min_ellipticity: 0.0,
            angle_jitter: 1.0,
        };
        let p = polygon_on_ellipse(&mut rng, 0, 0.01, 0.02, &odd);
        assert_eq!(p.sides, 9);
        assert!(is_convex_ccw(&p.local));
    }

    /// Achieved area per class of a drawn sample.
    fn class_areas(ps: &[Particle], n_classes: usize) -> Vec<f64> {
        let mut s = vec![0.0; n_classes];
        for p in ps {
            s[p.class as usize] += p.area;
        }
        s
    }

    #[test]
    fn paper_grading_fractions_and_total() {
        let (classes, shape) = (paper_classes(), paper_shape());
        let solid = 0.85 * 0.30 * 0.60;
        let ps = draw_particles(&classes, solid, &shape, &SeedTree::new(2015));
        assert!(ps.len() > 300, "{} particles", ps.len());
        assert!(ps.windows(2).all(|w| w[0].class <= w[1].class));
        let areas = class_areas(&ps, 3);
        for (c, s) in classes.iter().zip(&areas) {
            assert!(
                (s / solid - c.fraction).abs() < 0.01,
                "{} vs {}",
                s / solid,
                c.fraction
            );
        }
        let total: f64 = areas.iter().sum();
        let largest = ps.iter().map(|p| p.area).fold(0.0, f64::max);
        assert!((total - solid).abs() <= 0.5 * largest);
        // in fact within half of a particle of the finest class
        assert!((total - solid).abs() <= 0.5 * PI * 0.01f64.powi(2));
        let again = draw_particles(&classes, solid, &shape, &SeedTree::new(2015));
        assert_eq!(again.len(), ps.len());
        assert!(again.iter().zip(&ps).all(|(a, b)| a.local == b.local));
        // expected count from expected_particle_area is close to the drawn count
        let est: f64 = classes
            .iter()
            .map(|c| {
                c.fraction * solid / expected_particle_area(c.d_min / 2.0, c.d_max / 2.0, &shape)
            })
            .sum();
        assert!(
            (est / ps.len() as f64 - 1.0).abs() < 0.1,
            "estimate {est} vs {}",
            ps.len()
        );
    }

    #[test]
    fn expected_area_matches_sample_mean() {
        let shape = paper_shape();
        let tree = SeedTree::new(5);
        let n = 20_000;
        let mean: f64 = (0..n)
            .map(|k| polygon_on_ellipse(&mut tree.stream("polygon", k), 0, 0.01, 0.03, &shape).area)
            .sum::<f64>()
            / n as f64;
        let est = expected_particle_area(0.01, 0.03, &shape);
        assert!(
            (mean / est - 1.0).abs() < 0.01,
            "mean {mean} vs expected {est}"
        );
    }

    #[test]
    fn empty_or_zero_budgets_give_no_particles() {
        let shape = paper_shape();
        let t = SeedTree::new(1);
        assert!(draw_particles(&paper_classes(), 0.0, &shape, &t).is_empty());
        assert!(draw_particles(&paper_classes(), f64::NAN, &shape, &t).is_empty());
        assert!(draw_particles(&[], 1.0, &shape, &t).is_empty());
        // a budget far below half the smallest particle: nothing drawn
        assert!(draw_particles(&paper_classes(), 1e-9, &shape, &t).is_empty());
    }

    proptest! {
        #![proptest_config(ProptestConfig {
        // fixed seed, no regression files: the same cases on every run and in CI
        rng_seed: proptest::test_runner::RngSeed::Fixed(24),
        failure_persistence: None,
        ..ProptestConfig::with_cases(24)
    })]
        #[test]
        fn random_gradings_meet_class_budgets(
            seed in any::<u64>(),
            raw in proptest::collection::vec((0.002f64..0.05, 0.1f64..1.5, 0.05f64..1.0), 1..5),
            e in 0.3f64..=1.0, delta in 0.0f64..0.9,
            count in 260.0f64..600.0,
        ) {
            let shape = ShapeParams { sides: (4, 9), min_ellipticity: e, angle_jitter: delta };
            let wsum: f64 = raw.iter().map(|r| r.2).sum();
            let mut classes: Vec<SizeClass> = raw.iter()
                .map(|&(d, w, f)| SizeClass { d_min: d, d_max: d * (1.0 + w), fraction: f / wsum })
                .collect();
            classes.sort_by(|x, y| y.d_max.total_cmp(&x.d_max));
            // solid area chosen for about `count` particles
            let inv: f64 = classes.iter()
                .map(|c| c.fraction / expected_particle_area(c.d_min / 2.0, c.d_max / 2.0, &shape))
                .sum();
            let solid = count / inv;
            let smax: Vec<f64> = classes.iter().map(|c| PI * (c.d_max / 2.0).powi(2)).collect();
            // the carry from a coarser class (up to half its largest particle) can eat a finer
            // class's whole budget; the particle count below only holds when it cannot
            prop_assume!((1..classes.len())
                .all(|i| classes[i].fraction * solid >= 2.0 * smax[i - 1]));
            let ps = draw_particles(&classes, solid, &shape, &SeedTree::new(seed));
            prop_assert!(ps.len() >= 200, "{} particles", ps.len());
            let areas = class_areas(&ps, classes.len());
            for i in 0..classes.len() {
                let prev = if i > 0 { smax[i - 1] } else { 0.0 };
                let dev = (areas[i] - classes[i].fraction * solid).abs();
                prop_assert!(dev <= 0.5 * (prev + smax[i]), "class {}: deviation {}", i, dev);
            }
            let total: f64 = areas.iter().sum();
            prop_assert!((total - solid).abs() <= 0.5 * smax[classes.len() - 1]);
        }
    }
}
