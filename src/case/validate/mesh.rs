//! `[mesh]`: the target element size and the angle bound of the refinement.

use super::check::Check;
use super::R;
use crate::case::defaults as D;
use crate::case::raw::RawMesh;
use crate::case::MeshSpec;

pub(super) fn validate_mesh(c: &Check, rm: RawMesh) -> R<MeshSpec> {
    Ok(MeshSpec {
        element_size: c.range(
            "mesh.element_size",
            rm.element_size.unwrap_or(D::ELEMENT_SIZE),
            0.0,
            1.0,
            false,
            true,
            "element size (fraction of a particle's diameter)",
        )?,
        min_angle: c.range(
            "mesh.min_angle",
            rm.min_angle.unwrap_or(D::MIN_ANGLE),
            0.0,
            30.0,
            false,
            true,
            "minimum angle (degrees; the mesher guarantees up to 30)",
        )?,
    })
}
