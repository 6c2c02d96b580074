//! The generated sample as VTU files: `sample.vtu` (shrunken) and `sample_inflated.vtu`.

use super::vtu;
use crate::case::Case;
use crate::error::RunError;
use crate::geom::Vec2;
use crate::scene::Scene;

/// `sample.vtu` (shrunken particles) and `sample_inflated.vtu`, with cell data `particle`.
pub fn write(case: &Case, scene: &Scene) -> Result<(), RunError> {
    for (file, shrunk) in [("sample.vtu", true), ("sample_inflated.vtu", false)] {
        let mut pts: Vec<Vec2> = Vec::with_capacity(scene.nodes());
        let mut tris = Vec::with_capacity(scene.triangles());
        let mut ids = Vec::with_capacity(scene.triangles());
        for b in &scene.bodies {
            let base = pts.len() as u32;
            match (&b.shrunk, shrunk) {
                (Some(s), true) => pts.extend_from_slice(s),
                _ => pts.extend_from_slice(&b.mesh.nodes),
            }
            tris.extend(
                b.mesh
                    .tris
                    .iter()
                    .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
            );
            ids.extend(std::iter::repeat_n(b.id, b.mesh.tris.len()));
        }
        vtu::write_triangles(
            &case.run.output.join(file),
            &pts,
            &tris,
            vec![vtu::Field::I32("particle", ids)],
            vec![],
        )?;
    }
    Ok(())
}
