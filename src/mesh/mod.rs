//! Triangulation of particle outlines: constrained Delaunay triangulation with quality
//! refinement (Ruppert/Chew, via `spade`).
//!
//! [`mesh_polygon`] turns one simple polygon into a [`TriMesh`] of linear (CST) triangles:
//!
//! * **Orientation.** The polygon may come in either orientation. A clockwise input is reversed
//!   *keeping vertex 0 first*: the CCW polygon is `[p0, p(n-1), …, p1]`, i.e. mesh node `i`
//!   (for `i < n`) is input vertex `(n - i) % n`. `ccw_polygon` performs exactly this mapping.
//! * **Nodes.** `nodes[0..n]` are the (CCW) polygon vertices, bit-for-bit identical to the input;
//!   then the Steiner points that refinement put on the polygon edges, edge by edge (edge `i` runs
//!   from node `i` to node `(i + 1) % n`), each edge's points in order from its start vertex; then
//!   the interior nodes, sorted lexicographically by `(x, y)` (`f64::total_cmp`).
//! * **Boundary Steiner points.** Refinement may split polygon edges (never moves vertices), so
//!   the outline of the mesh (the body's contact surface) *is* the polygon. Spade places split
//!   points at `a·w0 + b·w1`, which is on the segment up to rounding; each one is checked against
//!   its edge and, if its distance from the edge's line exceeds `1e-13·L` (with `L` the edge's
//!   length or its largest coordinate magnitude, whichever is larger), it is projected onto the
//!   segment. [`TriMesh::sanity_check`] accepts a distance up to `1e-12·L`.
//! * **Triangles.** Counter-clockwise, each rotated so that its smallest node index comes first,
//!   then sorted lexicographically. The result depends only on the polygon and the parameters
//!   (and on spade's version), never on hash-set iteration order.
//! * **Size bound.** With a finite `max_edge` the refinement's maximum allowed triangle area is
//!   that of the equilateral triangle of side `max_edge`, `A_max = (√3/4)·max_edge²`. A triangle
//!   with area ≤ `A_max` and smallest angle ≥ θ has longest edge ≤ `max_edge·sqrt(√3·cot θ)`
//!   (1.93·max_edge for θ = 25°, 1.73·max_edge for θ = 30°); in practice it is ≈ 1.3–1.5·max_edge.
//! * **Angles.** Every triangle's smallest angle is ≥ `min_angle_deg` except triangles *at a
//!   sharp corner* (a polygon corner whose interior angle is below `min_angle_deg`): those that
//!   touch the corner vertex or have an edge joining the corner's two polygon edges
//!   (`at_corner`). Spade never refines a triangle whose shortest edge joins Steiner points on
//!   the two edges of one corner, *whatever the corner's angle*; so when such a triangle sits at
//!   a corner that is not sharp, refinement is run again (the earlier Steiner points are then
//!   plain input vertices to spade), up to 4 passes in all.
//! * **Termination.** A minimum required area (triangles below it are never split for their
//!   angles) of `1e-3·(√3/4)·lfs²`, with `lfs` the polygon's smallest local feature (shortest edge
//!   or smallest vertex–non-incident-edge distance), and a cap on the number of inserted vertices
//!   (`10·n + 64 + 8·area/A_max` per pass) guarantee termination. If the cap is hit the (valid,
//!   but lower-quality) mesh is returned all the same; on the sample's particles it never is.

mod polygon;
mod quality;
#[cfg(test)]
mod tests;

use crate::geom::{self, Vec2};
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};
use std::collections::HashSet;

pub(crate) use polygon::{
    at_corner, ccw_polygon, line_dist, on_edge_scale, polygon_area, validate_polygon,
};
use polygon::{local_feature_size, sharp_corners, snap_to_edge};

/// Largest smallest-angle bound accepted by [`mesh_polygon`] (degrees). Delaunay refinement is
/// only known to terminate up to about 30° (at 34° spade runs into its vertex cap on typical
/// particles and leaves 16°–20° triangles behind).
pub const MAX_MIN_ANGLE_DEG: f64 = 30.0;

/// A triangle mesh of one polygon. See the module documentation for the node and triangle order.
#[derive(Clone, Debug, PartialEq)]
pub struct TriMesh {
    /// Polygon vertices (CCW, bit-identical to the input), then boundary Steiner points edge by
    /// edge, then interior nodes sorted by `(x, y)`.
    pub nodes: Vec<Vec2>,
    /// Counter-clockwise triangles, smallest index first, sorted lexicographically.
    pub tris: Vec<[u32; 3]>,
}

/// Why a polygon could not be meshed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// Fewer than three vertices.
    #[error("polygon has fewer than 3 vertices")]
    TooFewVertices,
    /// Two edges (`edge i` = vertex `i` → vertex `i+1` of the input) intersect, or two vertices
    /// coincide (then `edge_a`, `edge_b` are the edges starting at the two equal vertices).
    #[error("polygon edges {edge_a} and {edge_b} intersect (or share a repeated vertex)")]
    SelfIntersecting {
        /// The first edge.
        edge_a: usize,
        /// The second edge.
        edge_b: usize,
    },
    /// All vertices collinear.
    #[error("polygon has zero area (all vertices collinear)")]
    ZeroArea,
    /// The triangulation failed (the message says why).
    #[error("cannot mesh polygon: {0}")]
    Degenerate(String),
}

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// Meshes a simple polygon (either orientation, possibly non-convex) with a constrained Delaunay
/// triangulation refined until every triangle's smallest angle is ≥ `min_angle_deg` (except next
/// to polygon corners sharper than that) and its area is ≤ `(√3/4)·max_edge²`.
/// `max_edge = f64::INFINITY` disables the size bound. See the module docs for node/triangle order.
pub fn mesh_polygon(
    poly: &[Vec2],
    max_edge: f64,
    min_angle_deg: f64,
) -> Result<TriMesh, MeshError> {
    validate_polygon(poly)?;
    if max_edge.is_nan() || max_edge <= 0.0 {
        return Err(MeshError::Degenerate(format!(
            "max_edge = {max_edge} must be > 0"
        )));
    }
    if !(0.0..=MAX_MIN_ANGLE_DEG).contains(&min_angle_deg) {
        return Err(MeshError::Degenerate(format!(
            "min_angle_deg = {min_angle_deg} outside [0, {MAX_MIN_ANGLE_DEG}]"
        )));
    }
    let poly = ccw_polygon(poly);
    let n = poly.len();
    let area = polygon_area(&poly);

    let verts: Vec<Point2<f64>> = poly.iter().map(|p| Point2::new(p[0], p[1])).collect();
    let edges: Vec<[usize; 2]> = (0..n).map(|i| [i, (i + 1) % n]).collect();
    let mut cdt = Cdt::bulk_load_cdt(verts, edges)
        .map_err(|e| MeshError::Degenerate(format!("spade rejected the polygon: {e:?}")))?;
    if cdt.num_vertices() != n || cdt.num_constraints() != n {
        return Err(MeshError::Degenerate(
            "spade merged vertices or edges".into(),
        ));
    }

    let eq_area = 0.25 * 3f64.sqrt();
    let lfs = local_feature_size(&poly);
    let min_area = 1e-3 * eq_area * lfs * lfs;
    let mut params = RefinementParameters::<f64>::new()
        .exclude_outer_faces(true)
        .with_angle_limit(AngleLimit::from_deg(min_angle_deg))
        .with_min_required_area(min_area);
    // cap: generous multiple of the expected number of inserted vertices
    let mut expected = 10.0 * n as f64 + 64.0;
    if max_edge.is_finite() {
        let max_area = eq_area * max_edge * max_edge;
        params = params.with_max_allowed_area(max_area.max(min_area));
        expected += 8.0 * area / max_area;
    }
    if expected.is_nan() || expected >= 5e7 {
        return Err(MeshError::Degenerate(format!(
            "max_edge = {max_edge} would need too many elements"
        )));
    }
    params = params.with_max_additional_vertices(expected as usize);

    // Spade never refines a triangle whose shortest edge joins Steiner points on the two edges
    // of one polygon corner, whatever that corner's angle. Refining again (spade then treats the
    // earlier Steiner points as input vertices) fixes those at corners that are not sharp; stop
    // once every remaining skinny triangle sits at a corner sharper than the bound.
    let sharp = sharp_corners(&poly, min_angle_deg);
    let mut excluded = HashSet::new();
    for _pass in 0..MAX_PASSES {
        // Validated input should never make spade panic; keep a panic inside spade (e.g. a lost
        // precision assertion) from tearing down the whole sample generation.
        let p = params.clone();
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| cdt.refine(p)))
            .map_err(|_| MeshError::Degenerate("spade panicked during refinement".into()))?;
        excluded = result.excluded_faces.into_iter().collect();
        if !result.refinement_complete
            || !has_fixable_skinny(&cdt, &excluded, &poly, &sharp, min_angle_deg, min_area)
        {
            break;
        }
    }
    build_mesh(&cdt, &excluded, &poly)
}

/// Most refinement passes (see [`mesh_polygon`]).
const MAX_PASSES: usize = 4;

/// Whether some inner triangle violates the angle bound (as spade measures it: circumradius over
/// shortest edge) without being at a sharp corner or below the minimum required area.
fn has_fixable_skinny(
    cdt: &Cdt,
    excluded: &HashSet<spade::handles::FixedFaceHandle<spade::handles::InnerTag>>,
    poly: &[Vec2],
    sharp: &[usize],
    min_angle_deg: f64,
    min_area: f64,
) -> bool {
    let limit = AngleLimit::from_deg(min_angle_deg).radius_to_shortest_edge_limit();
    cdt.inner_faces().any(|f| {
        if excluded.contains(&f.fix()) || f.area() < min_area {
            return false;
        }
        let t = f.positions().map(|q| [q.x, q.y]);
        let l2 = (0..3)
            .map(|k| {
                let d = geom::sub(t[(k + 1) % 3], t[k]);
                geom::dot(d, d)
            })
            .fold(f64::INFINITY, f64::min);
        let (_, r2) = f.circumcircle();
        if r2 / l2 <= limit * limit {
            return false;
        }
        !sharp.iter().any(|&c| at_corner(t, poly, c))
    })
}

/// Extracts the non-excluded faces in handle order and renumbers into the canonical order.
fn build_mesh(
    cdt: &Cdt,
    excluded: &HashSet<spade::handles::FixedFaceHandle<spade::handles::InnerTag>>,
    poly: &[Vec2],
) -> Result<TriMesh, MeshError> {
    let n = poly.len();
    let nv = cdt.num_vertices();
    let pos = |i: usize| -> Vec2 {
        let p = cdt
            .vertex(spade::handles::FixedVertexHandle::from_index(i))
            .position();
        [p.x, p.y]
    };
    let mut raw: Vec<[usize; 3]> = Vec::with_capacity(2 * nv);
    for face in cdt.inner_faces() {
        if excluded.contains(&face.fix()) {
            continue;
        }
        let v = face.vertices().map(|v| v.fix().index());
        let o = geom::orient(pos(v[0]), pos(v[1]), pos(v[2]));
        if o > 0.0 {
            raw.push(v);
        } else if o < 0.0 {
            raw.push([v[0], v[2], v[1]]);
        } else {
            return Err(MeshError::Degenerate(
                "refinement produced a flat triangle".into(),
            ));
        }
    }
    if raw.is_empty() {
        return Err(MeshError::Degenerate(
            "no triangles inside the polygon".into(),
        ));
    }

    // Boundary loop: directed edges (CCW) that have no twin.
    let mut dir: Vec<(usize, usize)> = raw
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .collect();
    dir.sort_unstable();
    let has = |e: (usize, usize)| dir.binary_search(&e).is_ok();
    let mut next = vec![usize::MAX; nv];
    for &(a, b) in &dir {
        if !has((b, a)) {
            if next[a] != usize::MAX {
                return Err(MeshError::Degenerate(
                    "mesh boundary is not a simple loop".into(),
                ));
            }
            next[a] = b;
        }
    }
    // Walk from vertex 0: must meet 1, 2, …, n-1 in order; collect the Steiner points per edge.
    let mut new_index = vec![u32::MAX; nv];
    let mut nodes: Vec<Vec2> = poly.to_vec();
    for (i, slot) in new_index.iter_mut().enumerate().take(n) {
        *slot = i as u32;
    }
    let (mut cur, mut edge, mut steps) = (0usize, 0usize, 0usize);
    loop {
        let nx = next[cur];
        steps += 1;
        if nx == usize::MAX || steps > nv {
            return Err(MeshError::Degenerate(
                "mesh boundary is not a closed loop".into(),
            ));
        }
        if nx < n {
            if nx != (edge + 1) % n {
                return Err(MeshError::Degenerate(
                    "mesh boundary skips a polygon vertex".into(),
                ));
            }
            edge += 1;
            if nx == 0 {
                break;
            }
        } else {
            let (a, b) = (poly[edge], poly[(edge + 1) % n]);
            new_index[nx] = nodes.len() as u32;
            nodes.push(snap_to_edge(pos(nx), a, b));
        }
        cur = nx;
    }
    // Interior nodes: used, not yet numbered; sorted by position.
    let mut used = vec![false; nv];
    raw.iter().flatten().for_each(|&v| used[v] = true);
    let mut interior: Vec<usize> = (n..nv)
        .filter(|&v| used[v] && new_index[v] == u32::MAX)
        .collect();
    interior.sort_by(|&a, &b| {
        let (pa, pb) = (pos(a), pos(b));
        pa[0].total_cmp(&pb[0]).then(pa[1].total_cmp(&pb[1]))
    });
    for v in interior {
        new_index[v] = nodes.len() as u32;
        nodes.push(pos(v));
    }
    let mut tris: Vec<[u32; 3]> = raw
        .iter()
        .map(|t| {
            let t = t.map(|v| new_index[v]);
            let k = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
            [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
        })
        .collect();
    tris.sort_unstable();
    Ok(TriMesh { nodes, tris })
}
