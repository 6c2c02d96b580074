//! Single joint element (problem 11, issue 5 §6): a 10 mm joint pulled apart, and one sheared at
//! zero normal stress, by slow prescribed displacement. Peak traction = f_t at δ_p = 2hf_t/p and
//! f_s = c at s_p (tolerance 1e-6: the law is exact, the increments are fine); energy dissipated
//! = G_I and G_II (tolerance 1 %, the issue allows 5 %: the softening lengths are chosen so that it
//! is exact, and the tolerance covers the displacement increments).

use super::elastic::row;
use super::{timed, Row};
use crate::fracture::joint::{joint_forces, JointLaw, JointState};

const H: f64 = 0.01;

/// Pulls (normal = true) or shears a joint of length H in `n` increments up to `max`; returns
/// (peak traction, displacement at the peak, energy per unit area from the tractions, from the
/// kernel's bookkeeping, broken).
fn drive(law: &JointLaw, normal: bool, max: f64, n: usize) -> (f64, f64, f64, f64, bool) {
    let mut st = JointState::default();
    let (mut peak, mut at, mut work, mut booked, mut prev) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
    let mut last_u = 0.0;
    for i in 0..=n {
        let u = max * i as f64 / n as f64;
        let (o, s) = if normal { (u, 0.0) } else { (0.0, u) };
        // face A on the x axis (i0 → i1), face B displaced by (s, o): nodes i2 = (h+s, o), i3 = (s, o)
        let x = [[0.0, 0.0], [H, 0.0], [H + s, o], [s, o]];
        let mut f = [[0.0; 2]; 4];
        let out = joint_forces(&x, law, &mut st, &mut f);
        booked += out.dissipated;
        let t = if normal { -f[2][1] } else { -f[2][0] } / (0.5 * H);
        if t > peak {
            peak = t;
            at = u;
        }
        work += 0.5 * (t + prev) * (u - last_u);
        prev = t;
        last_u = u;
        if st.broken {
            return (peak, at, work, booked / H, true);
        }
    }
    (peak, at, work, booked / H, false)
}

pub fn single_joint() -> Vec<Row> {
    timed(|| {
        let law = JointLaw {
            ft: 5e6,
            cohesion: 20e6,
            mu_i: 30f64.to_radians().tan(),
            gi: 10.0,
            gii: 50.0,
            penalty: 2e11,
        };
        let dp = 2.0 * H * law.ft / law.penalty;
        let (peak, at, work, booked, broken) = drive(&law, true, 20.0 * law.gi / law.ft, 200_000);
        let sp = 2.0 * H * law.cohesion / law.penalty;
        let (speak, sat, swork, sbooked, sbroken) =
            drive(&law, false, 20.0 * law.gii / law.cohesion, 200_000);
        vec![
            row("joint mode I", "peak traction Pa", law.ft, peak, 1e-6),
            row("joint mode I", "opening at the peak m", dp, at, 1e-3),
            row(
                "joint mode I",
                "dissipated energy J/m2 (tractions)",
                law.gi,
                work,
                1e-2,
            ),
            row(
                "joint mode I",
                "dissipated energy J/m2 (bookkeeping)",
                law.gi,
                booked,
                1e-2,
            ),
            row(
                "joint mode I",
                "broken (1 = yes)",
                1.0,
                broken as u8 as f64,
                0.0,
            ),
            row(
                "joint mode II",
                "peak shear traction Pa",
                law.cohesion,
                speak,
                1e-6,
            ),
            row("joint mode II", "slip at the peak m", sp, sat, 1e-3),
            row(
                "joint mode II",
                "dissipated energy J/m2 (tractions)",
                law.gii,
                swork,
                1e-2,
            ),
            row(
                "joint mode II",
                "dissipated energy J/m2 (bookkeeping)",
                law.gii,
                sbooked,
                1e-2,
            ),
            row(
                "joint mode II",
                "broken (1 = yes)",
                1.0,
                sbroken as u8 as f64,
                0.0,
            ),
        ]
    })
}
