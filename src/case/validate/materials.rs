//! `[materials.NAME]` and `[contact]`: the constitutive and contact constants.

use super::check::Check;
use super::R;
use crate::case::defaults as D;
use crate::case::raw::{RawContact, RawMaterial};
use crate::case::{ContactSpec, Material, Plane};
use crate::contact::TangentialModel;
use std::collections::BTreeMap;

/// Materials in name order (the map's order).
pub(super) fn validate_materials(
    c: &Check,
    raw: BTreeMap<String, RawMaterial>,
) -> R<Vec<Material>> {
    let mut materials = Vec::new();
    for (mname, m) in raw {
        let k = |f: &str| format!("materials.{mname}.{f}");
        if mname.is_empty() {
            return Err(c.err("materials", "a material's name must not be empty"));
        }
        materials.push(Material {
            density: c.positive(&k("density"), m.density.unwrap_or(D::DENSITY), "density")?,
            young: c.positive(&k("young"), m.young.unwrap_or(D::YOUNG), "Young's modulus")?,
            poisson: c.range(
                &k("poisson"),
                m.poisson.unwrap_or(D::POISSON),
                -1.0,
                0.5,
                false,
                false,
                "Poisson's ratio",
            )?,
            damping: c.non_negative(&k("damping"), m.damping.unwrap_or(D::DAMPING), "damping")?,
            plane: match m.plane.as_deref() {
                None | Some("strain") => Plane::Strain,
                Some("stress") => Plane::Stress,
                Some(other) => {
                    return Err(c.err(
                        &k("plane"),
                        format!("unknown idealisation \"{other}\"; allowed: \"strain\" (plane strain, the default), \"stress\" (plane stress)"),
                    ))
                }
            },
            name: mname,
        });
    }
    Ok(materials)
}

pub(super) fn validate_contact(c: &Check, rc: RawContact) -> R<ContactSpec> {
    let friction_angle = c.range(
        "contact.friction_angle",
        rc.friction_angle.unwrap_or(D::FRICTION_ANGLE),
        0.0,
        90.0,
        true,
        false,
        "friction angle (degrees)",
    )?;
    let wall_friction_angle = c.range(
        "contact.wall_friction_angle",
        rc.wall_friction_angle.unwrap_or(friction_angle),
        0.0,
        90.0,
        true,
        false,
        "wall friction angle (degrees)",
    )?;
    Ok(ContactSpec {
        friction_angle: friction_angle.to_radians(),
        wall_friction_angle: wall_friction_angle.to_radians(),
        normal_penalty: c.positive(
            "contact.normal_penalty",
            rc.normal_penalty.unwrap_or(D::NORMAL_PENALTY),
            "normal penalty",
        )?,
        tangential_penalty: c.non_negative(
            "contact.tangential_penalty",
            rc.tangential_penalty.unwrap_or(D::TANGENTIAL_PENALTY),
            "tangential penalty",
        )?,
        tangential_model: match rc.tangential_model.as_deref() {
            None | Some("fdem") => TangentialModel::Fdem,
            Some("y2d") => TangentialModel::Y2d,
            Some(other) => {
                return Err(c.err(
                    "contact.tangential_model",
                    format!("unknown tangential model \"{other}\"; allowed: \"fdem\" (k_t = 3 p_t l / h_t, the default), \"y2d\" (k_t = p_t L^2, Y2D / Y-Geo)"),
                ))
            }
        },
    })
}
