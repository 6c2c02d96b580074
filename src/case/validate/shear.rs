//! The keys of the direct shear stage, `kind = "shear"` (`normal_stress`, `shear_velocity`,
//! `until_displacement`), and the shear box it needs (`docs/theory.md` §10).

use super::check::Check;
use super::R;
use crate::case::defaults as D;
use crate::case::raw::RawStage;
use crate::case::{BodySpec, Container, SampleSpec, StageKind, SHEAR_BOX};

/// What the stages need to know of the case's shear box.
pub(super) struct ShearBox {
    /// The sample generates a shear box (`sample.container = "shear_box"` with walls).
    pub generated: bool,
    /// The box's inner width (m): the generated box's, else the x-extent of a `[[body]]` named
    /// `top` (the platen spans the box); `None` without either.
    pub width: Option<f64>,
}

impl ShearBox {
    /// The case's shear box, from its sample and its bodies.
    pub fn of(sample: Option<&SampleSpec>, bodies: &[BodySpec]) -> ShearBox {
        let generated = sample.is_some_and(|s| s.walls && s.container == Container::ShearBox);
        let width = match sample {
            Some(s) if generated => Some(s.width),
            _ => bodies.iter().find(|b| b.name == "top").map(|b| {
                let xs = b.polygon.iter().map(|p| p[0]);
                xs.clone().fold(f64::NEG_INFINITY, f64::max) - xs.fold(f64::INFINITY, f64::min)
            }),
        };
        ShearBox { generated, width }
    }

    /// An error when the sample generates a shear box: a stage of `kind` needs the box of four
    /// walls.
    pub fn refuse_in(&self, c: &Check, key: &str, kind: &str) -> R<()> {
        if self.generated {
            return Err(c.err(key, format!("a {kind} stage needs the box of four walls (bottom, left, right, top), but sample.container = \"shear_box\" makes a shear box (lower, upper, top): use kind = \"shear\", or sample.container = \"box\"")));
        }
        Ok(())
    }
}

/// The shear stage's own keys; `k` builds a key path of this stage.
pub(super) fn shear(
    c: &Check,
    k: &dyn Fn(&str) -> String,
    s: &RawStage,
    bodies: &[String],
    shear_box: &ShearBox,
) -> R<StageKind> {
    let missing: Vec<&str> = SHEAR_BOX
        .iter()
        .copied()
        .filter(|w| !bodies.iter().any(|b| b == w))
        .collect();
    if !missing.is_empty() {
        return Err(c.err(&k("kind"), format!("a shear stage needs a shear box: sample.container = \"shear_box\", or [[body]] entries named lower, upper and top; missing: {}", missing.join(", "))));
    }
    let width = shear_box.width.unwrap_or(f64::NAN);
    let max = D::MAX_SHEAR_DISPLACEMENT_FRACTION * width;
    let until = s
        .until_displacement
        .unwrap_or(D::UNTIL_DISPLACEMENT_FRACTION * width);
    let until = c.positive(&k("until_displacement"), until, "until_displacement (m)")?;
    if until > max {
        return Err(c.err(
            &k("until_displacement"),
            format!("{until} m is more than {} of the box's inner width {width} m ({} m): beyond it the shear box opens", D::MAX_SHEAR_DISPLACEMENT_FRACTION, (max * 1e9).round() / 1e9),
        ));
    }
    Ok(StageKind::Shear {
        normal_stress: c.positive(
            &k("normal_stress"),
            s.normal_stress.unwrap_or(D::NORMAL_STRESS),
            "normal stress (Pa, compression positive)",
        )?,
        shear_velocity: c.positive(
            &k("shear_velocity"),
            s.shear_velocity.unwrap_or(D::SHEAR_VELOCITY),
            "shear velocity (m/s, the lower half's speed along +x)",
        )?,
        until_displacement: until,
    })
}
