//! Insertion topology, masses, the intact-contact rule, and a pulled jointed bar.

use crate::case;
use crate::model::Model;
use crate::solver::{Solver, StepSettings};

const BAR: &str = "[materials.rock]\ndensity = 2180.0\nyoung = 20e9\npoisson = 0.2\ndamping = 4078.0\n\
    [[body]]\nname = \"bar\"\npolygon = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.02], [0.0, 0.02]]\nelement_size = 0.01\n\
    [[body]]\nname = \"floor\"\npolygon = [[0.0, -0.03], [0.1, -0.03], [0.1, -0.01], [0.0, -0.01]]\nmotion = \"fixed\"\nelement_size = 0.02\n";

fn build(text: &str) -> (crate::case::Case, crate::scene::Scene, Model) {
    let case = case::from_text("t.toml", text).unwrap();
    let scene = crate::scene::build(&case).unwrap();
    let m = Model::from_scene(&case, &scene);
    (case, scene, m)
}

#[test]
fn every_interior_edge_gets_one_joint_and_masses_are_kept() {
    let (_, scene, plain) = build(BAR);
    let (_, _, m) = build(&format!("{BAR}[fracture]\n"));
    assert!(plain.fracture.is_none());
    let fr = m.fracture.as_ref().unwrap();
    let bar = &scene.bodies[0].mesh;
    let nt = bar.tris.len();
    let boundary = bar.boundary_edges().len();
    // interior edges: each counted by two triangles
    assert_eq!(fr.len(), (3 * nt - boundary) / 2);
    assert_eq!(fr.breakable, vec![0]);
    // split body: three nodes per triangle; the fixed floor is not split
    let b = &m.bodies[0];
    assert_eq!((b.nodes.end - b.nodes.start) as usize, 3 * nt);
    assert_eq!(
        m.bodies[1].nodes.end - m.bodies[1].nodes.start,
        plain.bodies[1].nodes.end - plain.bodies[1].nodes.start
    );
    assert_eq!(m.tri.len(), plain.tri.len());
    assert_eq!(m.surface, plain.surface);
    assert_eq!(m.surface_edges, plain.surface_edges);
    // masses
    let total = |m: &Model| m.mass.iter().sum::<f64>();
    assert!((total(&m) - total(&plain)).abs() <= 1e-12 * total(&plain));
    assert!((m.bodies[0].mass - plain.bodies[0].mass).abs() <= 1e-12 * plain.bodies[0].mass);
    // each (triangle, edge) holds at most one joint; each joint is seen from both sides, its
    // node pairs coincide, and face A lies to the right of i0 -> i1 (B to the left)
    let mut seen = vec![0u32; fr.len()];
    for (t, js) in fr.tri_joints.iter().enumerate() {
        for (k, &j) in js.iter().enumerate() {
            if j == super::NO_JOINT {
                assert!(t >= nt || m.surface_edges[t] & (1 << k) != 0);
                continue;
            }
            seen[j as usize] += 1;
            assert_eq!(
                m.surface_edges[t] & (1 << k),
                0,
                "a joint on a boundary edge"
            );
        }
    }
    assert!(seen.iter().all(|&c| c == 2));
    let cross = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    for (j, n) in fr.nodes.iter().enumerate() {
        assert_eq!(m.x[n[0] as usize], m.x[n[3] as usize]);
        assert_eq!(m.x[n[1] as usize], m.x[n[2] as usize]);
        let centroid = |t: u32| {
            let x = m.tri_x(t as usize);
            [
                (x[0][0] + x[1][0] + x[2][0]) / 3.0,
                (x[0][1] + x[1][1] + x[2][1]) / 3.0,
            ]
        };
        let (a, b) = (fr.tris[j][0], fr.tris[j][1]);
        let (p0, p1) = (m.x[n[0] as usize], m.x[n[1] as usize]);
        assert!(
            cross(p0, p1, centroid(a)) < 0.0,
            "A must lie right of i0 -> i1"
        );
        assert!(
            cross(p0, p1, centroid(b)) > 0.0,
            "B must lie left of i0 -> i1"
        );
        // the joint's nodes are corners of its two triangles
        for (s, t) in [a, b].iter().enumerate() {
            let tri = m.tri[*t as usize];
            let pair = if s == 0 { [n[0], n[1]] } else { [n[3], n[2]] };
            assert!(pair.iter().all(|p| tri.contains(p)));
        }
    }
    // intact: one fragment, no same-body contact anywhere
    assert!(fr.fragment[..nt].iter().all(|&f| f == 0));
    assert!(!fr.same_body_contact(0, 1));
}

#[test]
fn a_broken_joint_opens_the_surface_and_allows_contact_across_it() {
    let (_, _, mut m) = build(&format!("{BAR}[fracture]\n"));
    let j = 0;
    let (a, b) = {
        let fr = m.fracture.as_mut().unwrap();
        fr.state[j].broken = true;
        (fr.tris[j][0], fr.tris[j][1])
    };
    m.refresh_fracture();
    let fr = m.fracture.as_ref().unwrap();
    let (ka, kb) = (fr.edges[j][0], fr.edges[j][1]);
    assert_ne!(m.surface_edges[a as usize] & (1 << ka), 0);
    assert_ne!(m.surface_edges[b as usize] & (1 << kb), 0);
    assert!(m.surface.contains(&a) && m.surface.contains(&b));
    assert!(m.surface.windows(2).all(|w| w[0] < w[1]));
    assert!(fr.same_body_contact(a, b));
    assert!(fr.broken_fraction()[a as usize] > 0.0);
}

/// A bar pulled apart by its end nodes (displacement control, slow): it breaks, into two
/// fragments, and the peak mean stress is near f_t (the crack zig-zags along inclined edges,
/// which carry part of the load in shear; tolerance 10 %).
#[test]
fn a_pulled_jointed_bar_breaks_near_the_tensile_strength() {
    let ft = 2e6;
    let case = case::from_text(
        "t.toml",
        &format!("{BAR}[fracture]\ntensile_strength = {ft:e}\ncohesion = 10e6\n"),
    )
    .unwrap();
    let scene = crate::scene::build(&case).unwrap();
    let mut s = Solver::new(
        Model::from_scene(&case, &scene),
        crate::solver::build::contact_law(&case),
    );
    let dt = 0.3 * crate::solver::timestep::critical(&s).min();
    let set = StepSettings {
        dt,
        gravity: [0.0, 0.0],
        track_energy: false,
        measure: false,
        local_damping: 0.0,
        modes: crate::solver::Modes::DEFAULT,
    };
    let nodes = s.model.bodies[0].nodes.clone();
    let left: Vec<usize> = nodes
        .clone()
        .map(|n| n as usize)
        .filter(|&n| s.model.x_ref[n][0] < 1e-12)
        .collect();
    let right: Vec<usize> = nodes
        .clone()
        .map(|n| n as usize)
        .filter(|&n| s.model.x_ref[n][0] > 0.1 - 1e-12)
        .collect();
    let v = 0.05; // m/s: the peak strain 1e-4 comes after 0.2 ms (≈ 30 wave transits)
    let mut peak = 0.0f64;
    for _ in 0..200_000 {
        s.step(&set);
        let u = v * s.state.time;
        for &n in &left {
            s.model.x[n] = s.model.x_ref[n];
            s.model.v[n] = [0.0, 0.0];
        }
        for &n in &right {
            s.model.x[n] = [s.model.x_ref[n][0] + u, s.model.x_ref[n][1]];
            s.model.v[n] = [v, 0.0];
        }
        // internal + joint forces on the right end nodes pull them back: the load
        let f: f64 = right.iter().map(|&n| -s.model.f[n][0]).sum();
        peak = peak.max(f);
        if s.state.joints_broken > 0 && f < 0.05 * peak {
            break;
        }
    }
    let fr = s.model.fracture.as_ref().unwrap();
    let sigma = peak / 0.02;
    eprintln!(
        "bar: peak {sigma:e} Pa after {} steps, {} broken",
        s.state.step_count,
        fr.broken_count()
    );
    assert!(fr.broken_count() > 0);
    let frags = fr.fragment_areas(&s.model.tri_body, &s.model.a0);
    assert!(frags.len() >= 2, "{} fragments", frags.len());
    assert!(
        (sigma / ft - 1.0).abs() < 0.1,
        "peak mean stress {sigma:e} Pa vs f_t {ft:e}"
    );
}
