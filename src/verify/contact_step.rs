//! The contact part of the time step (docs/theory.md §5.2), measured: bodies held in contact by
//! gravity are run by the solver at Δt = f × the critical step Δt_crit (the per-triangle
//! combination of the element limit and the contact estimate h√(ρ/p_n)) and bisection on f gives
//! the measured stability limit. Δt_crit is an estimate, not a bound: the rows show how far the
//! measured limit lies from it, and each passes when the limit is at least the default safety
//! factor (`solver.safety`), i.e. when the default automatic step is stable.
//!
//! Four arrangements: a triangle resting on a fixed floor; two triangles pressed together in
//! the corner of two fixed walls (gravity normal to their common edge, so nothing slides); a
//! sliver lying on a large free triangle in the same corner; and a triangle's corner seated
//! flush in a notch of the same angle between two fixed triangles (one node in two contacts,
//! the fines' corner wedged between coarse grains). Each runs undamped and with the paper's
//! damping, at penalties p_n = E and 10 E (p_t = p_n / 2), where the contact estimate sets the
//! step. The run is unstable when its kinetic energy turns NaN or, at any step of 20,000 after
//! the first 200, exceeds 10 × the reference: the largest kinetic energy of those first 200
//! steps plus the weight times the rest overlap (10⁻⁴ h, `gravity`). A stable run oscillates
//! about its rest state; an unstable one pumps energy into the contact until the body bounces
//! or blows up (`docs/stability.md`, "The contact step rows' criterion").

use super::elastic::row;
use super::{settings, setup, Row};
use crate::solver::{energy, timestep, Solver};
use std::time::Instant;

/// Element size of the single-triangle bodies (m).
const H: f64 = 1e-3;
const E: f64 = 20e9;
const RHO: f64 = 2180.0;
const STEPS: usize = 20_000;
/// Steps whose kinetic energy sets the reference of `stable`.
const LANDING: usize = 200;

/// One arrangement: its bodies (TOML) and the direction of gravity.
struct Arrangement {
    name: &'static str,
    bodies: String,
    gravity_dir: [f64; 2],
}

fn body(name: &str, poly: &str, fixed: bool) -> String {
    let motion = if fixed { "motion = \"fixed\"\n" } else { "" };
    format!("[[body]]\nname = \"{name}\"\npolygon = {poly}\nelement_size = 1.0\n{motion}")
}

fn pts(p: &[[f64; 2]]) -> String {
    let s: Vec<String> = p
        .iter()
        .map(|q| format!("[{:e}, {:e}]", q[0], q[1]))
        .collect();
    format!("[{}]", s.join(", "))
}

/// Floor (y < 0) and left wall (x < 0) as two fixed bodies.
fn corner_walls() -> String {
    let floor = pts(&[[-H, -H], [4.0 * H, -H], [4.0 * H, 0.0], [-H, 0.0]]);
    let wall = pts(&[[-H, 0.0], [0.0, 0.0], [0.0, 4.0 * H], [-H, 4.0 * H]]);
    body("floor", &floor, true) + &body("wall", &wall, true)
}

fn arrangements() -> Vec<Arrangement> {
    let s2 = std::f64::consts::FRAC_1_SQRT_2;
    let floor = pts(&[[-H, -H], [2.0 * H, -H], [2.0 * H, 0.0], [-H, 0.0]]);
    let tri = pts(&[[0.0, 0.0], [H, 0.0], [0.5 * H, 0.75 * H]]);
    let on_wall = body("t", &tri, false) + &body("floor", &floor, true);
    // the corner piece: right angle in the corner, hypotenuse x + y = a
    let corner = |a: f64| pts(&[[0.0, 0.0], [a, 0.0], [0.0, a]]);
    // a triangle on the hypotenuse x + y = a between t = lo and hi, apex at height `up`
    let on_hyp = |a: f64, lo: f64, hi: f64, up: f64| {
        let p = |t: f64| [a * (1.0 - t), a * t];
        let mid = p(0.5 * (lo + hi));
        pts(&[p(lo), p(hi), [mid[0] + up * s2, mid[1] + up * s2]])
    };
    let pair = body("a", &corner(H), false)
        + &body("b", &on_hyp(H, 0.1, 0.9, 0.6 * H), false)
        + &corner_walls();
    let big = 3.0 * H;
    let len = 0.4 * big * 2f64.sqrt();
    let sliver = body("large", &corner(big), false)
        + &body("sliver", &on_hyp(big, 0.3, 0.7, 0.08 * len), false)
        + &corner_walls();
    vec![
        Arrangement {
            name: "triangle on wall",
            bodies: on_wall,
            gravity_dir: [0.0, -1.0],
        },
        Arrangement {
            name: "two triangles",
            bodies: pair,
            gravity_dir: [-s2, -s2],
        },
        Arrangement {
            name: "sliver on large",
            bodies: sliver,
            gravity_dir: [-s2, -s2],
        },
        Arrangement {
            name: "corner in a notch",
            bodies: corner_in_notch(60.0),
            gravity_dir: [0.0, -1.0],
        },
    ]
}

/// An isosceles triangle of height h and apex angle `deg`, apex down at the origin, seated in a
/// notch of the same opening between two fixed triangles whose faces (3h long) run along its
/// sides: the apex node presses into both, each side lies on one face.
fn corner_in_notch(deg: f64) -> String {
    let half = (deg / 2.0).to_radians();
    let (sx, sy) = (half.sin(), half.cos());
    let l = 3.0 * H;
    let left = pts(&[[0.0, 0.0], [-l * sx, l * sy], [-l * sx - H, 0.0]]);
    let right = pts(&[[0.0, 0.0], [l * sx + H, 0.0], [l * sx, l * sy]]);
    let w = H * half.tan();
    let tri = pts(&[[0.0, 0.0], [w, H], [-w, H]]);
    body("t", &tri, false) + &body("left", &left, true) + &body("right", &right, true)
}

fn build(a: &Arrangement, ratio: f64, eta: f64) -> Solver {
    let pn = ratio * E;
    let text = format!(
        "[materials.rock]\ndensity = {RHO}\nyoung = {E:e}\ndamping = {eta}\n\
         [contact]\nnormal_penalty = {pn:e}\ntangential_penalty = {:e}\n{}",
        0.5 * pn,
        a.bodies
    );
    setup(&text).1
}

/// Gravity giving a rest overlap of about 10⁻⁴ h (σ ≈ ρgh, δ ≈ σh / 3p_n).
fn gravity(a: &Arrangement, ratio: f64) -> [f64; 2] {
    let g = 3e-4 * ratio * E / (RHO * H);
    [g * a.gravity_dir[0], g * a.gravity_dir[1]]
}

/// Whether the arrangement stays bounded at `f` × the critical step (the module doc's criterion).
fn stable(a: &Arrangement, ratio: f64, eta: f64, f: f64) -> bool {
    let mut s = build(a, ratio, eta);
    let c = timestep::critical(&s);
    let dt = f * c.min();
    let g = gravity(a, ratio);
    // excite every mode: node velocities of the order of the gravity speed g·Δt
    let v0 = 0.05 * (g[0].hypot(g[1])) * dt;
    for (n, v) in s.model.v.iter_mut().enumerate() {
        let k = n as f64;
        *v = [v0 * (1.3 * k + 0.1).sin(), v0 * (2.1 * k + 0.7).cos()];
    }
    // the weight of the free bodies over the rest overlap of 10⁻⁴ h
    let weight = s.free_mass() * g[0].hypot(g[1]);
    let rest = weight * 1e-4 * H;
    let set = settings(dt, g);
    let mut landing = 0.0f64;
    for i in 0..STEPS {
        s.step(&set);
        let e = energy::kinetic(&s);
        if !e.is_finite() {
            return false;
        }
        if i < LANDING {
            landing = landing.max(e);
        } else if e > 10.0 * (landing + rest) {
            return false;
        }
    }
    true
}

/// The measured limit of `a` as a multiple of the critical step, and whether the contact
/// estimate set that step.
fn measured_limit(a: &Arrangement, ratio: f64, eta: f64) -> (f64, bool) {
    let s = build(a, ratio, eta);
    let c = timestep::critical(&s);
    let contact_sets = c.contact <= c.element;
    let (mut lo, mut hi) = (0.25, 4.0);
    if !stable(a, ratio, eta, lo) {
        return (0.0, contact_sets);
    }
    while stable(a, ratio, eta, hi) {
        hi *= 2.0;
        if hi > 64.0 {
            return (hi, contact_sets);
        }
    }
    for _ in 0..12 {
        let mid = (lo * hi).sqrt();
        if stable(a, ratio, eta, mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo, contact_sets)
}

/// The rows: measured limit / Δt_crit, expected ≥ the default safety factor γ (shown as
/// min(ratio/γ, 1) against 1 at zero tolerance; the measured ratio itself is in the quantity's
/// label).
pub fn contact_limit(quick: bool) -> Vec<Row> {
    let cases: &[(usize, f64, f64)] = if quick {
        &[(0, 1.0, 0.0), (1, 10.0, 0.0)]
    } else {
        &[
            (0, 1.0, 0.0),
            (0, 10.0, 0.0),
            (0, 10.0, 4078.0),
            (1, 1.0, 0.0),
            (1, 10.0, 0.0),
            (1, 10.0, 4078.0),
            (2, 1.0, 0.0),
            (2, 10.0, 0.0),
            (2, 10.0, 4078.0),
            (3, 1.0, 0.0),
            (3, 10.0, 0.0),
            (3, 10.0, 4078.0),
        ]
    };
    let gamma = crate::case::defaults::SAFETY;
    let all = arrangements();
    let mut rows = Vec::new();
    for &(i, ratio, eta) in cases {
        let t0 = Instant::now();
        let a = &all[i];
        let (m, contact_sets) = measured_limit(a, ratio, eta);
        let by = if contact_sets { "contact" } else { "element" };
        let mut r = row(
            "contact step",
            &format!(
                "{} pn/E {ratio} eta {eta} ({by}): dt_max/dt_crit {m:.3} >= default safety {gamma}",
                a.name
            ),
            1.0,
            (m / gamma).min(1.0),
            0.0,
        );
        r.seconds = t0.elapsed().as_secs_f64();
        rows.push(r);
    }
    rows
}

#[cfg(test)]
mod tests {
    /// The default automatic step (γ × the combined limit) is stable in contact.
    #[test]
    fn automatic_step_is_stable_in_contact() {
        for r in super::contact_limit(true) {
            assert!(r.pass(), "{r:?}");
        }
    }
}
