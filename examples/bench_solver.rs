//! Benchmark of the explicit solver: triangle-steps per second (deformable triangles × steps /
//! wall seconds, all phases included) on the paper's generated sample, for 1 and 2 threads, with
//! the split by phase.
//!
//! `cargo run --release --example bench_solver [-- SETTLE_STEPS TIMED_STEPS [POROSITY]]`
//!
//! The sample is first packed as the settle stage packs it (untimed: frictionless growth with the
//! surface-aware potential and local damping, pausing while overlaps are deep), so that the timed
//! steps see the contacts of a dense packing; then the same state is stepped on 1 and on 2
//! threads with friction and Munjiza's potential, as in the compress stage.

use fdem::solver::{Solver, StepSettings};
use std::path::Path;
use std::time::Instant;

fn main() {
    let raw: Vec<String> = std::env::args().skip(1).collect();
    let settle_steps = raw
        .first()
        .and_then(|a| a.parse().ok())
        .unwrap_or(10_000u64);
    let timed_steps = raw.get(1).and_then(|a| a.parse().ok()).unwrap_or(2_000u64);
    let sets: Vec<String> = raw
        .get(2)
        .map(|n| vec![format!("sample.porosity={n}")])
        .unwrap_or_default();
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper_confined_compression.toml");
    let case = fdem::case::load(&path, &sets).expect("case");
    let scene = fdem::scene::build(&case).expect("scene");
    let mut s = fdem::run::solver_for(&case, &scene);
    let settle = &case.stages[0];
    s.set_motion(fdem::run::stage::stage_motion(&s, settle));
    let dt = case.solver.safety * fdem::solver::timestep::critical(&s).min();
    // pack: grow the particles (as the settle stage does, without its pauses) with local damping
    let lambda = s.inflation.as_ref().map(|i| i.lambda).unwrap_or(1.0);
    let s0 = 1.0 / lambda;
    s.scale_particles(s0);
    let k = lambda.powf(1.0 / settle_steps.max(1) as f64);
    let mut scale = s0;
    let pool2 = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    s.friction = false;
    s.surface_potential = true;
    let mut packing_steps = 0u64;
    pool2.install(|| {
        let mut paused = false;
        while scale < 1.0 && packing_steps < 4 * settle_steps {
            if packing_steps % 10 == 0 {
                paused =
                    fdem::run::checks::max_depth_ratio(&s) > fdem::run::stage::GROWTH_PAUSE_DEPTH;
            }
            if !paused {
                let next = (scale * k).min(1.0);
                s.scale_particles(next / scale);
                scale = next;
            }
            packing_steps += 1;
            let set = StepSettings {
                dt: dt * scale,
                gravity: [0.0, -9.81],
                track_energy: false,
                measure: false,
                local_damping: 0.7,
            };
            s.step(&set);
        }
    });
    println!(
        "paper sample (porosity {}): {} triangles ({} on the surface), packed in {packing_steps} steps to {:.1} % of full size, {} candidate pairs",
        case.sample.as_ref().map_or(0.0, |p| p.porosity),
        s.active_tris.len(),
        s.model.surface.len(),
        100.0 * scale,
        s.pairs.len()
    );
    s.friction = true;
    s.surface_potential = false;
    for threads in [1usize, 2] {
        let mut t = Solver::clone_state(&s);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let set = StepSettings {
            dt: dt * scale,
            gravity: [0.0, -9.81],
            track_energy: false,
            measure: false,
            local_damping: 0.0,
        };
        let t0 = Instant::now();
        pool.install(|| {
            for _ in 0..timed_steps {
                t.step(&set);
            }
        });
        let wall = t0.elapsed().as_secs_f64();
        let tm = t.timers;
        let total = tm.total().as_secs_f64().max(1e-12);
        let pct = |d: std::time::Duration| 100.0 * d.as_secs_f64() / total;
        println!(
            "threads {threads}: {:.2} M triangle-steps/s ({timed_steps} steps in {wall:.2} s); element {:.0} %, detection {:.0} % ({} detections), contact {:.0} %, integration {:.0} %",
            t.active_tris.len() as f64 * timed_steps as f64 / wall / 1e6,
            pct(tm.element),
            pct(tm.detection),
            t.detections,
            pct(tm.contact),
            pct(tm.integration)
        );
    }
}
