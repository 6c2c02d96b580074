//! Measures and invariant checks of a [`TriMesh`].

use super::{ccw_polygon, line_dist, on_edge_scale, polygon_area, TriMesh};
use crate::geom::{self, Vec2};

impl TriMesh {
    /// Total area (sum of the signed triangle areas).
    pub fn area(&self) -> f64 {
        self.tris
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| self.nodes[v as usize]);
                geom::tri_area(a, b, c)
            })
            .sum()
    }

    /// Triangle corner positions.
    #[inline]
    pub fn corners(&self, t: usize) -> [Vec2; 3] {
        self.tris[t].map(|v| self.nodes[v as usize])
    }

    /// Edges that belong to exactly one triangle, as `(triangle index, local edge k)` with local
    /// edge `k` joining the triangle's nodes `k` and `(k + 1) % 3`; sorted by `(triangle, k)`.
    pub fn boundary_edges(&self) -> Vec<(u32, u8)> {
        // (min node, max node, tri, k), sorted: an edge's copies become neighbours
        let mut e: Vec<(u32, u32, u32, u8)> = Vec::with_capacity(3 * self.tris.len());
        for (ti, t) in self.tris.iter().enumerate() {
            for k in 0..3u8 {
                let (a, b) = (t[k as usize], t[(k as usize + 1) % 3]);
                e.push((a.min(b), a.max(b), ti as u32, k));
            }
        }
        e.sort_unstable();
        let mut out = Vec::new();
        let mut i = 0;
        while i < e.len() {
            let mut j = i + 1;
            while j < e.len() && (e[j].0, e[j].1) == (e[i].0, e[i].1) {
                j += 1;
            }
            if j == i + 1 {
                out.push((e[i].2, e[i].3));
            }
            i = j;
        }
        out.sort_unstable();
        out
    }

    /// Smallest interior angle (degrees) of each triangle.
    pub fn min_angles(&self) -> Vec<f64> {
        (0..self.tris.len())
            .map(|t| {
                tri_angles(self.corners(t))
                    .into_iter()
                    .fold(f64::INFINITY, f64::min)
            })
            .collect()
    }

    /// Longest edge of each triangle.
    pub fn max_edge_lengths(&self) -> Vec<f64> {
        (0..self.tris.len())
            .map(|t| {
                let c = self.corners(t);
                (0..3)
                    .map(|k| geom::dist(c[k], c[(k + 1) % 3]))
                    .fold(0.0, f64::max)
            })
            .collect()
    }

    /// Invariant checker: indices in range, every triangle CCW with positive area, no unused
    /// node, every edge shared by at most two triangles (consistently oriented), every boundary
    /// edge lies on a polygon edge (distance ≤ 1e-12 relative), the polygon's vertices are nodes
    /// `0..n` bit for bit, and mesh area = polygon area to 1e-12 relative. `poly` may be in
    /// either orientation (it is oriented like [`super::mesh_polygon`] does).
    pub fn sanity_check(&self, poly: &[Vec2]) -> Result<(), String> {
        let poly = ccw_polygon(poly);
        let n = poly.len();
        let nn = self.nodes.len();
        if nn < n || self.nodes[..n] != poly[..] {
            return Err("nodes[0..n] differ from the polygon vertices".into());
        }
        if self.tris.is_empty() {
            return Err("no triangles".into());
        }
        let mut used = vec![false; nn];
        for (ti, t) in self.tris.iter().enumerate() {
            if t.iter().any(|&v| v as usize >= nn) {
                return Err(format!("triangle {ti} has an index out of range"));
            }
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                return Err(format!("triangle {ti} repeats a node"));
            }
            let [a, b, c] = self.corners(ti);
            if geom::orient(a, b, c) <= 0.0 {
                return Err(format!("triangle {ti} is not counter-clockwise"));
            }
            t.iter().for_each(|&v| used[v as usize] = true);
        }
        if let Some(v) = used.iter().position(|u| !u) {
            return Err(format!("node {v} is unused"));
        }
        // manifold: each directed edge at most once, each undirected edge at most twice
        let mut dir: Vec<(u32, u32)> = self
            .tris
            .iter()
            .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
            .collect();
        dir.sort_unstable();
        if dir.windows(2).any(|w| w[0] == w[1]) {
            return Err("a directed edge is used twice (non-manifold or flipped)".into());
        }
        for (ti, k) in self.boundary_edges() {
            let t = self.tris[ti as usize];
            let (p, q) = (
                self.nodes[t[k as usize] as usize],
                self.nodes[t[(k as usize + 1) % 3] as usize],
            );
            let on_poly = (0..n).any(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                let tol = 1e-12 * on_edge_scale(a, b);
                let ab = geom::sub(b, a);
                let len2 = geom::dot(ab, ab);
                let inside = |x: Vec2| {
                    let s = geom::dot(geom::sub(x, a), ab);
                    s >= -tol * len2.sqrt() && s <= len2 + tol * len2.sqrt()
                };
                line_dist(p, a, b) <= tol && line_dist(q, a, b) <= tol && inside(p) && inside(q)
                    // same direction as the CCW polygon edge
                    && geom::dot(geom::sub(q, p), ab) > 0.0
            });
            if !on_poly {
                return Err(format!(
                    "boundary edge ({ti}, {k}) is not on a polygon edge"
                ));
            }
        }
        let (am, ap) = (self.area(), polygon_area(&poly));
        if (am - ap).abs() > 1e-12 * ap.abs() {
            return Err(format!("mesh area {am} differs from polygon area {ap}"));
        }
        Ok(())
    }
}

/// Interior angles (degrees) of a triangle.
pub fn tri_angles(c: [Vec2; 3]) -> [f64; 3] {
    std::array::from_fn(|k| {
        let (p, a, b) = (c[k], c[(k + 1) % 3], c[(k + 2) % 3]);
        let (u, v) = (geom::sub(a, p), geom::sub(b, p));
        geom::cross(u, v).abs().atan2(geom::dot(u, v)).to_degrees()
    })
}
