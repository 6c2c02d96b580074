use super::*;
use proptest::prelude::*;
use std::f64::consts::PI;

const MIN_ANGLE: f64 = 25.0;
/// Longest edge ≤ EDGE_FACTOR·max_edge; theory for area ≤ (√3/4)h² and angles ≥ 25°: 1.93.
const EDGE_FACTOR: f64 = 1.93;

/// Regular-ish polygon with vertices on an ellipse (semi-axes a, b, rotated by rot) at angles `t`.
fn ellipse_poly(c: Vec2, a: f64, b: f64, rot: f64, t: &[f64]) -> Vec<Vec2> {
    let (s, co) = rot.sin_cos();
    t.iter()
        .map(|&t| {
            let (x, y) = (a * t.cos(), b * t.sin());
            [c[0] + co * x - s * y, c[1] + s * x + co * y]
        })
        .collect()
}

fn octagon(d: f64) -> Vec<Vec2> {
    let t: Vec<f64> = (0..8).map(|i| i as f64 * PI / 4.0 + 0.1).collect();
    ellipse_poly([0.0, 0.0], 0.5 * d, 0.5 * d, 0.0, &t)
}

fn l_shape() -> Vec<Vec2> {
    vec![
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
    ]
}

/// Star with `k` points; tip interior angle grows with `inner / outer`.
fn star(k: usize, outer: f64, inner: f64) -> Vec<Vec2> {
    (0..2 * k)
        .map(|i| {
            let r = if i % 2 == 0 { outer } else { inner };
            let t = i as f64 * PI / k as f64;
            [r * t.cos(), r * t.sin()]
        })
        .collect()
}

fn comb() -> Vec<Vec2> {
    let mut p = vec![[0.0, 0.0], [5.0, 0.0], [5.0, 3.0]];
    for i in (0..5).rev() {
        let x = i as f64;
        p.extend([
            [x + 0.7, 3.0],
            [x + 0.7, 1.0],
            [x + 0.3, 1.0],
            [x + 0.3, 3.0],
        ]);
    }
    p.push([0.0, 3.0]);
    p
}

/// Interior angle (degrees) at each vertex of a CCW polygon.
fn corner_angles(p: &[Vec2]) -> Vec<f64> {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (a, b, c) = (p[(i + n - 1) % n], p[i], p[(i + 1) % n]);
            let (u, v) = (geom::sub(c, b), geom::sub(a, b));
            let ang = geom::cross(u, v).atan2(geom::dot(u, v)).to_degrees();
            if ang < 0.0 {
                ang + 360.0
            } else {
                ang
            }
        })
        .collect()
}

/// All the properties a mesh of `poly` must have.
fn check_mesh(poly: &[Vec2], m: &TriMesh, max_edge: f64, min_angle: f64) {
    m.sanity_check(poly).unwrap();
    let ccw = ccw_polygon(poly);
    let n = ccw.len();
    assert!(m.nodes[..n]
        .iter()
        .zip(&ccw)
        .all(|(a, b)| a[0].to_bits() == b[0].to_bits() && a[1].to_bits() == b[1].to_bits()));
    let rel = (m.area() - polygon_area(&ccw)).abs() / polygon_area(&ccw);
    assert!(rel <= 1e-12, "area mismatch {rel}");
    for t in 0..m.tris.len() {
        let c = m.corners(t);
        assert!(geom::orient(c[0], c[1], c[2]) > 0.0);
        assert!(geom::tri_area(c[0], c[1], c[2]) > 0.0);
    }
    // triangles at sharp corners (interior angle < min_angle) are exempt from the angle bound
    let ca = corner_angles(&ccw);
    let sharp: Vec<usize> = (0..n).filter(|&i| ca[i] < min_angle).collect();
    let on_edge = |v: u32, i: usize| {
        let (p, a, b) = (m.nodes[v as usize], ccw[i % n], ccw[(i + 1) % n]);
        line_dist(p, a, b) <= 1e-12 * on_edge_scale(a, b)
    };
    let at_sharp_corner = |t: &[u32; 3]| {
        sharp.iter().any(|&c| {
            t.contains(&(c as u32))
                || (0..3).any(|k| {
                    let (u, v) = (t[k], t[(k + 1) % 3]);
                    let (e0, e1) = (c + n - 1, c);
                    (on_edge(u, e0) && on_edge(v, e1)) || (on_edge(u, e1) && on_edge(v, e0))
                })
        })
    };
    let max_len = m.max_edge_lengths();
    for (t, a) in m.min_angles().into_iter().enumerate() {
        if at_sharp_corner(&m.tris[t]) {
            continue;
        }
        assert!(
            a >= min_angle - 1e-9,
            "triangle {t} angle {a} < {min_angle}: {:?}",
            m.corners(t)
        );
        if max_edge.is_finite() {
            let l = max_len[t];
            assert!(
                l <= EDGE_FACTOR * max_edge,
                "edge {l} > {EDGE_FACTOR}·{max_edge}"
            );
        }
    }
    // boundary nodes on polygon edges; Steiner boundary nodes follow the vertices
    for (t, k) in m.boundary_edges() {
        for v in [
            m.tris[t as usize][k as usize],
            m.tris[t as usize][(k as usize + 1) % 3],
        ] {
            let p = m.nodes[v as usize];
            let on = (0..n).any(|i| {
                let (a, b) = (ccw[i], ccw[(i + 1) % n]);
                line_dist(p, a, b) <= 1e-12 * on_edge_scale(a, b)
            });
            assert!(on, "boundary node {v} off the polygon");
        }
    }
    let mut bn: Vec<u32> = m
        .boundary_edges()
        .iter()
        .map(|&(t, k)| m.tris[t as usize][k as usize])
        .collect();
    bn.sort_unstable();
    assert!(
        bn.iter().enumerate().all(|(i, &v)| v == i as u32),
        "boundary nodes are not 0..nb"
    );
}

#[test]
fn octagon_meshes_and_is_valid() {
    let p = octagon(1.0);
    for h in [0.25, 0.2, 0.15, f64::INFINITY] {
        let m = mesh_polygon(&p, h, MIN_ANGLE).unwrap();
        check_mesh(&p, &m, h, MIN_ANGLE);
    }
}

#[test]
fn nonconvex_shapes_are_valid() {
    let shapes = [l_shape(), star(5, 1.0, 0.45), star(6, 1.0, 0.15), comb()];
    for p in &shapes {
        for h in [0.3, f64::INFINITY] {
            let m = mesh_polygon(p, h, MIN_ANGLE).unwrap();
            check_mesh(p, &m, h, MIN_ANGLE);
            // the polygon's interior defines the mesh: far fewer nodes than the convex hull would need
            assert!(m.nodes.len() >= p.len());
        }
    }
}

#[test]
fn clockwise_input_keeps_vertex_zero_first() {
    let p = octagon(1.0);
    let mut cw = p.clone();
    cw.reverse();
    let m = mesh_polygon(&cw, 0.25, MIN_ANGLE).unwrap();
    check_mesh(&cw, &m, 0.25, MIN_ANGLE);
    let n = cw.len();
    for i in 0..n {
        assert_eq!(m.nodes[i], cw[(n - i) % n]);
    }
}

#[test]
fn deterministic_and_hash_order_independent() {
    // spade's excluded faces come out of a HashSet with a random per-process seed; the
    // canonical renumbering must hide that (every call builds a fresh RandomState)
    for p in [octagon(1.0), comb(), star(5, 1.0, 0.45)] {
        let first = mesh_polygon(&p, 0.2, MIN_ANGLE).unwrap();
        for _ in 0..8 {
            assert_eq!(mesh_polygon(&p, 0.2, MIN_ANGLE).unwrap(), first);
        }
    }
}

#[test]
fn bad_input_is_rejected() {
    let bow = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
    assert!(matches!(
        mesh_polygon(&bow, 0.2, 25.0),
        Err(MeshError::SelfIntersecting { .. })
    ));
    let rep = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    assert!(matches!(
        mesh_polygon(&rep, 0.2, 25.0),
        Err(MeshError::SelfIntersecting { .. })
    ));
    let closed = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]];
    assert!(matches!(
        mesh_polygon(&closed, 0.2, 25.0),
        Err(MeshError::SelfIntersecting { .. })
    ));
    assert_eq!(
        mesh_polygon(&[[0.0, 0.0], [1.0, 0.0]], 0.2, 25.0),
        Err(MeshError::TooFewVertices)
    );
    assert_eq!(mesh_polygon(&[], 0.2, 25.0), Err(MeshError::TooFewVertices));
    let flat = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
    assert_eq!(mesh_polygon(&flat, 0.2, 25.0), Err(MeshError::ZeroArea));
    let nan = [[0.0, 0.0], [f64::NAN, 0.0], [0.0, 1.0]];
    assert!(matches!(
        mesh_polygon(&nan, 0.2, 25.0),
        Err(MeshError::Degenerate(_))
    ));
    let tri = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    for (h, a) in [
        (0.0, 25.0),
        (f64::NAN, 25.0),
        (0.2, -1.0),
        (0.2, 50.0),
        (0.2, f64::NAN),
    ] {
        assert!(matches!(
            mesh_polygon(&tri, h, a),
            Err(MeshError::Degenerate(_))
        ));
    }
}

#[test]
fn boundary_edges_of_a_square_without_refinement() {
    let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let m = mesh_polygon(&sq, f64::INFINITY, 0.0).unwrap();
    assert_eq!(m.nodes.len(), 4);
    assert_eq!(m.tris.len(), 2);
    assert_eq!(m.boundary_edges().len(), 4);
    m.sanity_check(&sq).unwrap();
    let mut bad = m.clone();
    bad.tris[0].swap(1, 2);
    assert!(bad.sanity_check(&sq).is_err());
}

#[test]
fn boundary_steiner_points_are_ordered_along_edges() {
    // a long thin rectangle forces splits of the long edges
    let p = [[0.0, 0.0], [4.0, 0.0], [4.0, 0.5], [0.0, 0.5]];
    let m = mesh_polygon(&p, 0.5, MIN_ANGLE).unwrap();
    check_mesh(&p, &m, 0.5, MIN_ANGLE);
    let nb = m.boundary_edges().len();
    assert!(nb > 4);
    // nodes 4..nb are the boundary Steiner points: bottom edge first (x increasing), …
    let steiner = &m.nodes[4..nb];
    let mut prev = (0usize, f64::NEG_INFINITY);
    for q in steiner {
        let edge = (0..4)
            .find(|&i| line_dist(*q, p[i], p[(i + 1) % 4]) == 0.0)
            .unwrap();
        let along = geom::dot(
            geom::sub(*q, p[edge]),
            geom::sub(p[(edge + 1) % 4], p[edge]),
        );
        assert!(edge > prev.0 || (edge == prev.0 && along > prev.1));
        prev = (edge, along);
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        // fixed seed, no regression files: the same cases on every run and in CI
        rng_seed: proptest::test_runner::RngSeed::Fixed(64),
        failure_persistence: None,
        ..ProptestConfig::with_cases(64)
    })]
    #[test]
    fn random_convex_polygons(
        n in 5usize..=10,
        d in 0.005f64..0.06,
        aspect in 0.3f64..1.0,
        rot in 0.0f64..PI,
        jit in prop::collection::vec(-0.45f64..0.45, 10),
        cx in -1.0f64..1.0, cy in -1.0f64..1.0,
        frac in 0.15f64..0.3,
        cw in any::<bool>(),
    ) {
        let t: Vec<f64> = (0..n).map(|i| (i as f64 + jit[i]) * 2.0 * PI / n as f64).collect();
        let mut p = ellipse_poly([cx, cy], 0.5 * d, 0.5 * d * aspect, rot, &t);
        if cw { p.reverse(); }
        let m = mesh_polygon(&p, frac * d, MIN_ANGLE).unwrap();
        check_mesh(&p, &m, frac * d, MIN_ANGLE);
        prop_assert_eq!(mesh_polygon(&p, frac * d, MIN_ANGLE).unwrap(), m);
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        // fixed seed, no regression files: the same cases on every run and in CI
        rng_seed: proptest::test_runner::RngSeed::Fixed(64),
        failure_persistence: None,
        ..ProptestConfig::with_cases(64)
    })]
    /// Random star-shaped (generally non-convex) polygons, sharp corners included.
    #[test]
    fn random_star_shaped_polygons(
        r in prop::collection::vec(0.2f64..1.0, 5..14),
        jit in prop::collection::vec(-0.4f64..0.4, 14),
        h in prop_oneof![Just(f64::INFINITY), 0.15f64..0.5],
    ) {
        let n = r.len();
        let p: Vec<Vec2> = (0..n)
            .map(|i| {
                let t = (i as f64 + jit[i]) * 2.0 * PI / n as f64;
                [r[i] * t.cos(), r[i] * t.sin()]
            })
            .collect();
        let m = mesh_polygon(&p, h, MIN_ANGLE).unwrap();
        check_mesh(&p, &m, h, MIN_ANGLE);
    }
}
