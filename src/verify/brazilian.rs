//! Brazilian disc (issue 5 §6): a disc of diameter D = 50 mm with joints on every interior edge,
//! compressed between two rigid platens (the bottom one fixed, the top one moving down at
//! 0.05 m/s). The peak platen force P (N per m of thickness) gives the splitting tensile strength
//! $σ_t = 2P/(πD)$, which must match `fracture.tensile_strength` (5 MPa) within 10 % on the finest
//! mesh. The rows show the error and the run time of every mesh (the convergence sequence D/8 …
//! D/24); a further row checks that the disc splits along the loaded diameter (most broken
//! joints lie within D/8 of the vertical axis).
//!
//! * **Mesh**: symmetric about the loaded diameter, with a straight line of edges along it (the
//!   left half meshed by the mesher, and its mirror image; `aligned_mesh`). On the plain
//!   Delaunay mesh of the whole disc (one row of the full suite) the crack has to zig-zag over
//!   edges up to ~30° off the axis, which the Brazilian stress state (σ_y = −3σ_x at the centre)
//!   presses shut, and 2P/(πD) comes out about 14 % above f_t at D/16 (a known mesh-orientation bias of
//!   joint-element fracture).
//! * **Loading**: 0.05 m/s, the peak after ~1.5 ms, ≈ 90 P-wave transits of the disc:
//!   quasi-static without mass scaling or local damping (0.025 m/s gives the same peak within
//!   a few per cent; `docs/verification.md`).
//! * **Peak**: of the platen force averaged over [`WINDOW`] steps; breaking joints cause contact
//!   transients a few steps long (the unaveraged peak is printed by `examples/brazilian_disc.rs`).
//! * **Outline**: flats of width D/10 at the loaded ends (the flattened Brazilian test): a single
//!   vertex against a flat platen would crush locally long before the disc splits.

use super::elastic::row;
use super::{auto_dt, settings, Row};
use crate::solver::Solver;
use std::time::Instant;

/// The disc's diameter D (m).
pub const D: f64 = 0.05;
/// The joints' tensile strength f_t (Pa): the splitting stress 2P/(πD) the test should meet.
pub(crate) const FT: f64 = 5e6;
/// The top platen's speed of the suite (m/s).
pub(crate) const SPEED: f64 = 0.05;
/// Steps over which the platen force is averaged: breaking joints give contact transients a few
/// steps long (newly exposed faces meet their neighbours and the platen at once); the averaged
/// force is what a load cell would read. 200 steps are ~0.5 % of the time to the peak.
pub const WINDOW: usize = 200;

/// The disc case as TOML: `h` the element size (m), `v` the top platen's speed (m/s).
pub fn case_text(h: f64, v: f64) -> String {
    let (pts, yc) = outline();
    let poly: Vec<String> = pts
        .iter()
        .map(|p| format!("[{:.17e}, {:.17e}]", p[0], p[1]))
        .collect();
    format!(
        "[run]\nname = \"brazilian-disc\"\n\
         [materials.rock]\ndensity = 2180.0\nyoung = 20e9\npoisson = 0.2\ndamping = 4078.0\n\
         [contact]\nfriction_angle = 30.0\nnormal_penalty = 200e9\ntangential_penalty = 100e9\n\
         [fracture]\ntensile_strength = {FT:e}\ncohesion = 20e6\ninternal_friction_angle = 30.0\n\
         fracture_energy_i = 10.0\nfracture_energy_ii = 50.0\n\
         [[body]]\nname = \"disc\"\npolygon = [{}]\nelement_size = {h:e}\n\
         [[body]]\nname = \"bottom\"\npolygon = [[-0.03, {b0:e}], [0.03, {b0:e}], [0.03, {b1:e}], [-0.03, {b1:e}]]\nmotion = \"fixed\"\nelement_size = 0.01\n\
         [[body]]\nname = \"top\"\npolygon = [[-0.03, {t0:e}], [0.03, {t0:e}], [0.03, {t1:e}], [-0.03, {t1:e}]]\nmotion = {{ velocity = [0.0, {vy:e}] }}\nelement_size = 0.01\n",
        poly.join(", "),
        b0 = -yc - 0.01,
        b1 = -yc,
        t0 = yc,
        t1 = yc + 0.01,
        vy = -v,
    )
}

/// The disc outline (CCW) and the height `yc` of its flats.
pub(crate) fn outline() -> (Vec<[f64; 2]>, f64) {
    let r = 0.5 * D;
    // circle of 120 vertices, cut by flats at |y| = r cos(asin(0.1)): the flat half-width is D/20
    let half = 0.1 * r;
    let yc = (r * r - half * half).sqrt();
    let n = 120;
    let flat = (half / r).asin(); // angular half-width of a flat
    let gap = flat + 1.5f64.to_radians(); // no circle vertex this close to the axis
    let mut pts = Vec::new();
    for k in 0..n {
        let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        let off = |c: f64| (a - c).abs();
        if off(0.5 * std::f64::consts::PI) < gap {
            if pts.last() != Some(&[-half, yc]) {
                pts.push([half, yc]);
                pts.push([-half, yc]);
            }
        } else if off(1.5 * std::f64::consts::PI) < gap {
            if pts.last() != Some(&[half, -yc]) {
                pts.push([-half, -yc]);
                pts.push([half, -yc]);
            }
        } else {
            pts.push([r * a.cos(), r * a.sin()]);
        }
    }
    (pts, yc)
}

/// A mesh of the disc that is symmetric about the loaded diameter, with a straight line of
/// edges along it: the left half meshed by the mesher, and its mirror image. (The Delaunay mesh
/// of the whole disc has no such line: a crack along the diameter must zig-zag over edges up to
/// ~30° off the axis, where the Brazilian stress state, σ_y = −3σ_x, presses the faces together,
/// and the peak load rises above the tensile-strength value; see `docs/verification.md`.)
pub(crate) fn aligned_mesh(h: f64) -> crate::mesh::TriMesh {
    let (pts, yc) = outline();
    // left half, CCW: from the top of the axis over the left side to the bottom of the axis
    let mut half: Vec<[f64; 2]> = vec![[0.0, yc]];
    let start = pts.iter().position(|p| p[1] == yc && p[0] < 0.0).unwrap();
    let mut i = start;
    loop {
        half.push(pts[i]);
        if pts[i][1] == -yc && pts[i][0] < 0.0 {
            break;
        }
        i = (i + 1) % pts.len();
    }
    half.push([0.0, -yc]);
    let left = crate::mesh::mesh_polygon(&half, h, 25.0).expect("half disc meshes");
    let mut nodes = left.nodes.clone();
    let mut map = Vec::with_capacity(nodes.len());
    for p in &left.nodes {
        if p[0] == 0.0 {
            map.push(map.len() as u32);
        } else {
            map.push(nodes.len() as u32);
            nodes.push([-p[0], p[1]]);
        }
    }
    // the mirror images, re-oriented CCW
    let mut tris = left.tris.clone();
    for t in &left.tris {
        tris.push([map[t[0] as usize], map[t[2] as usize], map[t[1] as usize]]);
    }
    // nodes used by the left half keep their ids, so map[i] == i on the axis
    debug_assert!(left
        .nodes
        .iter()
        .enumerate()
        .all(|(i, p)| p[0] != 0.0 || map[i] == i as u32));
    crate::mesh::TriMesh { nodes, tris }
}

/// What one disc test gave.
pub struct Disc {
    /// Peak of the force of the disc on the top platen, averaged over [`WINDOW`] steps (N per m).
    pub peak: f64,
    /// Peak of the unaveraged force (N per m).
    pub raw_peak: f64,
    /// Platen travel at the peak (m).
    pub travel_at_peak: f64,
    /// Steps taken.
    pub steps: u64,
    /// Number of triangles of the disc.
    pub triangles: usize,
    /// Number of joints.
    pub joints: usize,
    /// Number of joints broken at the end.
    pub broken: usize,
    /// Fraction of the broken joints whose midpoint lies within D/8 of the loaded axis x = 0.
    pub near_axis: f64,
    /// The solver at the end of the test (its timers, for the example's timings).
    pub solver: Solver,
}

/// Runs the disc test until the averaged force has dropped to a third of its peak (the disc
/// split), the platen has travelled 30 % beyond the peak's travel, or 1 % of D.
pub fn run_disc(h: f64, v: f64, safety: f64, aligned: bool) -> Disc {
    let case = crate::case::from_text("verify.toml", &case_text(h, v)).expect("disc case is valid");
    let mut scene = crate::scene::build(&case).expect("disc scene builds");
    if aligned {
        scene.bodies[0].mesh = aligned_mesh(h);
    }
    let mut s = crate::solver::build::for_scene(&case, &scene);
    let top = s.model.body_index("top").expect("top platen");
    let dt = auto_dt(&s, safety);
    let mut set = settings(dt, [0.0, 0.0]);
    set.track_energy = false;
    let nodes = s.model.bodies[top].nodes.clone();
    let (mut peak, mut at, mut raw_peak) = (0.0f64, 0.0, 0.0f64);
    let max_travel = 0.01 * D;
    // the platen force averaged over the last WINDOW steps (a ring buffer, summed in order)
    let mut ring = vec![0.0f64; WINDOW];
    while (s.state.time * v) < max_travel {
        s.step(&set);
        // force of the disc on the top platen, upwards
        let mut fy = 0.0;
        for n in nodes.clone() {
            fy += s.model.f[n as usize][1];
        }
        raw_peak = raw_peak.max(fy);
        ring[(s.state.step_count as usize) % WINDOW] = fy;
        let mean = ring.iter().sum::<f64>() / WINDOW as f64;
        if log::log_enabled!(log::Level::Debug) && s.state.step_count.is_multiple_of(1000) {
            log::debug!(
                "step {} travel {:.3e} fy {:.4e} mean {:.4e} broken {}",
                s.state.step_count,
                s.state.time * v,
                fy,
                mean,
                s.state.joints_broken
            );
        }
        if mean > peak {
            peak = mean;
            at = s.state.time * v;
        }
        // past the peak: split (the force fell to a third) or clearly softening (travel 30 %
        // beyond the peak's)
        if s.state.joints_broken > 0 && (mean < peak / 3.0 || s.state.time * v > 1.3 * at) {
            break;
        }
    }
    let fr = s.model.fracture.as_ref().expect("disc has joints");
    let (mut broken, mut near) = (0usize, 0usize);
    for (j, st) in fr.state.iter().enumerate() {
        if st.broken {
            broken += 1;
            let n = fr.nodes[j];
            let x = 0.5 * (s.model.x_ref[n[0] as usize][0] + s.model.x_ref[n[1] as usize][0]);
            if x.abs() <= D / 8.0 {
                near += 1;
            }
        }
    }
    Disc {
        peak,
        raw_peak,
        travel_at_peak: at,
        steps: s.state.step_count,
        triangles: s.model.tri.len(),
        joints: fr.len(),
        broken,
        near_axis: if broken > 0 {
            near as f64 / broken as f64
        } else {
            0.0
        },
        solver: s,
    }
}

/// Element sizes of the convergence sequence (m): D/8 … D/24; `--quick` runs the two coarsest.
pub(crate) const SIZES: [f64; 4] = [D / 8.0, D / 12.0, D / 16.0, D / 24.0];

/// The suite's Brazilian-disc rows, over the element sizes of [`SIZES`].
pub(crate) fn brazilian(quick: bool) -> Vec<Row> {
    let sizes: &[f64] = if quick { &SIZES[..2] } else { &SIZES };
    let mut rows = Vec::new();
    let mut runs: Vec<(f64, bool)> = sizes.iter().map(|&h| (h, true)).collect();
    if !quick {
        // the plain Delaunay mesh, for comparison (not held to the 10 %)
        runs.push((SIZES[2], false));
    }
    for &(h, aligned) in &runs {
        let t0 = Instant::now();
        let d = run_disc(h, SPEED, 0.5, aligned);
        let secs = t0.elapsed().as_secs_f64();
        let finest = aligned && h == SIZES[SIZES.len() - 1];
        let sigma = 2.0 * d.peak / (std::f64::consts::PI * D);
        let mut r = row(
            "brazilian disc",
            &format!(
                "2P/(pi D) Pa, h = D/{:.0}{} ({} tri)",
                D / h,
                if aligned { "" } else { " delaunay" },
                d.triangles
            ),
            FT,
            sigma,
            // only the finest mesh is held to the 10 %; the others show the trend
            if finest { 0.1 } else { 0.5 },
        );
        r.seconds = secs;
        rows.push(r);
        if finest {
            let mut r = row(
                "brazilian disc",
                "broken joints within D/8 of axis",
                1.0,
                d.near_axis,
                0.5,
            );
            r.seconds = 0.0;
            rows.push(r);
        }
    }
    rows
}
