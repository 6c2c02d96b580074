//! Shrunken Monte-Carlo placement (docs/theory.md §7.3, eq. 13).
//!
//! Every particle is represented by its circumscribed circle, already shrunk by `ω`
//! (radius `ω R`). The circles are placed one by one, in the given order, at uniformly random
//! centres `(x_O, y_O)`; a trial is accepted when the circle lies wholly inside the box
//! `[0, W] × [0, H]` and overlaps no circle accepted before:
//!
//! ```text
//! r ≤ x_O ≤ W − r,   r ≤ y_O ≤ H − r,   |O − O_j|² ≥ (r + r_j)²  for every accepted j.
//! ```
//!
//! Touching circles (equality) do not overlap. Centres are drawn as `x_O = r + (W − 2r) U`,
//! `y_O = r + (H − 2r) U`, so nearly every trial is inside; the inside test is still made exactly.

use crate::geom::Vec2;
use crate::rng::SeedTree;
use rand::RngExt;

/// Particle `index` (position in the input order) could not be placed in `trials` trials.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacementFailure {
    pub index: usize,
    pub trials: u64,
}

/// A uniform grid of cells of side `cell ≥ 2 r_max`; each accepted circle is registered (singly
/// linked list, `head` per cell, `next` per circle) in the cell of its centre. Two overlapping
/// circles have centre distance `< r_i + r_j ≤ 2 r_max < cell`, so their cells differ by at most one
/// in each direction and the 3 × 3 neighbourhood of a trial centre holds every possible overlap:
/// the test is exact.
struct Grid {
    cell: f64,
    nx: usize,
    ny: usize,
    head: Vec<u32>,
    next: Vec<u32>,
}

const EMPTY: u32 = u32::MAX;
/// At most this many cells along a side; the cell grows instead (still exact, only slower).
const MAX_CELLS_PER_SIDE: f64 = 1.0e6;

impl Grid {
    fn new(r_max: f64, width: f64, height: f64, n: usize) -> Grid {
        // 2 r_max, enlarged by 1e-6 so that rounding in x / cell can never put two overlapping
        // circles two cells apart; at least √(W H / n) and max(W, H)/10⁶ to bound the cell count.
        let cell = (2.0 * r_max * (1.0 + 1e-6))
            .max((width * height / n.max(1) as f64).sqrt())
            .max(width.max(height) / MAX_CELLS_PER_SIDE);
        let nx = ((width / cell).ceil() as usize).max(1);
        let ny = ((height / cell).ceil() as usize).max(1);
        Grid {
            cell,
            nx,
            ny,
            head: vec![EMPTY; nx * ny],
            next: Vec::with_capacity(n),
        }
    }
    fn cell_of(&self, p: Vec2) -> (usize, usize) {
        let i = ((p[0] / self.cell) as usize).min(self.nx - 1);
        let j = ((p[1] / self.cell) as usize).min(self.ny - 1);
        (i, j)
    }
    /// True when a circle `(p, r)` overlaps an accepted circle.
    fn overlaps(&self, p: Vec2, r: f64, centres: &[Vec2], radii: &[f64]) -> bool {
        let (ci, cj) = self.cell_of(p);
        for j in cj.saturating_sub(1)..=(cj + 1).min(self.ny - 1) {
            for i in ci.saturating_sub(1)..=(ci + 1).min(self.nx - 1) {
                let mut q = self.head[j * self.nx + i];
                while q != EMPTY {
                    let qi = q as usize;
                    let o = centres[qi];
                    let rr = r + radii[qi];
                    let (dx, dy) = (p[0] - o[0], p[1] - o[1]);
                    if dx * dx + dy * dy < rr * rr {
                        return true;
                    }
                    q = self.next[qi];
                }
            }
        }
        false
    }
    fn insert(&mut self, p: Vec2) {
        let (i, j) = self.cell_of(p);
        let id = self.next.len() as u32;
        self.next.push(self.head[j * self.nx + i]);
        self.head[j * self.nx + i] = id;
    }
}

/// True when the circle `(p, r)` lies wholly inside `[0, W] × [0, H]`.
#[inline]
fn inside(p: Vec2, r: f64, width: f64, height: f64) -> bool {
    p[0] - r >= 0.0 && p[0] + r <= width && p[1] - r >= 0.0 && p[1] + r <= height
}

/// Places circles of the given (already shrunk) radii one by one, in the given order, at uniform
/// random centres inside `[0, W] × [0, H]` so that each lies wholly inside the box and overlaps no
/// circle accepted before it (eq. 13; see the module doc for the exact conditions).
///
/// Particle `k` draws its trial centres, `x` then `y`, from `tree.stream("placement", k)`, so a
/// particle's position depends on the seed and on the particles before it only through the
/// rejections they cause. Each trial costs O(1) through a uniform grid (see `Grid`).
///
/// Returns the centres in input order, or a [`PlacementFailure`] for the first particle that found
/// no place in `max_trials` trials. A circle that cannot fit the box at all (`2r > W` or `2r > H`)
/// or has a non-finite or negative radius fails at once with `trials = 0`, as does every particle
/// when `max_trials = 0`.
#[cfg(test)]
pub fn place(
    radii: &[f64],
    width: f64,
    height: f64,
    max_trials: u64,
    tree: &SeedTree,
) -> Result<Vec<Vec2>, PlacementFailure> {
    place_with_margins(radii, radii, width, height, max_trials, tree)
}

/// Like [`place`], but circle `k`'s centre keeps `margins[k]` (≥ `radii[k]`) from the walls
/// instead of its radius. fdem passes the *inflated* radius here, so that inflation (eq. 21) never
/// pushes a particle into a wall; the circles still only need to be disjoint at their shrunken
/// radii among themselves.
pub fn place_with_margins(
    radii: &[f64],
    margins: &[f64],
    width: f64,
    height: f64,
    max_trials: u64,
    tree: &SeedTree,
) -> Result<Vec<Vec2>, PlacementFailure> {
    let r_max = radii
        .iter()
        .copied()
        .filter(|r| r.is_finite())
        .fold(0.0, f64::max);
    if !(width > 0.0 && height > 0.0 && width.is_finite() && height.is_finite()) {
        return match radii.is_empty() {
            true => Ok(Vec::new()),
            false => Err(PlacementFailure {
                index: 0,
                trials: 0,
            }),
        };
    }
    let mut grid = Grid::new(r_max, width, height, radii.len());
    let mut centres: Vec<Vec2> = Vec::with_capacity(radii.len());
    for (k, &r) in radii.iter().enumerate() {
        let m = margins.get(k).copied().unwrap_or(r).max(r);
        if !(r >= 0.0 && m.is_finite() && 2.0 * m <= width && 2.0 * m <= height) {
            return Err(PlacementFailure {
                index: k,
                trials: 0,
            });
        }
        let mut rng = tree.stream("placement", k as u64);
        let (sx, sy) = (width - 2.0 * m, height - 2.0 * m);
        let mut placed = None;
        for _ in 0..max_trials {
            let x = m + sx * rng.random::<f64>();
            let y = m + sy * rng.random::<f64>();
            let p = [x, y];
            if inside(p, m, width, height) && !grid.overlaps(p, r, &centres, radii) {
                placed = Some(p);
                break;
            }
        }
        match placed {
            Some(p) => {
                grid.insert(p);
                centres.push(p);
            }
            None => {
                return Err(PlacementFailure {
                    index: k,
                    trials: max_trials,
                })
            }
        }
    }
    Ok(centres)
}

/// Checker (for tests and diagnostics): every circle inside `[0, W] × [0, H]` and no two circles
/// overlapping (`|O_i − O_j|² < (r_i + r_j)²`, the same test as [`place`]). Independent of the
/// grid of [`place`]: a sort-and-sweep over the circles' x-intervals. Returns the first violation
/// found (box violations in index order first).
#[cfg(test)]
pub fn check_disjoint(
    centres: &[Vec2],
    radii: &[f64],
    width: f64,
    height: f64,
) -> Result<(), String> {
    if centres.len() != radii.len() {
        return Err(format!(
            "{} centres but {} radii",
            centres.len(),
            radii.len()
        ));
    }
    for (i, (&p, &r)) in centres.iter().zip(radii).enumerate() {
        if !(r >= 0.0 && r.is_finite() && inside(p, r, width, height)) {
            return Err(format!(
                "circle {i} (centre {p:?}, radius {r}) is not inside the box {width} × {height}"
            ));
        }
    }
    let mut order: Vec<usize> = (0..centres.len()).collect();
    let left = |i: usize| centres[i][0] - radii[i];
    order.sort_by(|&i, &j| left(i).total_cmp(&left(j)).then(i.cmp(&j)));
    // slack against rounding of x ± r: the sweep may look at a few more pairs, never fewer
    let slack = 1e-9 * width.max(height);
    for (a, &i) in order.iter().enumerate() {
        let right = centres[i][0] + radii[i] + slack;
        for &j in &order[a + 1..] {
            if left(j) > right {
                break;
            }
            let rr = radii[i] + radii[j];
            let (dx, dy) = (centres[i][0] - centres[j][0], centres[i][1] - centres[j][1]);
            if dx * dx + dy * dy < rr * rr {
                let (p, q) = (i.min(j), i.max(j));
                return Err(format!(
                    "circles {p} and {q} overlap: centre distance {} < {rr}",
                    (dx * dx + dy * dy).sqrt()
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::polygon_gen::draw_particles;
    use proptest::prelude::*;

    /// Radii a·ω of the paper-like sample (0.30 m × 0.60 m, n = 0.15), shrunk by ω = 0.2.
    fn paper_radii(seed: u64) -> Vec<f64> {
        let (classes, shape) = crate::sample::paper_like();
        let ps = draw_particles(&classes, 0.85 * 0.30 * 0.60, &shape, &SeedTree::new(seed));
        ps.iter().map(|p| 0.2 * p.a).collect()
    }

    #[test]
    fn paper_sample_places_disjoint_and_reproducibly() {
        let radii = paper_radii(2015);
        let t = SeedTree::new(2015);
        let c = place(&radii, 0.30, 0.60, 10_000, &t).expect("all placed");
        assert_eq!(c.len(), radii.len());
        check_disjoint(&c, &radii, 0.30, 0.60).unwrap();
        let again = place(&radii, 0.30, 0.60, 10_000, &t).unwrap();
        assert_eq!(c, again);
        let other = place(&radii, 0.30, 0.60, 10_000, &SeedTree::new(2016)).unwrap();
        assert_ne!(c, other);
        check_disjoint(&other, &radii, 0.30, 0.60).unwrap();
    }

    #[test]
    fn impossible_cases_fail_with_the_right_index() {
        let t = SeedTree::new(3);
        // too big for the box: immediate failure
        let f = place(&[0.01, 0.02, 0.2, 0.01], 0.3, 0.6, 100, &t).unwrap_err();
        assert_eq!(
            f,
            PlacementFailure {
                index: 2,
                trials: 0
            }
        );
        // only one circle of radius 0.1 fits a 0.3 × 0.3 box (centres in [0.1, 0.2]², all
        // pairwise distances ≤ 0.1·√2 < 0.2): the second fails after all its trials
        let f = place(&[0.1; 10], 0.3, 0.3, 500, &t).unwrap_err();
        assert_eq!(
            f,
            PlacementFailure {
                index: 1,
                trials: 500
            }
        );
        // no trials allowed
        assert_eq!(place(&[0.01], 1.0, 1.0, 0, &t).unwrap_err().index, 0);
        assert_eq!(place(&[f64::NAN], 1.0, 1.0, 10, &t).unwrap_err().index, 0);
        // degenerate inputs do not panic
        assert_eq!(place(&[], 1.0, 1.0, 10, &t), Ok(vec![]));
        assert!(place(&[0.1], 0.0, 1.0, 10, &t).is_err());
        assert_eq!(place(&[0.5], 1.0, 1.0, 10, &t).unwrap().len(), 1);
    }

    #[test]
    fn checker_finds_violations() {
        let r = [0.25, 0.25];
        assert!(check_disjoint(&[[0.25, 0.25], [0.75, 0.25]], &r, 1.0, 1.0).is_ok()); // touching
        let r = [0.1, 0.1];
        assert!(check_disjoint(&[[0.1, 0.1], [0.29, 0.1]], &r, 1.0, 1.0).is_err());
        assert!(check_disjoint(&[[0.1, 0.1], [0.95, 0.5]], &r, 1.0, 1.0).is_err());
        assert!(check_disjoint(&[[0.1, 0.1]], &r, 1.0, 1.0).is_err());
    }

    proptest! {
        #![proptest_config(ProptestConfig {
        // fixed seed, no regression files: the same cases on every run and in CI
        rng_seed: proptest::test_runner::RngSeed::Fixed(64),
        failure_persistence: None,
        ..ProptestConfig::with_cases(64)
    })]
        #[test]
        fn placed_circles_are_disjoint(
            seed in any::<u64>(),
            radii in proptest::collection::vec(prop_oneof![0.001f64..0.01, 0.01f64..0.08], 1..300),
            w in 0.2f64..2.0, h in 0.2f64..2.0,
        ) {
            let t = SeedTree::new(seed);
            match place(&radii, w, h, 2_000, &t) {
                Ok(c) => {
                    prop_assert!(check_disjoint(&c, &radii, w, h).is_ok());
                    // brute force agrees
                    for i in 0..c.len() {
                        for j in 0..i {
                            let d2 = (c[i][0] - c[j][0]).powi(2) + (c[i][1] - c[j][1]).powi(2);
                            prop_assert!(d2 >= (radii[i] + radii[j]).powi(2));
                        }
                    }
                }
                Err(f) => {
                    // what was placed before the failure is valid and the failure is reproducible
                    prop_assert!(f.index < radii.len());
                    prop_assert_eq!(place(&radii, w, h, 2_000, &t), Err(f.clone()));
                    let c = place(&radii[..f.index], w, h, 2_000, &t).unwrap();
                    prop_assert!(check_disjoint(&c, &radii[..f.index], w, h).is_ok());
                }
            }
        }
    }
}
