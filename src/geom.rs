//! Small 2-D geometry helpers shared by the generator, the mesher and the solver.
//!
//! Points are `[f64; 2]` (`Vec2`) so that hot arrays stay flat and `Copy`.

/// A 2-D point or vector, `[x, y]`.
pub type Vec2 = [f64; 2];

/// `a − b`.
#[inline]
pub(crate) fn sub(a: Vec2, b: Vec2) -> Vec2 {
    [a[0] - b[0], a[1] - b[1]]
}
/// `a + b`.
#[inline]
pub(crate) fn add(a: Vec2, b: Vec2) -> Vec2 {
    [a[0] + b[0], a[1] + b[1]]
}
/// `s·a`.
#[inline]
pub(crate) fn scale(a: Vec2, s: f64) -> Vec2 {
    [a[0] * s, a[1] * s]
}
/// Dot product `a · b`.
#[inline]
pub(crate) fn dot(a: Vec2, b: Vec2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
/// z-component of the cross product `a × b`.
#[inline]
pub(crate) fn cross(a: Vec2, b: Vec2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
/// Euclidean length `|a|`.
#[inline]
pub(crate) fn norm(a: Vec2) -> f64 {
    dot(a, a).sqrt()
}
/// Distance `|a − b|`.
#[inline]
pub(crate) fn dist(a: Vec2, b: Vec2) -> f64 {
    norm(sub(a, b))
}

/// Signed area of a polygon (shoelace formula): positive when counter-clockwise.
pub(crate) fn signed_area(p: &[Vec2]) -> f64 {
    let n = p.len();
    let mut s = 0.0;
    for i in 0..n {
        s += cross(p[i], p[(i + 1) % n]);
    }
    0.5 * s
}

/// Area centroid of a simple polygon.
pub(crate) fn centroid(p: &[Vec2]) -> Vec2 {
    let n = p.len();
    let (mut cx, mut cy, mut a2) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (q, r) = (p[i], p[(i + 1) % n]);
        let c = cross(q, r);
        a2 += c;
        cx += (q[0] + r[0]) * c;
        cy += (q[1] + r[1]) * c;
    }
    [cx / (3.0 * a2), cy / (3.0 * a2)]
}

/// Signed area of the triangle (a, b, c): positive when counter-clockwise.
#[inline]
pub(crate) fn tri_area(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    0.5 * cross(sub(b, a), sub(c, a))
}

/// Smallest altitude of the triangle (a, b, c): twice its area over its longest edge.
pub(crate) fn min_altitude(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    let l = dist(a, b).max(dist(b, c)).max(dist(c, a));
    2.0 * tri_area(a, b, c).abs() / l
}

/// Robust orientation of (a, b, c): > 0 counter-clockwise, < 0 clockwise, 0 collinear
/// (Shewchuk's adaptive predicate via spade's re-export of `robust`).
pub(crate) fn orient(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    use robust::{orient2d, Coord};
    orient2d(
        Coord { x: a[0], y: a[1] },
        Coord { x: b[0], y: b[1] },
        Coord { x: c[0], y: c[1] },
    )
}

/// True when every turn of the closed polygon is strictly counter-clockwise (convex, CCW). The
/// tests' check of the generated polygons.
#[cfg(test)]
pub(crate) fn is_convex_ccw(p: &[Vec2]) -> bool {
    let n = p.len();
    n >= 3 && (0..n).all(|i| orient(p[i], p[(i + 1) % n], p[(i + 2) % n]) > 0.0)
}

/// True when the closed segments `p1p2` and `q1q2` intersect (touching counts).
fn segments_intersect(p1: Vec2, p2: Vec2, q1: Vec2, q2: Vec2) -> bool {
    let d1 = orient(q1, q2, p1);
    let d2 = orient(q1, q2, p2);
    let d3 = orient(p1, p2, q1);
    let d4 = orient(p1, p2, q2);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |a: Vec2, b: Vec2, c: Vec2| {
        c[0] >= a[0].min(b[0])
            && c[0] <= a[0].max(b[0])
            && c[1] >= a[1].min(b[1])
            && c[1] <= a[1].max(b[1])
    };
    (d1 == 0.0 && on(q1, q2, p1))
        || (d2 == 0.0 && on(q1, q2, p2))
        || (d3 == 0.0 && on(p1, p2, q1))
        || (d4 == 0.0 && on(p1, p2, q2))
}

/// Finds a pair of non-adjacent edges that intersect, or a repeated vertex: `Some((i, j))` with
/// edge `i` = `p[i]→p[i+1]`. `None` means the polygon is simple. O(n²); polygons here are small.
pub(crate) fn self_intersection(p: &[Vec2]) -> Option<(usize, usize)> {
    let n = p.len();
    for i in 0..n {
        for j in (i + 1)..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let (a1, a2) = (p[i], p[(i + 1) % n]);
            let (b1, b2) = (p[j], p[(j + 1) % n]);
            if adjacent {
                // adjacent edges share one vertex; they must not fold back onto each other
                let shared = if j == i + 1 { a2 } else { a1 };
                let (oa, ob) = if j == i + 1 { (a1, b2) } else { (a2, b1) };
                if orient(oa, shared, ob) == 0.0 && dot(sub(oa, shared), sub(ob, shared)) > 0.0 {
                    return Some((i, j));
                }
                continue;
            }
            if segments_intersect(a1, a2, b1, b2) {
                return Some((i, j));
            }
        }
    }
    None
}

/// Whether the bounding boxes of two point sets (two triangles, two bodies' nodes) overlap;
/// touching counts.
pub(crate) fn bounds_overlap(a: &[Vec2], b: &[Vec2]) -> bool {
    let bounds = |p: &[Vec2], k: usize| {
        p.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x[k]), hi.max(x[k]))
            })
    };
    (0..2).all(|k| {
        let ((alo, ahi), (blo, bhi)) = (bounds(a, k), bounds(b, k));
        alo <= bhi && blo <= ahi
    })
}

/// Area of the intersection of two counter-clockwise triangles (Sutherland–Hodgman clipping).
pub(crate) fn triangle_overlap_area(a: &[Vec2; 3], b: &[Vec2; 3]) -> f64 {
    triangle_overlap(a, b).0
}

/// Effective depth of the overlap of two triangles, 2·area / perimeter of the intersection: the
/// depth δ of a thin sliver δ × ℓ, and the size of a small corner-in-corner region.
pub(crate) fn overlap_depth(a: &[Vec2; 3], b: &[Vec2; 3]) -> f64 {
    let (area, perimeter) = triangle_overlap(a, b);
    if perimeter > 0.0 {
        2.0 * area / perimeter
    } else {
        0.0
    }
}

/// Area and perimeter of the intersection of two counter-clockwise triangles.
pub(crate) fn triangle_overlap(a: &[Vec2; 3], b: &[Vec2; 3]) -> (f64, f64) {
    let mut poly: Vec<Vec2> = a.to_vec();
    for k in 0..3 {
        let (p, q) = (b[k], b[(k + 1) % 3]);
        let e = sub(q, p);
        let side = |x: Vec2| cross(e, sub(x, p));
        let input = std::mem::take(&mut poly);
        for i in 0..input.len() {
            let (s, t) = (input[i], input[(i + 1) % input.len()]);
            let (ds, dt) = (side(s), side(t));
            if ds >= 0.0 {
                poly.push(s);
            }
            if (ds >= 0.0) != (dt >= 0.0) {
                let w = ds / (ds - dt);
                poly.push(add(s, scale(sub(t, s), w)));
            }
        }
        if poly.len() < 3 {
            return (0.0, 0.0);
        }
    }
    let perimeter: f64 = (0..poly.len())
        .map(|i| dist(poly[i], poly[(i + 1) % poly.len()]))
        .sum();
    (signed_area(&poly).max(0.0), perimeter)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn square_area_centroid_orientation() {
        let sq = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]];
        assert_eq!(signed_area(&sq), 2.0);
        assert_eq!(centroid(&sq), [1.0, 0.5]);
        assert!(is_convex_ccw(&sq));
        let mut cw = sq;
        cw.reverse();
        assert!(!is_convex_ccw(&cw));
        assert!(self_intersection(&sq).is_none());
    }
    #[test]
    fn overlap_of_triangles() {
        let a = [[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]];
        assert!((triangle_overlap_area(&a, &a) - 2.0).abs() < 1e-15);
        let b = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert!((triangle_overlap_area(&a, &b) - 0.5).abs() < 1e-15);
        let c = [[3.0, 0.0], [4.0, 0.0], [3.0, 1.0]];
        assert_eq!(triangle_overlap_area(&a, &c), 0.0);
    }
    #[test]
    fn bowtie_is_self_intersecting() {
        let bow = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(self_intersection(&bow).is_some());
        let l = [
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        assert!(self_intersection(&l).is_none());
    }
}
