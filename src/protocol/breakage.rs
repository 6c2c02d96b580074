//! The breakage measures of `summary.json` (issue 5 §5): joints, broken joints by failure mode,
//! fragments, and the gradation of the fragments after the run next to the one before it.
//!
//! Sizes are equivalent-circle diameters $d = 2\sqrt{A/π}$ of the breakable bodies (before) and of
//! their fragments (after: sets of triangles still joined by intact joints), in the reference
//! configuration. The sieves are $d_{max}\,2^{-k/2}$, $k = 0 … 15$, with $d_{max}$ the largest
//! diameter before; "passing" is the area (mass) percentage finer than or equal to the sieve.
//! `relative_breakage` is Hardin's $B_r$ on these sieves: the area between the two curves over the
//! area above the initial one, $Σ(P_{after} − P_{before}) / Σ(100 − P_{before})$.

use crate::io::summary::{BrokenByMode, FractureSummary, Gradation};
use crate::solver::Solver;

fn diameter(a: f64) -> f64 {
    2.0 * (a / std::f64::consts::PI).sqrt()
}

fn passing(d: &[f64], sieves: &[f64]) -> Vec<f64> {
    // d = (diameter, area) pairs flattened: even diameter, odd area
    let total: f64 = d.chunks(2).map(|p| p[1]).sum();
    sieves
        .iter()
        .map(|&s| {
            let fine = d
                .chunks(2)
                .filter(|p| p[0] <= s)
                .fold(0.0, |acc, p| acc + p[1]);
            if total > 0.0 {
                100.0 * fine / total
            } else {
                0.0
            }
        })
        .collect()
}

/// The `fracture` entry of summary.json (`None` without `[fracture]`).
pub fn summary(s: &Solver) -> Option<FractureSummary> {
    let m = &s.model;
    let fr = m.fracture.as_ref()?;
    let (m1, m2, mx) = fr.broken_by_mode();
    let before: Vec<f64> = fr
        .breakable
        .iter()
        .flat_map(|&b| {
            let r = &m.bodies[b as usize].tris;
            let a: f64 = m.a0[r.start as usize..r.end as usize].iter().sum();
            [diameter(a), a]
        })
        .collect();
    let after: Vec<f64> = fr
        .fragment_areas(&m.tri_body, &m.a0)
        .into_iter()
        .flat_map(|a| [diameter(a), a])
        .collect();
    let dmax = before.chunks(2).map(|p| p[0]).fold(0.0, f64::max);
    let sieves: Vec<f64> = (0..16)
        .map(|k| dmax * 0.5f64.powf(k as f64 / 2.0))
        .rev()
        .collect();
    let (pb, pa) = (passing(&before, &sieves), passing(&after, &sieves));
    let above: f64 = pb.iter().map(|p| 100.0 - p).sum();
    let between: f64 = pa.iter().zip(&pb).map(|(a, b)| a - b).sum();
    Some(FractureSummary {
        joints: fr.len(),
        broken_joints: fr.broken_count(),
        broken_by_mode: BrokenByMode {
            i: m1,
            ii: m2,
            mixed: mx,
        },
        breakable_bodies: fr.breakable.len(),
        fragments: after.len() / 2,
        gradation: Gradation {
            d: sieves,
            passing_before: pb,
            passing_after: pa,
        },
        relative_breakage: if above > 0.0 { between / above } else { 0.0 },
    })
}

#[cfg(test)]
mod tests;
