//! `[fracture]`: the joint law's strengths, friction, fracture energies and penalty.

use super::check::Check;
use super::R;
use crate::case::defaults as D;
use crate::case::raw::RawFracture;
use crate::case::{FractureSpec, Material};

pub(super) fn validate_fracture(
    c: &Check,
    f: RawFracture,
    materials: &[Material],
) -> R<FractureSpec> {
    let max_e = materials.iter().map(|m| m.young).fold(0.0, f64::max);
    Ok(FractureSpec {
        tensile_strength: c.positive(
            "fracture.tensile_strength",
            f.tensile_strength.unwrap_or(D::TENSILE_STRENGTH),
            "tensile strength",
        )?,
        cohesion: c.positive(
            "fracture.cohesion",
            f.cohesion.unwrap_or(D::COHESION),
            "cohesion",
        )?,
        internal_friction_angle: c
            .range(
                "fracture.internal_friction_angle",
                f.internal_friction_angle
                    .unwrap_or(D::INTERNAL_FRICTION_ANGLE),
                0.0,
                90.0,
                true,
                false,
                "internal friction angle (degrees)",
            )?
            .to_radians(),
        fracture_energy_i: c.positive(
            "fracture.fracture_energy_i",
            f.fracture_energy_i.unwrap_or(D::FRACTURE_ENERGY_I),
            "mode I fracture energy",
        )?,
        fracture_energy_ii: c.positive(
            "fracture.fracture_energy_ii",
            f.fracture_energy_ii.unwrap_or(D::FRACTURE_ENERGY_II),
            "mode II fracture energy",
        )?,
        joint_penalty: c.positive(
            "fracture.joint_penalty",
            f.joint_penalty
                .unwrap_or(D::JOINT_PENALTY_FACTOR * max_e.max(1.0)),
            "joint penalty",
        )?,
    })
}
