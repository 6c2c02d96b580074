//! Stability checks every `check_every` steps: NaN or infinite values, inverted elements (every
//! step), energy growing without work, overlap deeper than half an element, a body leaving the
//! domain. Each stops the run with exit code 1 and says what, when and where.

use crate::case::Stage;
use crate::error::RunError;
use crate::geom::{self, Vec2};
use crate::solver::{energy, Modes, Solver};

/// The region nodes must stay in: the initial bounding box grown by its own size on every side.
#[derive(Debug, Clone, Copy)]
pub struct Domain {
    pub lo: Vec2,
    pub hi: Vec2,
}

impl Domain {
    pub fn of(s: &Solver) -> Domain {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &s.model.x {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let size = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
        Domain {
            lo: [lo[0] - size, lo[1] - size],
            hi: [hi[0] + size, hi[1] + size],
        }
    }
}

pub fn located(s: &Solver, stage: &Stage, what: String, location: String) -> RunError {
    RunError::Unstable {
        stage: stage.name.clone(),
        step: s.state.step_count,
        time: s.state.time,
        what,
        location,
    }
}

pub fn where_tri(s: &Solver, t: u32) -> String {
    let m = &s.model;
    let b = &m.bodies[m.tri_body[t as usize] as usize];
    let x = m.tri_x(t as usize);
    let c = [
        (x[0][0] + x[1][0] + x[2][0]) / 3.0,
        (x[0][1] + x[1][1] + x[2][1]) / 3.0,
    ];
    format!(
        "body '{}' (particle {}), element {t} at ({:.4}, {:.4}) m",
        b.name, b.id, c[0], c[1]
    )
}

/// The bodies that touch triangle `t`'s nodes in the last step: the other body of every
/// touching pair one of whose triangles shares a node with `t`, in pair order without repeats
/// ("no contact" when there is none). Names the neighbours of an element that inverted.
pub fn contacts_of_tri(s: &Solver, t: u32) -> String {
    let m = &s.model;
    let nodes = m.tri[t as usize];
    let own = m.tri_body[t as usize];
    let shares = |u: u32| m.tri[u as usize].iter().any(|n| nodes.contains(n));
    let mut names: Vec<String> = Vec::new();
    let mut count = 0;
    for (p, r) in s.state.pairs.iter().zip(&s.pair_out) {
        if !r.touching || !(shares(p.a) || shares(p.b)) {
            continue;
        }
        count += 1;
        for u in [p.a, p.b] {
            let body = m.tri_body[u as usize];
            let name = format!("'{}'", m.bodies[body as usize].name);
            if body != own && !names.contains(&name) {
                names.push(name);
            }
        }
    }
    if count == 0 {
        "no contact".to_string()
    } else {
        format!(
            "{count} touching pairs on its nodes' triangles, with {}",
            names.join(", ")
        )
    }
}

fn where_node(s: &Solver, n: usize) -> String {
    let m = &s.model;
    let b = &m.bodies[m.node_body[n] as usize];
    format!(
        "body '{}' (particle {}), node {n} at ({:.4e}, {:.4e}) m",
        b.name, b.id, m.x[n][0], m.x[n][1]
    )
}

/// Kinetic + strain + contact energy, under the solver modes `modes`.
pub fn total_energy(s: &Solver, modes: Modes) -> f64 {
    energy::kinetic(s) + energy::strain(s, modes) + energy::contact(s, modes)
}

/// Deepest overlap relative to the diameter of the smaller non-wall body. The depth of a pair is
/// the larger of the effective depth 2·area/perimeter of the triangles' intersection
/// ([`geom::overlap_depth`]: the depth of a sliver, the size of a corner-in-corner region) and the
/// deepest vertex of one triangle inside the other (a sharp corner poking in).
pub fn max_relative_overlap(s: &Solver) -> f64 {
    let m = &s.model;
    let mut worst: f64 = 0.0;
    for (p, r) in s.state.pairs.iter().zip(&s.pair_out) {
        if !r.touching {
            continue;
        }
        let (ba, bb) = (
            m.tri_body[p.a as usize] as usize,
            m.tri_body[p.b as usize] as usize,
        );
        let d = [ba, bb]
            .iter()
            .filter(|&&b| !s.derived.kinematic[b])
            .map(|&b| s.config.body_diameter[b])
            .fold(f64::INFINITY, f64::min);
        if d.is_finite() {
            worst = worst.max(
                geom::overlap_depth(&m.tri_x(p.a as usize), &m.tri_x(p.b as usize)).max(r.depth)
                    / d,
            );
        }
    }
    worst
}

/// Deepest overlap (effective depth, as above) relative to the smaller altitude of the two
/// triangles, and its pair. Overlaps must stay well below an element's size: only surface
/// triangles are searched, so a contactor that reaches a particle's inner triangles loses its
/// push-back.
pub fn deepest_pair(s: &Solver) -> (f64, Option<(u32, u32)>) {
    let m = &s.model;
    let h = |t: u32| {
        let x = m.tri_x(t as usize);
        geom::min_altitude(x[0], x[1], x[2])
    };
    let mut worst = (0.0, None);
    for (p, r) in s.state.pairs.iter().zip(&s.pair_out) {
        if r.touching {
            let d = geom::overlap_depth(&m.tri_x(p.a as usize), &m.tri_x(p.b as usize))
                .max(r.depth)
                / h(p.a).min(h(p.b));
            if d > worst.0 {
                worst = (d, Some((p.a, p.b)));
            }
        }
    }
    worst
}

/// The ratio of `deepest_pair`.
pub fn max_depth_ratio(s: &Solver) -> f64 {
    deepest_pair(s).0
}

/// (current area of the free bodies, Σ overlap area of the candidate pairs).
fn solid_and_overlap(s: &Solver) -> (f64, f64) {
    let m = &s.model;
    let solid: f64 = s
        .derived
        .active_tris
        .iter()
        .map(|&t| {
            let x = m.tri_x(t as usize);
            geom::tri_area(x[0], x[1], x[2])
        })
        .sum();
    let overlap: f64 = s
        .state
        .pairs
        .iter()
        .map(|p| geom::triangle_overlap_area(&m.tri_x(p.a as usize), &m.tri_x(p.b as usize)))
        .sum();
    (solid, overlap)
}

/// Porosity measured from the current geometry: 1 − (solid area of the free bodies − overlap
/// area) / `box_area`.
pub fn porosity(s: &Solver, box_area: f64) -> f64 {
    let (solid, overlap) = solid_and_overlap(s);
    1.0 - (solid - overlap) / box_area
}

/// Σ overlap area of every candidate pair / solid area of the free bodies.
pub fn overlap_area_fraction(s: &Solver) -> f64 {
    let (solid, overlap) = solid_and_overlap(s);
    if solid > 0.0 {
        overlap / solid
    } else {
        0.0
    }
}

/// The periodic checks, with the energy measured under the stage's `modes`. `growing`:
/// particles are still being inflated (overlap and energy growth are expected then).
pub fn check(
    s: &Solver,
    stage: &Stage,
    domain: &Domain,
    (e_ref, work): (f64, f64),
    growing: bool,
    modes: Modes,
) -> Result<(), RunError> {
    let m = &s.model;
    for n in 0..m.x.len() {
        let (x, v) = (m.x[n], m.v[n]);
        if !(x[0].is_finite() && x[1].is_finite() && v[0].is_finite() && v[1].is_finite()) {
            return Err(located(
                s,
                stage,
                "non-finite position or velocity".into(),
                where_node(s, n),
            ));
        }
        if x[0] < domain.lo[0] || x[1] < domain.lo[1] || x[0] > domain.hi[0] || x[1] > domain.hi[1]
        {
            return Err(located(
                s,
                stage,
                "a body left the domain (the initial extent grown by its size on every side)"
                    .into(),
                where_node(s, n),
            ));
        }
    }
    if let Some((a, b)) = s.max_depth_pair {
        let h = |t: u32| {
            let x = m.tri_x(t as usize);
            geom::min_altitude(x[0], x[1], x[2])
        };
        let hmin = h(a).min(h(b));
        if s.max_depth > 0.5 * hmin {
            return Err(located(
                s,
                stage,
                format!("overlap {:.3e} m deeper than half the element altitude ({:.3e} m): the time step or the loading rate is too large, or the penalty too small", s.max_depth, 0.5 * hmin),
                format!("{} and {}", where_tri(s, a), where_tri(s, b)),
            ));
        }
    }
    if growing {
        return Ok(()); // growth feeds contact energy in: no energy check
    }
    let e = total_energy(s, modes);
    let allowed = 2.0 * (e_ref.max(0.0) + work.max(0.0)) + 1e-12;
    if e > allowed && e > 10.0 * (e_ref.abs() + work.abs()) + 1e-9 {
        return Err(located(s, stage, format!("energy grew without work: {e:.4e} J/m against {:.4e} J/m at the stage start plus work {work:.4e} J/m", e_ref), "whole model".into()));
    }
    Ok(())
}

/// The unbalanced-force ratio (PFC's "mean" convention, `docs/theory.md` §8): the mean norm of
/// the free nodes' unbalanced forces |f + m_w g| over the mean norm of the touching pairs'
/// contact forces (the resultant on one triangle of the pair). 0 at rest; of order 1 while the
/// bodies accelerate; `None` with nothing touching. `gravity` is the step's (g/κ on the
/// masses gravity acts on).
pub fn force_ratio(s: &Solver, gravity: Vec2) -> Option<f64> {
    let m = &s.model;
    let w = s.state.weight_mass.as_deref().unwrap_or(&m.mass);
    let n = s.derived.free_nodes.len();
    if n == 0 {
        return None;
    }
    let unbalanced: f64 = s
        .derived
        .free_nodes
        .iter()
        .map(|&k| {
            let (f, w) = (m.f[k as usize], w[k as usize]);
            (f[0] + w * gravity[0]).hypot(f[1] + w * gravity[1])
        })
        .sum::<f64>()
        / n as f64;
    let (mut sum, mut count) = (0.0, 0usize);
    for (_, r) in s.pair_results().filter(|(_, r)| r.out.touching) {
        let f =
            r.fa.iter()
                .fold([0.0, 0.0], |a, g| [a[0] + g[0], a[1] + g[1]]);
        sum += f[0].hypot(f[1]);
        count += 1;
    }
    (count > 0 && sum > 0.0).then(|| unbalanced / (sum / count as f64))
}

#[cfg(test)]
mod tests {
    use super::contacts_of_tri;
    use crate::solver::{build, timestep, Modes, StepSettings};

    /// A block dropped onto a fixed floor: once it rests there, the message of an element with
    /// a node on the touching face names the floor, and an element away from it has no contact.
    #[test]
    fn an_elements_contacts_are_named() {
        let text = "[materials.rock]\ndensity = 2180.0\nyoung = 20e9\npoisson = 0.2\ndamping = 4078.0\n\
            [[body]]\nname = \"block\"\npolygon = [[0.0, 0.00002], [0.05, 0.00002], [0.05, 0.03], [0.0, 0.03]]\nelement_size = 0.01\n\
            [[body]]\nname = \"floor\"\npolygon = [[-0.02, -0.02], [0.07, -0.02], [0.07, 0.0], [-0.02, 0.0]]\nmotion = \"fixed\"\nelement_size = 0.04\n";
        let case = crate::case::from_text("t.toml", text).unwrap();
        let scene = crate::scene::build(&case).unwrap();
        let mut s = build::for_scene(&case, &scene);
        let set = StepSettings {
            dt: 0.2 * timestep::critical(&s).min(),
            gravity: [0.0, -9.81e4],
            track_energy: false,
            measure: false,
            local_damping: 0.0,
            modes: Modes::DEFAULT,
        };
        let touching = |s: &crate::solver::Solver| {
            let pair = s
                .state
                .pairs
                .iter()
                .zip(&s.pair_out)
                .find(|(_, r)| r.touching);
            pair.map(|(p, _)| (p.a, p.b))
        };
        let mut steps = 0;
        while touching(&s).is_none() {
            s.step(&set);
            steps += 1;
            assert!(steps < 20_000, "the block never reached the floor");
        }
        let (a, b) = touching(&s).unwrap();
        let block = |t: u32| s.model.bodies[s.model.tri_body[t as usize] as usize].name == "block";
        let on_face = if block(a) { a } else { b };
        let msg = contacts_of_tri(&s, on_face);
        assert!(msg.contains("with 'floor'"), "{msg}");
        assert!(!msg.contains("'block'"), "{msg}");
        // the block's triangle whose nodes are all highest is far from the floor
        let top = (0..s.model.tri.len() as u32)
            .filter(|&t| block(t))
            .max_by(|&t, &u| {
                let low = |t: u32| {
                    let x = s.model.tri_x(t as usize);
                    x[0][1].min(x[1][1]).min(x[2][1])
                };
                low(t).total_cmp(&low(u))
            })
            .unwrap();
        assert_eq!(contacts_of_tri(&s, top), "no contact");
    }
}
