//! The wall servo (`docs/theory.md` §9.1): a kinematic wall with [`Motion::Servo`] moves normal
//! to itself at `v = u + G (σ_target − σ)` (eq. 9.1), capped at its `max_velocity`: `u` is the
//! velocity of the material it presses (the touching nodes' mean normal velocity) and the gain
//! `G = α / (k_σ Δt)` comes from the stiffness `k_σ` (Pa/m) of the potential contact between the
//! wall and the bodies it presses. Relative to that material a wall displacement `δ` raises the
//! contact stress by at most `k_σ δ`, so one step closes at most the share α < 1 of the error and
//! the servo cannot overshoot through its contact, whatever the sample; following `u` removes the
//! lag `u / G` of a purely proportional law while the sample deforms.
//!
//! The driver updates every servo wall's velocity after each step (from the forces and node
//! velocities of that step), in every stage kind; the velocity is part of the checkpointed
//! state, and the law has no other state.

use super::relax::extent;
use crate::case::defaults::SERVO_RELAXATION;
use crate::case::{Motion, WALLS};
use crate::io::summary::ServoHeld;
use crate::solver::Solver;
use serde::{Deserialize, Serialize};

/// One servo-controlled wall.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    pub body: usize,
    /// Unit inward normal: the direction the wall moves to press harder.
    pub normal: [f64; 2],
    /// Contact stiffness of the wall in full contact, k_σ = 3 p_n (1/h_wall + 1/h_sample), Pa/m
    /// (`docs/theory.md` §9).
    pub stiffness: f64,
    /// The longest edge of the free bodies' triangles: the contact length one touching node
    /// stands for, at most.
    pub edge: f64,
    /// Whether the wall follows the material it presses (the `u` of eq. 9.4) or moves by the
    /// proportional term alone: false for the platen of a shear box (`docs/theory.md` §10.2),
    /// whose upper half rocks while it slides; following it passes that rocking into σ_n.
    #[serde(default = "follows_by_default")]
    pub follow: bool,
}

fn follows_by_default() -> bool {
    true
}

/// A shear box (bodies `lower` and `upper`): its platen does not follow the sample.
fn in_shear_box(s: &Solver) -> bool {
    s.model.body_index("lower").is_some() && s.model.body_index("upper").is_some()
}

/// The servo walls of the current motions, in body order.
pub fn walls(s: &Solver) -> Vec<Wall> {
    let h_free = min_height(s, |b| !s.derived.kinematic[b]);
    let edge = longest_edge(s);
    let follow = !in_shear_box(s);
    (0..s.model.bodies.len())
        .filter(|&b| matches!(s.state.motion[b], Motion::Servo { .. }))
        .map(|b| {
            let h_wall = min_height(s, |t| t == b);
            let inv = |h: f64| {
                if h.is_finite() && h > 0.0 {
                    1.0 / h
                } else {
                    0.0
                }
            };
            Wall {
                body: b,
                normal: normal(s, b),
                stiffness: 3.0 * s.config.law.pn * (inv(h_wall) + inv(h_free)),
                edge,
                follow,
            }
        })
        .collect()
}

/// The smallest triangle height (twice the area over the longest edge) of the bodies `keep`
/// selects.
fn min_height(s: &Solver, keep: impl Fn(usize) -> bool) -> f64 {
    let m = &s.model;
    let mut h = f64::INFINITY;
    for (t, tri) in m.tri.iter().enumerate() {
        if !keep(m.tri_body[t] as usize) {
            continue;
        }
        let [a, b, c] = tri.map(|n| m.x[n as usize]);
        let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        let edge = |p: [f64; 2], q: [f64; 2]| (q[0] - p[0]).hypot(q[1] - p[1]);
        let longest = edge(a, b).max(edge(b, c)).max(edge(c, a));
        if longest > 0.0 {
            h = h.min(cross.abs() / longest);
        }
    }
    h
}

/// The longest edge of the free bodies' triangles.
fn longest_edge(s: &Solver) -> f64 {
    let m = &s.model;
    let mut e = 0.0f64;
    for (t, tri) in m.tri.iter().enumerate() {
        if s.derived.kinematic[m.tri_body[t] as usize] {
            continue;
        }
        let [a, b, c] = tri.map(|n| m.x[n as usize]);
        let edge = |p: [f64; 2], q: [f64; 2]| (q[0] - p[0]).hypot(q[1] - p[1]);
        e = e.max(edge(a, b)).max(edge(b, c)).max(edge(c, a));
    }
    e
}

/// The free nodes touching the wall, with their depth beyond its inner face (m, > 0): a free
/// node touches when it lies beyond the wall's inner face, within the wall's extent along it.
fn touching<'a>(s: &'a Solver, w: &Wall) -> impl Iterator<Item = (u32, f64)> + 'a {
    let axis = usize::from(w.normal[1] != 0.0);
    let sign = w.normal[axis];
    let (lo, hi) = extent(s, w.body, axis);
    let face = if sign > 0.0 { hi } else { lo };
    let (a_lo, a_hi) = extent(s, w.body, 1 - axis);
    s.derived.free_nodes.iter().filter_map(move |&n| {
        let x = s.model.x[n as usize];
        let depth = (face - x[axis]) * sign;
        (depth > 0.0 && x[1 - axis] >= a_lo && x[1 - axis] <= a_hi).then_some((n, depth))
    })
}

/// The wall's current contact stiffness (Pa/m): k_σ × the share of the span in contact, that
/// share bounded above by (touching nodes, at least one) × the longest free edge / span, and
/// by 1 (`docs/theory.md` §9.1, eq. 9.3).
pub(crate) fn current_stiffness(s: &Solver, w: &Wall, span: f64) -> f64 {
    let n = touching(s, w).count().max(1);
    let share = if span > 0.0 {
        (n as f64 * w.edge / span).min(1.0)
    } else {
        1.0
    };
    w.stiffness * share
}

/// The velocity u of the material the wall presses, along its inward normal (m/s;
/// `docs/theory.md` §9.1, eq. 9.4): the mean of the touching nodes' normal velocities weighted
/// by their depth beyond the face, so that a node entering or leaving contact counts from or to
/// zero; 0 when none touches. Summed in node order (deterministic).
pub fn contact_velocity(s: &Solver, w: &Wall) -> f64 {
    let (mut sum, mut weight) = (0.0, 0.0);
    for (n, depth) in touching(s, w) {
        let v = s.model.v[n as usize];
        sum += depth * (v[0] * w.normal[0] + v[1] * w.normal[1]);
        weight += depth;
    }
    if weight > 0.0 {
        sum / weight
    } else {
        0.0
    }
}

/// The inward normal of a wall: from its name for the container walls, else across its thinner
/// extent, towards the free bodies' centroid.
fn normal(s: &Solver, b: usize) -> [f64; 2] {
    match s.model.bodies[b].name.as_str() {
        "top" => return [0.0, -1.0],
        "bottom" => return [0.0, 1.0],
        "left" => return [1.0, 0.0],
        "right" => return [-1.0, 0.0],
        _ => {}
    }
    let (x, y) = (extent(s, b, 0), extent(s, b, 1));
    let axis = usize::from(y.1 - y.0 < x.1 - x.0);
    let own = if axis == 0 { x } else { y };
    let n = s.derived.free_nodes.len().max(1) as f64;
    let centroid = s
        .derived
        .free_nodes
        .iter()
        .map(|&i| s.model.x[i as usize][axis])
        .sum::<f64>()
        / n;
    let sign = if centroid >= 0.5 * (own.0 + own.1) {
        1.0
    } else {
        -1.0
    };
    let mut out = [0.0, 0.0];
    out[axis] = sign;
    out
}

/// The length the wall's force is spread over: the inner size of the container across the wall
/// when all four container walls exist, else the free bodies' extent along the wall.
pub fn span(s: &Solver, w: &Wall) -> f64 {
    let along = usize::from(w.normal[0] != 0.0); // the axis along the wall
    let idx: Vec<Option<usize>> = WALLS.iter().map(|n| s.model.body_index(n)).collect();
    if let [Some(bottom), Some(left), Some(right), Some(top)] = idx[..] {
        let inner = if along == 0 {
            extent(s, right, 0).0 - extent(s, left, 0).1
        } else {
            extent(s, top, 1).0 - extent(s, bottom, 1).1
        };
        if inner > 0.0 {
            return inner;
        }
    }
    let (lo, hi) = s
        .derived
        .free_nodes
        .iter()
        .map(|&i| s.model.x[i as usize][along])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    let own = extent(s, w.body, along);
    let len = hi.min(own.1) - lo.max(own.0);
    if len > 0.0 {
        len
    } else {
        own.1 - own.0
    }
}

/// The normal stress the bodies put on the wall (Pa, compression positive), from the forces of
/// the last step.
pub fn stress(s: &Solver, w: &Wall, forces: &[[f64; 2]]) -> f64 {
    let f = forces[w.body];
    -(f[0] * w.normal[0] + f[1] * w.normal[1]) / span(s, w)
}

/// The servo law (`docs/theory.md` §9.1, eq. 9.1): the wall's normal speed for a stress error,
/// `follow` + G (target − held) with G = α/(k Δt) from the contact stiffness `k` (Pa/m) and
/// `follow` the velocity of the material it presses (m/s), capped at ±`max_velocity`.
pub fn speed(k: f64, target: f64, held: f64, follow: f64, max_velocity: f64, dt: f64) -> f64 {
    let gain = SERVO_RELAXATION / (k * dt);
    (follow + gain * (target - held)).clamp(-max_velocity, max_velocity)
}

/// Sets every servo wall's velocity for the next step of length `dt`.
pub fn update(s: &mut Solver, walls: &[Wall], dt: f64) {
    if walls.is_empty() {
        return;
    }
    let forces = s.body_forces();
    for w in walls {
        let Motion::Servo {
            stress: target,
            max_velocity,
        } = s.state.motion[w.body]
        else {
            continue;
        };
        let span = span(s, w);
        let held = -(forces[w.body][0] * w.normal[0] + forces[w.body][1] * w.normal[1]) / span;
        let k = current_stiffness(s, w, span);
        let v = speed(
            k,
            target,
            held,
            if w.follow {
                contact_velocity(s, w)
            } else {
                0.0
            },
            max_velocity,
            dt,
        );
        let r = s.model.bodies[w.body].nodes.clone();
        s.model.v[r.start as usize..r.end as usize].fill([v * w.normal[0], v * w.normal[1]]);
    }
}

/// The target and held stress of every servo wall, for the summary (`None`: no servo wall).
pub fn held(s: &Solver, walls: &[Wall]) -> Option<Vec<ServoHeld>> {
    if walls.is_empty() {
        return None;
    }
    let forces = s.body_forces();
    let rows = walls
        .iter()
        .filter_map(|w| match s.state.motion[w.body] {
            Motion::Servo { stress: target, .. } => Some(ServoHeld {
                body: s.model.bodies[w.body].name.clone(),
                target_stress: target,
                held_stress: stress(s, w, &forces),
            }),
            _ => None,
        })
        .collect();
    Some(rows)
}
