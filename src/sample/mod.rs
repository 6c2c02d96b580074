//! Sample generation (docs/theory.md §7, eqs. 1–21 of the paper).
//!
//! The pipeline, all pure functions:
//!
//! 1. `grading` — a grading curve or a list of size classes → size classes with area fractions
//!    `w_i`, coarsest first, fines below `d_min_cut` removed and redistributed; the solid area of
//!    class `i` is `V_i = w_i (1 − n) W H` (eqs. 1–3).
//! 2. `polygon_gen` — convex polygons with vertices on random ellipses (eqs. 4–12), drawn class
//!    by class until every class's area budget is met.
//! 3. `placement` — the circumscribed circles, shrunk by `ω`, are placed one by one at uniform
//!    random positions without overlap (shrunken Monte-Carlo placement, eq. 13).
//! 4. `inflate` — porosity `n0` of the shrunken sample (eq. 14), inflation factor
//!    `λ = √((1 − n)/(1 − n0))` (eq. 20) and scaling `x' = x_O + λ (x − x_O)` (eq. 21).
//!
//! Before any of it, [`cost`] estimates the particles and triangles of the case from its keys and
//! refuses a case beyond the documented limits.

pub mod cost;
pub(crate) mod grading;
pub(crate) mod inflate;
pub(crate) mod placement;
pub(crate) mod polygon_gen;

/// The paper-like grading used by the tests: three classes 40–60, 20–40, 5–20 mm (35/35/30 %),
/// 5–10 sides, e = 0.5, δ = 0.5.
#[cfg(test)]
pub(crate) fn paper_like() -> ([grading::SizeClass; 3], polygon_gen::ShapeParams) {
    let c = |d_min, d_max, fraction| grading::SizeClass {
        d_min,
        d_max,
        fraction,
    };
    (
        [
            c(0.04, 0.06, 0.35),
            c(0.02, 0.04, 0.35),
            c(0.005, 0.02, 0.30),
        ],
        polygon_gen::ShapeParams {
            sides: (5, 10),
            min_ellipticity: 0.5,
            angle_jitter: 0.5,
        },
    )
}
