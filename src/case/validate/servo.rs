//! The keys of the servo-controlled stages: `kind = "biaxial"` (`confining_stress`,
//! `platen_velocity`, `until_strain`) and the four walls it needs.

use super::check::Check;
use super::R;
use crate::case::defaults as D;
use crate::case::raw::RawStage;
use crate::case::{StageKind, WALLS};

/// An error unless every wall `bottom`, `left`, `right`, `top` is a body of the case.
pub(super) fn require_walls(c: &Check, key: &str, kind: &str, bodies: &[String]) -> R<()> {
    let missing: Vec<&str> = WALLS
        .iter()
        .copied()
        .filter(|w| !bodies.iter().any(|b| b == w))
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    Err(c.err(key, format!("a {kind} stage needs bodies named bottom, left, right and top (a [sample] with walls, or [[body]] entries); missing: {}", missing.join(", "))))
}

/// The biaxial stage's own keys; `k` builds a key path of this stage.
pub(super) fn biaxial(
    c: &Check,
    k: &dyn Fn(&str) -> String,
    s: &RawStage,
    bodies: &[String],
) -> R<StageKind> {
    require_walls(c, &k("kind"), "biaxial", bodies)?;
    Ok(StageKind::Biaxial {
        confining_stress: c.positive(
            &k("confining_stress"),
            s.confining_stress.unwrap_or(D::CONFINING_STRESS),
            "confining stress (Pa, compression positive)",
        )?,
        platen_velocity: c.positive(
            &k("platen_velocity"),
            s.platen_velocity.unwrap_or(D::PLATEN_VELOCITY),
            "platen velocity (m/s, downward)",
        )?,
        until_strain: super::stage::until_strain(c, &k("until_strain"), s)?,
    })
}
