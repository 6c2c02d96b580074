//! The direct shear test on two stacked elastic blocks (`docs/theory.md` §10): the lower block
//! fills the lower half of a shear box, the upper block the upper half; the walls are
//! frictionless, so once the interface slides the lower half's reaction is μ N and the stage's
//! τ/σ_n is tan φ of the blocks' contact.

use super::elastic::row;
use super::threads::on_one_and_two;
use super::{timed, Row};

/// The friction angle of the blocks' contact, degrees.
const PHI: f64 = 30.0;

/// The case: a U-shaped lower half and a ∩-shaped upper half (its bridge clear above the
/// platen; kinematic bodies do not touch each other) with a 4 mm gap centred on the
/// interface at y = 0.05, the platen `top`, and the two 0.1 × 0.05 m blocks.
fn case() -> String {
    let body = |name: &str, poly: &str, motion: &str, size: f64| {
        format!("[[body]]\nname = \"{name}\"\npolygon = {poly}\nmotion = {motion}\nelement_size = {size}\n")
    };
    let mut text = format!(
        "[materials.rock]\ndamping = 80000.0\n[contact]\nfriction_angle = {PHI}\nwall_friction_angle = 0.0\n\
         normal_penalty = 200e9\n[solver]\nsafety = 0.2\n"
    );
    text += &body(
        "below",
        "[[0.0, 0.0], [0.1, 0.0], [0.1, 0.05], [0.0, 0.05]]",
        "\"free\"",
        0.025,
    );
    text += &body(
        "above",
        "[[0.0, 0.05], [0.1, 0.05], [0.1, 0.1], [0.0, 0.1]]",
        "\"free\"",
        0.025,
    );
    text += &body("lower", "[[-0.02, -0.02], [0.12, -0.02], [0.12, 0.048], [0.1, 0.048], [0.1, 0.0], [0.0, 0.0], [0.0, 0.048], [-0.02, 0.048]]", "\"fixed\"", 0.02);
    text += &body("upper", "[[-0.03, 0.052], [0.0, 0.052], [0.0, 0.14], [0.1, 0.14], [0.1, 0.052], [0.13, 0.052], [0.13, 0.16], [-0.03, 0.16]]", "\"fixed\"", 0.02);
    text += &body(
        "top",
        "[[0.0, 0.1], [0.1, 0.1], [0.1, 0.12], [0.0, 0.12]]",
        "\"fixed\"",
        0.02,
    );
    text += "[[stage]]\nkind = \"shear\"\nnormal_stress = 1e6\nshear_velocity = 0.01\n\
             until_displacement = 5e-5\ngravity = [0.0, 0.0]\nrecord_every = 50\nmax_steps = 200000\n";
    text
}

/// The residual τ/σ_n of the sliding blocks against tan φ, within 1 % (the blocks' elastic
/// shear before the slip, a few µm, is left behind the residual window); and the files that
/// differ between a run on one thread and one on two (the rows come from the two-thread run).
pub fn blocks() -> Vec<Row> {
    timed(|| {
        let (out, same) = on_one_and_two("direct shear blocks", &case(), "shear");
        let get = |k: &str| {
            out.as_ref()
                .and_then(|o| o.stage[k].as_f64())
                .unwrap_or(f64::NAN)
        };
        vec![
            row(
                "direct shear blocks",
                "residual tau/sigma_n",
                PHI.to_radians().tan(),
                get("residual_stress_ratio"),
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
    fn sliding_blocks_give_tan_phi() {
        for r in blocks() {
            eprintln!("{r:?}");
            assert!(r.pass(), "{r:?}");
        }
    }
}
