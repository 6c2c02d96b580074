//! Cost of fracture on the paper's case: the same generated sample built without and with
//! `[fracture]` (joints on every interior edge of every particle), packed a little as the settle
//! stage packs it (untimed), then stepped with friction and Munjiza's potential on one thread.
//! Prints triangle-steps/s, the joint phase's cost per joint-step, the critical time steps, and
//! the slowdown per simulated second (cost per step × steps per second of simulated time).
//!
//! `cargo run --release --example bench_fracture [-- PACK_STEPS TIMED_STEPS THREADS]`
//! (joints are held intact, as in the packing stages, so every joint-step is a full kernel call)

use fdem::solver::StepSettings;
use std::path::Path;
use std::time::Instant;

fn main() {
    let raw: Vec<String> = std::env::args().skip(1).collect();
    let pack: u64 = raw.first().and_then(|a| a.parse().ok()).unwrap_or(2_000);
    let timed: u64 = raw.get(1).and_then(|a| a.parse().ok()).unwrap_or(1_000);
    let threads: usize = raw.get(2).and_then(|a| a.parse().ok()).unwrap_or(1);
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper_confined_compression.toml");
    let text = std::fs::read_to_string(&path).expect("paper case");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut base = None;
    for fracture in [false, true] {
        let t = if fracture {
            format!("{text}\n[fracture]\n")
        } else {
            text.clone()
        };
        let case = fdem::case::from_text(path.to_str().unwrap(), &t).expect("case");
        let scene = fdem::scene::build(&case).expect("scene");
        let mut s = fdem::solver::build::for_scene(&case, &scene);
        // the packing stages hold the joints (as `fdem run` does, `joint_breakage: false` in
        // the step settings below): every joint stays intact and costs a full kernel call in the
        // timed steps (broken joints are skipped)
        s.set_motion(fdem::protocol::stage_motion(&s, &case.stages[0]));
        let crit = fdem::solver::timestep::critical(&s);
        let dt = case.solver.safety * crit.min();
        // pack a little: grow the particles from their shrunken size with local damping
        let lambda = s.state.inflation.as_ref().map(|i| i.lambda).unwrap_or(1.0);
        let s0 = 1.0 / lambda;
        s.scale_particles(s0);
        let k = (1.0 / s0).powf(1.0 / 20_000.0);
        let mut scale = s0;
        pool.install(|| {
            for _ in 0..pack {
                let next = (scale * k).min(1.0);
                s.scale_particles(next / scale);
                scale = next;
                s.step(&StepSettings {
                    dt: dt * scale,
                    gravity: [0.0, -9.81],
                    track_energy: false,
                    measure: false,
                    local_damping: 0.7,
                    modes: fdem::solver::Modes {
                        surface_potential: true,
                        friction: false,
                        joint_breakage: false,
                    },
                });
            }
        });
        s.timers = Default::default();
        let set = StepSettings {
            dt: dt * scale,
            gravity: [0.0, -9.81],
            track_energy: false,
            measure: false,
            local_damping: 0.0,
            modes: fdem::solver::Modes {
                joint_breakage: false,
                ..fdem::solver::Modes::DEFAULT
            },
        };
        let t0 = Instant::now();
        pool.install(|| {
            for _ in 0..timed {
                s.step(&set);
            }
        });
        let wall = t0.elapsed().as_secs_f64();
        let per_step = wall / timed as f64;
        let joints = s.model.joints();
        let tm = s.timers;
        println!(
            "fracture {}: {} triangles, {} nodes, {} joints ({} broken), {} pairs; critical dt {:.3e} s (element {:.3e}, contact {:.3e}, joint {:.3e}); {:.2} M triangle-steps/s, {:.1} us/step; joint phase {:.1} ns per joint-step, element {:.0} %, joint {:.0} %, detection {:.0} %, contact {:.0} %, integration {:.0} %",
            if fracture { "on " } else { "off" },
            s.derived.active_tris.len(),
            s.model.x.len(),
            joints,
            s.model.fracture.as_ref().map_or(0, |f| f.broken_count()),
            s.state.pairs.len(),
            crit.min(), crit.element, crit.contact, crit.joint,
            s.derived.active_tris.len() as f64 * timed as f64 / wall / 1e6,
            1e6 * per_step,
            if joints > 0 { 1e9 * tm.joint.as_secs_f64() / (joints as f64 * timed as f64) } else { 0.0 },
            100.0 * tm.element.as_secs_f64() / wall,
            100.0 * tm.joint.as_secs_f64() / wall,
            100.0 * tm.detection.as_secs_f64() / wall,
            100.0 * tm.contact.as_secs_f64() / wall,
            100.0 * tm.integration.as_secs_f64() / wall,
        );
        match base {
            None => base = Some((per_step, crit.min())),
            Some((p0, dt0)) => println!(
                "slowdown with fracture: {:.2} x per step, {:.2} x smaller time step, {:.2} x per simulated second",
                per_step / p0,
                dt0 / crit.min(),
                per_step / p0 * dt0 / crit.min()
            ),
        }
    }
}
