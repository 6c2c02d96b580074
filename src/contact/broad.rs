//! Contact detection: a uniform grid over the surface triangles' boxes, O(N) like NBS
//! (docs/theory.md §3), robust to mixed sizes (a large wall triangle simply covers several cells).
//!
//! Each surface triangle's bounding box, grown by half the buffer on every side, is binned into
//! every cell it covers (counting sort by cell id). Two boxes that overlap share at least one
//! cell; the pair is reported only from the cell that holds the lower-left corner of the boxes'
//! intersection, so each pair appears once. Pairs inside one body and pairs of two kinematic
//! bodies are never formed. The result is sorted by (triangle, triangle): the order never
//! depends on the thread count.

use crate::geom::Vec2;
use rayon::prelude::*;

/// Cells handled per parallel task (fixed, never derived from the thread count).
const CELL_CHUNK: usize = 256;

#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: Vec2,
    hi: Vec2,
}

/// Candidate pairs `(a, b)` of triangle ids, `a < b`, sorted.
///
/// * `surface` — ids of the triangles that may touch (ascending),
/// * `corners(t)` — current node positions of triangle `t`,
/// * `body(t)` — its body, `kinematic[body]` — whether that body's motion is prescribed,
/// * `buffer` — pairs closer than about this distance are kept;
/// * `same_body(a, b)` — with fracture, whether two triangles of one body may touch (fragments,
///   broken faces); `None`: never (no extra work per pair).
pub fn detect<S: Fn(u32, u32) -> bool + Sync>(
    surface: &[u32],
    corners: impl Fn(u32) -> [Vec2; 3] + Sync,
    body: &[u32],
    kinematic: &[bool],
    buffer: f64,
    same_body: Option<&S>,
) -> Vec<(u32, u32)> {
    let n = surface.len();
    if n < 2 {
        return Vec::new();
    }
    let half = 0.5 * buffer;
    let boxes: Vec<Aabb> = surface
        .par_iter()
        .map(|&t| {
            let p = corners(t);
            Aabb {
                lo: [
                    p[0][0].min(p[1][0]).min(p[2][0]) - half,
                    p[0][1].min(p[1][1]).min(p[2][1]) - half,
                ],
                hi: [
                    p[0][0].max(p[1][0]).max(p[2][0]) + half,
                    p[0][1].max(p[1][1]).max(p[2][1]) + half,
                ],
            }
        })
        .collect();
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut mean_size = 0.0;
    for b in &boxes {
        for k in 0..2 {
            lo[k] = lo[k].min(b.lo[k]);
            hi[k] = hi[k].max(b.hi[k]);
        }
        mean_size += (b.hi[0] - b.lo[0]).max(b.hi[1] - b.lo[1]);
    }
    mean_size /= n as f64;
    // cell: twice the mean box; no more cells than 4 per triangle
    let mut cell = 2.0 * mean_size;
    let area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
    if area / (cell * cell) > 4.0 * n as f64 {
        cell = (area / (4.0 * n as f64)).sqrt();
    }
    let nx = (((hi[0] - lo[0]) / cell).floor() as usize + 1).max(1);
    let ny = (((hi[1] - lo[1]) / cell).floor() as usize + 1).max(1);
    let ix = |x: f64| (((x - lo[0]) / cell) as usize).min(nx - 1);
    let iy = |y: f64| (((y - lo[1]) / cell) as usize).min(ny - 1);

    // counting sort of (cell, box index)
    let mut count = vec![0u32; nx * ny + 1];
    for b in &boxes {
        for cy in iy(b.lo[1])..=iy(b.hi[1]) {
            for cx in ix(b.lo[0])..=ix(b.hi[0]) {
                count[cy * nx + cx + 1] += 1;
            }
        }
    }
    for c in 1..count.len() {
        count[c] += count[c - 1];
    }
    let mut fill = count.clone();
    let mut items = vec![0u32; count[nx * ny] as usize];
    for (i, b) in boxes.iter().enumerate() {
        for cy in iy(b.lo[1])..=iy(b.hi[1]) {
            for cx in ix(b.lo[0])..=ix(b.hi[0]) {
                let c = cy * nx + cx;
                items[fill[c] as usize] = i as u32;
                fill[c] += 1;
            }
        }
    }
    let cells: Vec<usize> = (0..nx * ny)
        .filter(|&c| count[c + 1] - count[c] >= 2)
        .collect();
    let mut pairs: Vec<(u32, u32)> = cells
        .par_chunks(CELL_CHUNK)
        .flat_map_iter(|chunk| {
            let mut out = Vec::new();
            for &c in chunk {
                let list = &items[count[c] as usize..count[c + 1] as usize];
                for (k, &i) in list.iter().enumerate() {
                    let (ti, bi) = (surface[i as usize], boxes[i as usize]);
                    let body_i = body[ti as usize];
                    for &j in &list[k + 1..] {
                        let tj = surface[j as usize];
                        let body_j = body[tj as usize];
                        if body_i == body_j {
                            match same_body {
                                Some(ok) if !kinematic[body_i as usize] && ok(ti, tj) => {}
                                _ => continue,
                            }
                        } else if kinematic[body_i as usize] && kinematic[body_j as usize] {
                            continue;
                        }
                        let bj = boxes[j as usize];
                        if bi.lo[0] > bj.hi[0]
                            || bj.lo[0] > bi.hi[0]
                            || bi.lo[1] > bj.hi[1]
                            || bj.lo[1] > bi.hi[1]
                        {
                            continue;
                        }
                        let corner_cell =
                            iy(bi.lo[1].max(bj.lo[1])) * nx + ix(bi.lo[0].max(bj.lo[0]));
                        if corner_cell == c {
                            out.push((ti.min(tj), ti.max(tj)));
                        }
                    }
                }
            }
            out
        })
        .collect();
    pairs.par_sort_unstable();
    pairs
}

/// Whether triangles `p` and `q` lie more than `gap` apart along the outward normal of one of
/// their six edges (a separating axis with a margin). The Euclidean distance between two convex
/// polygons is at least their separation along any axis, so such a pair is more than `gap`
/// apart: with `gap` the detection buffer, it cannot overlap before the next detection
/// (docs/theory.md §3.2: every node moves less than half the buffer in between), and the contact
/// kernel would reject it at every step until then. Degenerate or non-finite triangles give
/// no axes (never separated), so the test only ever drops pairs that cannot touch.
pub fn separated(p: &[Vec2; 3], q: &[Vec2; 3], gap: f64) -> bool {
    outside_an_edge_by(p, q, gap) || outside_an_edge_by(q, p, gap)
}

/// All of `q` more than `gap` outside one edge line of `p` (either orientation of `p`).
fn outside_an_edge_by(p: &[Vec2; 3], q: &[Vec2; 3], gap: f64) -> bool {
    let a2 = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
    if !a2.is_finite() || a2 == 0.0 {
        return false;
    }
    let sign = a2.signum();
    (0..3).any(|i| {
        let (u, w) = (p[i], p[(i + 1) % 3]);
        // outward normal of edge u → w (unnormalised): (e_y, −e_x) for a counter-clockwise p
        let n = [sign * (w[1] - u[1]), -sign * (w[0] - u[0])];
        let limit = gap * gap * (n[0] * n[0] + n[1] * n[1]);
        // every vertex beyond the margin (a NaN anywhere: not separated)
        q.iter().all(|v| {
            let d = n[0] * (v[0] - u[0]) + n[1] * (v[1] - u[1]);
            d > 0.0 && d * d > limit
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    /// Brute force reference: every pair of boxes (grown by half the buffer) that overlap.
    fn brute(tris: &[[Vec2; 3]], body: &[u32], kin: &[bool], buffer: f64) -> Vec<(u32, u32)> {
        let bx = |t: &[Vec2; 3]| {
            let lo = [
                t.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min),
                t.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min),
            ];
            let hi = [
                t.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max),
                t.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max),
            ];
            (lo, hi)
        };
        let mut out = Vec::new();
        for i in 0..tris.len() {
            for j in i + 1..tris.len() {
                if body[i] == body[j] || (kin[body[i] as usize] && kin[body[j] as usize]) {
                    continue;
                }
                let (a, b) = (bx(&tris[i]), bx(&tris[j]));
                if a.0[0] - buffer <= b.1[0]
                    && b.0[0] - buffer <= a.1[0]
                    && a.0[1] - buffer <= b.1[1]
                    && b.0[1] - buffer <= a.1[1]
                {
                    out.push((i as u32, j as u32));
                }
            }
        }
        out
    }

    #[test]
    fn grid_finds_exactly_the_overlapping_boxes_of_mixed_sizes() {
        let mut rng = crate::rng::SeedTree::new(3).stream("test", 0);
        let mut tris = Vec::new();
        for k in 0..600 {
            let s = if k % 50 == 0 {
                0.3
            } else {
                0.01 + 0.03 * rng.random::<f64>()
            };
            let c = [rng.random::<f64>(), rng.random::<f64>()];
            tris.push([c, [c[0] + s, c[1]], [c[0], c[1] + s * rng.random::<f64>()]]);
        }
        let body: Vec<u32> = (0..600u32).map(|i| i / 3).collect();
        let mut kin = vec![false; 200];
        kin[0] = true;
        kin[1] = true;
        let surface: Vec<u32> = (0..600).collect();
        let got = detect(
            &surface,
            |t| tris[t as usize],
            &body,
            &kin,
            0.004,
            None::<&fn(u32, u32) -> bool>,
        );
        assert_eq!(got, brute(&tris, &body, &kin, 0.004));
        assert!(got.len() > 100);
    }

    /// Distance from `v` to the segment `a`–`b`.
    fn to_segment(v: Vec2, a: Vec2, b: Vec2) -> f64 {
        let (e, w) = ([b[0] - a[0], b[1] - a[1]], [v[0] - a[0], v[1] - a[1]]);
        let t = ((w[0] * e[0] + w[1] * e[1]) / (e[0] * e[0] + e[1] * e[1])).clamp(0.0, 1.0);
        (w[0] - t * e[0]).hypot(w[1] - t * e[1])
    }

    /// Distance between two disjoint triangles: the nearest vertex–edge pair.
    fn distance(p: &[Vec2; 3], q: &[Vec2; 3]) -> f64 {
        let mut d = f64::INFINITY;
        for (s, t) in [(p, q), (q, p)] {
            for v in s {
                for i in 0..3 {
                    d = d.min(to_segment(*v, t[i], t[(i + 1) % 3]));
                }
            }
        }
        d
    }

    /// A pair reported separated is more than the gap apart, stays without contact force when
    /// every node then moves by less than half the gap, and the answer does not depend on the
    /// triangles' orientation; the test also drops pairs whose boxes, grown by the gap, overlap
    /// (the candidates it saves the kernel).
    #[test]
    fn separated_pairs_cannot_touch_within_the_buffer() {
        let mut rng = crate::rng::SeedTree::new(7).stream("test", 0);
        let mut r = |s: f64| s * (rng.random::<f64>() - 0.5);
        let law = crate::contact::ContactLaw {
            pn: 2e10,
            pt: 1e10,
            mu: 1.0,
            model: crate::contact::TangentialModel::Fdem,
        };
        let gap = 0.05;
        let (mut separated_boxes_near, mut kept) = (0, 0);
        for _ in 0..4000 {
            let c = [r(2.0), r(2.0)];
            let p: [Vec2; 3] = [[r(1.0), r(1.0)], [r(1.0), r(1.0)], [r(1.0), r(1.0)]];
            let q: [Vec2; 3] = [0, 1, 2].map(|_| [c[0] + r(1.0), c[1] + r(1.0)]);
            let sep = separated(&p, &q, gap);
            let flipped = [p[0], p[2], p[1]];
            assert_eq!(sep, separated(&flipped, &q, gap));
            assert_eq!(sep, separated(&q, &p, gap));
            if !sep {
                kept += 1;
                continue;
            }
            assert!(distance(&p, &q) > gap, "{p:?} {q:?}");
            let bx = |t: &[Vec2; 3], k: usize| {
                let v = t.map(|v| v[k]);
                (v[0].min(v[1]).min(v[2]), v[0].max(v[1]).max(v[2]))
            };
            if (0..2).all(|k| bx(&p, k).0 - gap <= bx(&q, k).1 && bx(&q, k).0 - gap <= bx(&p, k).1)
            {
                separated_boxes_near += 1;
            }
            // every node moved by less than half the gap, either way
            let mut moved = |t: &[Vec2; 3]| {
                t.map(|v| {
                    let (a, l) = (r(20.0), 0.499 * gap * (r(1.0) + 0.5));
                    [v[0] + l * a.cos(), v[1] + l * a.sin()]
                })
            };
            let (pm, qm) = (moved(&p), moved(&q));
            for (a, b) in [(pm, qm), (qm, pm)] {
                let (mut fa, mut fb, mut slip) = ([[0.0; 2]; 3], [[0.0; 2]; 3], [1e-6; 6]);
                let v = [[0.0; 2]; 3];
                let out = crate::contact::pair_forces(
                    &a, &v, &b, &v, &law, 1e-6, &mut slip, &mut fa, &mut fb,
                );
                assert!(!out.touching && slip == [0.0; 6]);
                assert!(fa.iter().chain(&fb).all(|f| *f == [0.0, 0.0]));
            }
        }
        assert!(
            kept > 500 && separated_boxes_near > 200,
            "{kept} {separated_boxes_near}"
        );
        // a degenerate triangle has no axes of its own; the other's still separate
        let degenerate = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]];
        assert!(separated(
            &degenerate,
            &[[5.0, 0.0], [6.0, 0.0], [5.0, 1.0]],
            0.1
        ));
        assert!(!separated(
            &degenerate,
            &[[5.0, 0.0], [6.0, 0.0], [7.0, 0.0]],
            0.1
        ));
    }
}
