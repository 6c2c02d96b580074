//! Time step (docs/theory.md §5.2): the critical step is the stability limit of the scheme.
//!
//! One free triangle (a body meshed as a single element), set moving with velocities that excite
//! all its modes, is run by the solver at Δt = f × its critical step for 4,000 steps;
//! the run is unstable when the kinetic energy grows by 10⁶ or turns NaN. Bisection on f gives
//! the measured limit, expected to be 1: the element limit is exact without damping and at most
//! 1.7 % on the safe side with it ([`crate::fem::timestep::element_limit`]), so the measured ratio must lie
//! in [1, 1.02] (the row's expected value is 1.01 at a tolerance of 1 %). Sizes and viscosities
//! take the damping ratio η/(2h√(Eρ)) from 0 to 0.56.
//! (The older estimate h_min/c_p · (√(1+ξ²) − ξ) lies above the true limit: by the amplification
//! matrix, the ratio would be 0.84 for the undamped triangle and 0.5–0.65 for the damped ones.)

use super::elastic::row;
use super::{settings, setup, Row};
use crate::solver::{energy, timestep, Solver};
use std::time::Instant;

fn triangle(poly: &str, eta: f64) -> Solver {
    let text = format!(
        "[materials.rock]\ndamping = {eta}\n[[body]]\nname = \"t\"\npolygon = {poly}\nelement_size = 1.0\n"
    );
    let (_case, mut s) = setup(&text);
    assert_eq!(s.model.tri.len(), 1, "the body must mesh to one triangle");
    for (n, v) in s.model.v.iter_mut().enumerate() {
        let k = n as f64;
        *v = [1e-4 * (1.3 * k + 0.1).sin(), 1e-4 * (2.1 * k + 0.7).cos()];
    }
    s
}

/// Whether `steps` steps at `f` × the critical step keep the kinetic energy bounded.
fn stable(poly: &str, eta: f64, f: f64, steps: usize) -> bool {
    let mut s = triangle(poly, eta);
    // the element limit alone: a lone triangle is all surface, so the automatic step also
    // combines the contact estimate into it (no contact acts here)
    let dt = f * timestep::critical(&s).element;
    let set = settings(dt, [0.0, 0.0]);
    let e0 = energy::kinetic(&s);
    for _ in 0..steps {
        s.step(&set);
    }
    let e = energy::kinetic(&s);
    e.is_finite() && e < 1e6 * e0
}

pub fn element_limit(quick: bool) -> Vec<Row> {
    let equi = "[[0.0, 0.0], [S, 0.0], [H, T]]";
    let cases: &[(&str, f64, f64)] = if quick {
        &[("equi", 1e-3, 0.0), ("equi", 1e-3, 4078.0)]
    } else {
        &[
            ("equi", 1e-3, 0.0),
            ("equi", 1e-3, 4078.0),
            ("equi", 2e-4, 4078.0),
            ("right", 1e-3, 16312.0),
        ]
    };
    let steps = 4000;
    let mut rows = Vec::new();
    for &(shape, size, eta) in cases {
        let t0 = Instant::now();
        let poly = match shape {
            "equi" => equi
                .replace('S', &format!("{size:e}"))
                .replace('H', &format!("{:e}", size / 2.0))
                .replace('T', &format!("{:e}", size * 3f64.sqrt() / 2.0)),
            _ => format!("[[0.0, 0.0], [{size:e}, 0.0], [0.0, {size:e}]]"),
        };
        let (mut lo, mut hi) = (0.8, 1.3);
        assert!(stable(&poly, eta, lo, steps) && !stable(&poly, eta, hi, steps));
        for _ in 0..14 {
            let mid = 0.5 * (lo + hi);
            if stable(&poly, eta, mid, steps) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let measured = 0.5 * (lo + hi);
        // on the safe side by up to 1.7 %: compare with the middle of [1, 1.02]
        let mut r = row(
            "stability limit",
            &format!("dt_max/dt_crit {shape} {:.1} mm eta {eta}", size * 1e3),
            1.01,
            measured,
            1e-2,
        );
        r.seconds = t0.elapsed().as_secs_f64();
        rows.push(r);
    }
    rows
}

#[cfg(test)]
mod tests {
    /// Undamped and damped: the measured limit lies in [1, 1.02] × the critical step.
    #[test]
    fn critical_step_is_the_measured_stability_limit() {
        for r in super::element_limit(true) {
            assert!(r.pass(), "{r:?}");
        }
    }
}
