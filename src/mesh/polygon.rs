//! Polygon helpers for the mesher: validation, orientation, accurate area, distances to edges
//! and sharp-corner detection.

use super::MeshError;
use crate::geom::{self, Vec2};

/// The polygon in counter-clockwise order as used by [`super::mesh_polygon`]: unchanged when already
/// CCW (positive signed area), otherwise `[p0, p(n-1), …, p1]` (vertex 0 stays first).
pub fn ccw_polygon(poly: &[Vec2]) -> Vec<Vec2> {
    if polygon_area(poly) >= 0.0 {
        poly.to_vec()
    } else {
        let n = poly.len();
        (0..n).map(|i| poly[(n - i) % n]).collect()
    }
}

/// Signed area of a polygon, summed as a fan of triangles about vertex 0. Unlike the plain
/// shoelace formula this stays accurate (relative to the area) for a small polygon far from the
/// origin, e.g. a 5 mm particle at x = 1 m.
pub fn polygon_area(p: &[Vec2]) -> f64 {
    (1..p.len().saturating_sub(1))
        .map(|i| geom::tri_area(p[0], p[i], p[i + 1]))
        .sum()
}

/// Checks that `poly` is a simple polygon with finite coordinates, ≥ 3 vertices, no repeated
/// vertex and non-zero area. Edge indices in errors refer to the input order.
pub fn validate_polygon(poly: &[Vec2]) -> Result<(), MeshError> {
    let n = poly.len();
    if n < 3 {
        return Err(MeshError::TooFewVertices);
    }
    if let Some(i) = poly
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(MeshError::Degenerate(format!("vertex {i} is not finite")));
    }
    for i in 0..n {
        for j in (i + 1)..n {
            if poly[i] == poly[j] {
                return Err(MeshError::SelfIntersecting {
                    edge_a: i,
                    edge_b: j,
                });
            }
        }
    }
    if (2..n).all(|k| geom::orient(poly[0], poly[1], poly[k]) == 0.0) {
        return Err(MeshError::ZeroArea);
    }
    if let Some((edge_a, edge_b)) = geom::self_intersection(poly) {
        return Err(MeshError::SelfIntersecting { edge_a, edge_b });
    }
    if polygon_area(poly) == 0.0 {
        return Err(MeshError::ZeroArea);
    }
    Ok(())
}

/// Smallest local feature of a polygon: the shortest edge or the smallest distance from a vertex
/// to an edge not incident to it.
pub(crate) fn local_feature_size(p: &[Vec2]) -> f64 {
    let n = p.len();
    let mut lfs = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (p[i], p[(i + 1) % n]);
        lfs = lfs.min(geom::dist(a, b));
        for (k, &q) in p.iter().enumerate() {
            if k != i && k != (i + 1) % n {
                lfs = lfs.min(point_segment_dist(q, a, b));
            }
        }
    }
    lfs
}

fn point_segment_dist(q: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = geom::sub(b, a);
    let t = (geom::dot(geom::sub(q, a), ab) / geom::dot(ab, ab)).clamp(0.0, 1.0);
    geom::dist(q, geom::add(a, geom::scale(ab, t)))
}

/// Tolerance scale for "lies on edge a→b": the edge length or the largest coordinate magnitude.
pub fn on_edge_scale(a: Vec2, b: Vec2) -> f64 {
    let m = a[0].abs().max(a[1].abs()).max(b[0].abs()).max(b[1].abs());
    geom::dist(a, b).max(m)
}

/// Distance of `q` from the line through `a`, `b`.
pub fn line_dist(q: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = geom::sub(b, a);
    geom::cross(ab, geom::sub(q, a)).abs() / geom::norm(ab)
}

/// Moves a boundary Steiner point onto segment a→b when spade's rounding left it off the line
/// by more than `1e-13` relative.
pub(crate) fn snap_to_edge(q: Vec2, a: Vec2, b: Vec2) -> Vec2 {
    if line_dist(q, a, b) <= 1e-13 * on_edge_scale(a, b) {
        return q;
    }
    let ab = geom::sub(b, a);
    let t = (geom::dot(geom::sub(q, a), ab) / geom::dot(ab, ab)).clamp(0.0, 1.0);
    geom::add(a, geom::scale(ab, t))
}

/// Indices of the corners of a CCW polygon whose interior angle is below `min_angle_deg`.
pub(crate) fn sharp_corners(p: &[Vec2], min_angle_deg: f64) -> Vec<usize> {
    let n = p.len();
    (0..n)
        .filter(|&i| {
            let (a, b, c) = (p[(i + n - 1) % n], p[i], p[(i + 1) % n]);
            let (u, v) = (geom::sub(c, b), geom::sub(a, b));
            let ang = geom::cross(u, v).atan2(geom::dot(u, v)).to_degrees();
            (0.0..min_angle_deg).contains(&ang)
        })
        .collect()
}

/// Whether a triangle touches the sharp corner `c` or has two nodes on the two polygon edges
/// that meet at `c` (then refinement cannot improve it without moving the outline).
pub fn at_corner(t: [Vec2; 3], p: &[Vec2], c: usize) -> bool {
    let n = p.len();
    let on = |q: Vec2, e: usize| {
        let (a, b) = (p[e % n], p[(e + 1) % n]);
        line_dist(q, a, b) <= 1e-12 * on_edge_scale(a, b)
    };
    t.contains(&p[c])
        || (0..3).any(|k| {
            let (u, v) = (t[k], t[(k + 1) % 3]);
            let (e0, e1) = (c + n - 1, c);
            (on(u, e0) && on(v, e1)) || (on(u, e1) && on(v, e0))
        })
}
