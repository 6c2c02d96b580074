//! VTK XML unstructured grids (fdem's frames and sample files), read through vtkio: the point
//! coordinates, the connectivity and every point and cell data array, by name.

use super::report::{Problem, Report};
use super::tolerance::Tolerances;
use crate::error::CaseError;
use std::path::Path;
use vtkio::model::{Attribute, DataSet, IOBuffer, UnstructuredGridPiece, VertexNumbers};

/// The arrays of one grid: (item name, components per tuple, values), in file order.
struct Grid {
    points: usize,
    cells: usize,
    arrays: Vec<(String, usize, Vec<f64>)>,
}

fn numbers(path: &Path, what: &str, b: &IOBuffer) -> Result<Vec<f64>, CaseError> {
    b.cast_into::<f64>()
        .ok_or_else(|| CaseError::new(format!("{}: array {what} is not numeric", path.display())))
}

/// Reads the one piece of the unstructured grid at `path`.
fn read(path: &Path) -> Result<Grid, CaseError> {
    let bad = |m: String| CaseError::new(format!("{}: {m}", path.display()));
    let vtk =
        vtkio::Vtk::import(path).map_err(|e| bad(format!("cannot read the VTK file: {e}")))?;
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        return Err(bad("not an unstructured grid".into()));
    };
    let mut list = pieces.into_iter();
    let (Some(piece), None) = (list.next(), list.next()) else {
        return Err(bad("expected exactly one piece".into()));
    };
    let p: UnstructuredGridPiece = piece
        .into_loaded_piece_data(None)
        .map_err(|e| bad(format!("cannot load the piece: {e}")))?;
    let points = numbers(path, "Points", &p.points)?;
    let (connectivity, cells) = match &p.cells.cell_verts {
        VertexNumbers::XML {
            connectivity,
            offsets,
        } => (
            connectivity.iter().map(|&i| i as f64).collect(),
            offsets.len(),
        ),
        VertexNumbers::Legacy {
            num_cells,
            vertices,
        } => (
            vertices.iter().map(|&i| i as f64).collect(),
            *num_cells as usize,
        ),
    };
    let mut arrays = vec![
        ("points".to_string(), 3, points),
        ("connectivity".to_string(), 1, connectivity),
    ];
    let n_points = arrays[0].2.len() / 3;
    for (kind, attrs) in [("point", &p.data.point), ("cell", &p.data.cell)] {
        for a in attrs {
            if let Attribute::DataArray(d) = a {
                let name = format!("{kind}:{}", d.name);
                let v = numbers(path, &name, &d.data)?;
                arrays.push((name, d.elem.num_comp().max(1) as usize, v));
            }
        }
    }
    Ok(Grid {
        points: n_points,
        cells,
        arrays,
    })
}

/// Compares the VTU file `name` of the two folders.
pub fn compare(
    name: &str,
    reference: &Path,
    result: &Path,
    tol: &Tolerances,
    report: &mut Report,
) -> Result<(), CaseError> {
    let (a, b) = (read(reference)?, read(result)?);
    for (what, x, y) in [("points", a.points, b.points), ("cells", a.cells, b.cells)] {
        if x != y {
            report.problems.push(Problem::Count {
                file: name.to_string(),
                what: what.to_string(),
                reference: x,
                result: y,
            });
        }
    }
    let find = |g: &Grid, n: &str| g.arrays.iter().position(|(m, _, _)| m == n);
    for (n, _, _) in b.arrays.iter().filter(|(n, _, _)| find(&a, n).is_none()) {
        report.extra(name, format!("array {n}"), true);
    }
    for (n, comps, va) in &a.arrays {
        let Some(j) = find(&b, n) else {
            report.problems.push(Problem::Missing {
                file: name.to_string(),
                item: format!("array {n}"),
            });
            continue;
        };
        if tol.ignored(name, n) {
            continue;
        }
        let vb = &b.arrays[j].2;
        if va.len() != vb.len() {
            report.problems.push(Problem::Count {
                file: name.to_string(),
                what: format!("values of {n}"),
                reference: va.len(),
                result: vb.len(),
            });
        }
        let t = tol.get(name, n);
        for (k, (x, y)) in va.iter().zip(vb).enumerate() {
            report.value(name, n, Some(k / comps), *x, *y, t);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::tolerance::Tolerance;
    use crate::geom::Vec2;
    use crate::io::vtu::{encode, Field};

    /// Writes a two-triangle grid with cell data `sigma1` (and `particle` when `particle`).
    fn grid(dir: &Path, name: &str, sigma1: [f64; 2], particle: bool) -> std::path::PathBuf {
        let pts: [Vec2; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let mut cells = vec![Field::F64("sigma1", 1, sigma1.to_vec())];
        if particle {
            cells.push(Field::I32("particle", vec![0, 1]));
        }
        let vel = vec![Field::F64("velocity", 3, vec![0.5; 12])];
        let bytes = encode(&pts, &[[0, 1, 2], [0, 2, 3]], cells, vel).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    #[test]
    fn arrays_are_compared_by_name_and_index() {
        let d = tempfile::tempdir().unwrap();
        let a = grid(d.path(), "a.vtu", [1e6, 2e6], true);
        let b = grid(d.path(), "b.vtu", [1e6, 2.1e6], false);
        let mut r = Report::default();
        let t = Tolerances::uniform(Tolerance::default());
        compare("f.vtu", &a, &a, &t, &mut r).unwrap();
        assert!(r.passed() && r.values() == 12 + 6 + 2 + 2 + 12, "{r}");
        let mut r = Report::default();
        compare("f.vtu", &a, &b, &t, &mut r).unwrap();
        let w = &r.largest()[0];
        assert_eq!(
            (w.item.as_str(), w.row, w.result),
            ("cell:sigma1", Some(1), 2.1e6)
        );
        assert_eq!(r.outside(), 1);
        assert_eq!(
            r.problems,
            [Problem::Missing {
                file: "f.vtu".into(),
                item: "array cell:particle".into()
            }]
        );
    }
}
