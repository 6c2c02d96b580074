//! The servo-controlled walls (`docs/theory.md` §9): a servo platen holding a stress on an
//! elastic block, and a biaxial test of an elastic block, whose plane-strain E and ν are known.

use super::elastic::row;
use super::threads::on_one_and_two;
use super::{auto_dt, settings, setup, timed, Row};
use crate::protocol::servo;

const E: f64 = 20e9;
const NU: f64 = 0.2;
/// The target stress, Pa.
const TARGET: f64 = 1e6;

/// The 0.1 m elastic block of the elastic problems, in a box of walls; `walls` names the walls
/// (each `"fixed"` unless `motion` gives a motion for it) and `extra` is appended.
fn block(walls: &[&str], motion: &str, extra: &str) -> String {
    let poly = |w: &str| match w {
        "bottom" => "[[-0.02, -0.02], [0.12, -0.02], [0.12, 0.0], [-0.02, 0.0]]",
        "top" => "[[-0.02, 0.1], [0.12, 0.1], [0.12, 0.12], [-0.02, 0.12]]",
        "left" => "[[-0.02, 0.0], [0.0, 0.0], [0.0, 0.1], [-0.02, 0.1]]",
        _ => "[[0.1, 0.0], [0.12, 0.0], [0.12, 0.1], [0.1, 0.1]]",
    };
    let mut text = String::from(
        "[materials.rock]\ndamping = 80000.0\n[contact]\nfriction_angle = 0.0\nnormal_penalty = 200e9\n\
         [solver]\nsafety = 0.2\n\
         [[body]]\nname = \"block\"\npolygon = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]\nelement_size = 0.025\n",
    );
    for w in walls {
        let m = if *w == "top" { motion } else { "\"fixed\"" };
        text.push_str(&format!(
            "[[body]]\nname = \"{w}\"\npolygon = {}\nmotion = {m}\nelement_size = 0.02\n",
            poly(w)
        ));
    }
    text.push_str(extra);
    text
}

/// A servo platen pressing an elastic block onto a fixed base to 1 MPa: the held stress over
/// the last tenth of the run within 0.5 % of the target (steady state), and the largest stress
/// at most 5 % above it (overshoot).
pub fn hold(quick: bool) -> Vec<Row> {
    timed(|| {
        let motion = format!("{{ servo_stress = {TARGET:e}, servo_max_velocity = 0.05 }}");
        let (_case, mut s) = setup(&block(&["bottom", "top"], &motion, ""));
        let dt = auto_dt(&s, 0.2);
        let walls = servo::walls(&s);
        let set = settings(dt, [0.0, 0.0]);
        let steps = if quick { 16000 } else { 24000 };
        let (mut peak, mut tail, mut n) = (0.0f64, 0.0, 0);
        for i in 0..steps {
            s.step(&set);
            servo::update(&mut s, &walls, dt);
            let sigma = servo::stress(&s, &walls[0], &s.body_forces());
            peak = peak.max(sigma);
            if i >= steps - steps / 10 {
                tail += sigma;
                n += 1;
            }
        }
        vec![
            row(
                "servo hold",
                "steady stress Pa",
                TARGET,
                tail / n as f64,
                5e-3,
            ),
            row(
                "servo hold",
                "overshoot (max/target - 1)",
                0.0,
                peak / TARGET - 1.0,
                5e-2,
            ),
        ]
    })
}

/// A biaxial stage on the elastic block at σ3 = 1 MPa to 0.02 % axial strain: the Young's
/// modulus and Poisson's ratio of plane-strain Hooke's law fitted to the stage's rows, within
/// 1 % (the contact layers' compliance, ~0.4 % of the axial strain, and the dynamics of the
/// loading are the error sources); and the side walls held at σ3 within 1 % while the block
/// shears and widens (the largest `servo_error` of the rows; a purely proportional law,
/// `docs/theory.md` §9.1, lags this loading by 2.7 %). The case runs on one thread and on two;
/// the rows come from the two-thread run, and a fourth row counts the files that differ.
pub fn biaxial() -> Vec<Row> {
    timed(|| {
        let stage =
            "[[stage]]\nkind = \"biaxial\"\nconfining_stress = 1e6\nplaten_velocity = 0.005\n\
                     until_strain = 2e-4\nrecord_every = 50\nmax_steps = 200000\n";
        let text = block(&["bottom", "left", "right", "top"], "\"fixed\"", stage);
        let (out, same) = on_one_and_two("biaxial elastic", &text, "biaxial");
        let get = |k: &str| {
            out.as_ref()
                .and_then(|o| o.stage[k].as_f64())
                .unwrap_or(f64::NAN)
        };
        vec![
            row(
                "biaxial elastic",
                "Young's modulus Pa",
                E,
                get("young"),
                1e-2,
            ),
            row(
                "biaxial elastic",
                "Poisson's ratio",
                NU,
                get("poisson"),
                1e-2,
            ),
            row(
                "biaxial elastic",
                "sigma3 error while shearing",
                0.0,
                get("max_servo_error"),
                1e-2,
            ),
            same,
        ]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn servo_holds_its_target_without_overshoot() {
        for r in hold(true) {
            eprintln!("{r:?}");
            assert!(r.pass(), "{r:?}");
        }
    }

    #[test]
    fn biaxial_elastic_block_gives_e_and_nu() {
        for r in biaxial() {
            eprintln!("{r:?}");
            assert!(r.pass(), "{r:?}");
        }
    }
}
