//! VTK XML unstructured grids of triangles (and of line cells, for joints) through vtkio, and
//! `.pvd` collections written as plain XML. Uncompressed, so the bytes depend only on the data.

use super::atomic;
use crate::error::RunError;
use crate::geom::Vec2;
use std::path::Path;
use vtkio::model::*;

/// One data array attached to cells or points.
pub enum Field<'a> {
    I32(&'a str, Vec<i32>),
    /// name, number of components, values (len = components × count)
    F64(&'a str, u32, Vec<f64>),
}

fn attribute(f: Field) -> Attribute {
    match f {
        Field::I32(name, v) => Attribute::scalars(name, 1).with_data(v),
        Field::F64(name, 1, v) => Attribute::scalars(name, 1).with_data(v),
        Field::F64(name, 3, v) => Attribute::vectors(name).with_data(v),
        Field::F64(name, n, v) => Attribute::generic(name, n).with_data(v),
    }
}

/// Encodes an unstructured grid whose cells all have `nodes_per_cell` nodes (3: triangles,
/// 2: lines). Points get z = 0.
pub fn encode<const N: usize>(
    points: &[Vec2],
    cells: &[[u32; N]],
    cell_data: Vec<Field>,
    point_data: Vec<Field>,
) -> Result<Vec<u8>, RunError> {
    let pts: Vec<f64> = points.iter().flat_map(|p| [p[0], p[1], 0.0]).collect();
    let connectivity: Vec<u64> = cells
        .iter()
        .flat_map(|c| c.iter().map(|&i| i as u64))
        .collect();
    let offsets: Vec<u64> = (1..=cells.len() as u64).map(|i| i * N as u64).collect();
    let ty = if N == 3 {
        CellType::Triangle
    } else {
        CellType::Line
    };
    let vtk = Vtk {
        version: Version::new_xml(1, 0),
        title: String::new(),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::inline(UnstructuredGridPiece {
            points: IOBuffer::F64(pts),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity,
                    offsets,
                },
                types: vec![ty; cells.len()],
            },
            data: Attributes {
                point: point_data.into_iter().map(attribute).collect(),
                cell: cell_data.into_iter().map(attribute).collect(),
            },
        }),
    };
    let mut buf = Vec::new();
    vtk.write_xml(&mut buf)
        .map_err(|e| RunError::Other(format!("cannot encode VTK data: {e}")))?;
    Ok(buf)
}

/// Writes a triangle grid atomically.
pub fn write_triangles(
    path: &Path,
    points: &[Vec2],
    tris: &[[u32; 3]],
    cell_data: Vec<Field>,
    point_data: Vec<Field>,
) -> Result<(), RunError> {
    atomic::write(path, &encode(points, tris, cell_data, point_data)?)
}

/// Writes a ParaView collection: one `<DataSet timestep=… file=…/>` per frame, in order.
pub fn write_pvd(path: &Path, frames: &[(f64, String)]) -> Result<(), RunError> {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
    for (t, file) in frames {
        s.push_str(&format!(
            "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{file}\"/>\n"
        ));
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    atomic::write(path, s.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn triangles_read_back() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("t.vtu");
        let pts = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]];
        let tris = [[0u32, 1, 2], [1, 3, 2]];
        write_triangles(
            &p,
            &pts,
            &tris,
            vec![Field::I32("particle", vec![3, -1])],
            vec![Field::F64("velocity", 3, vec![0.0; 12])],
        )
        .unwrap();
        let vtk = Vtk::import(&p).unwrap();
        let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
            panic!("not a grid")
        };
        let Piece::Inline(piece) = &pieces[0] else {
            panic!("not inline")
        };
        assert_eq!(piece.num_points(), 4);
        assert_eq!(piece.cells.types, vec![CellType::Triangle; 2]);
        let Attribute::DataArray(a) = &piece.data.cell[0] else {
            panic!()
        };
        assert_eq!(a.name, "particle");
        assert_eq!(a.data.clone().into_vec::<i32>().unwrap(), vec![3, -1]);
    }
}
