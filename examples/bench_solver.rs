//! Benchmark of the explicit solver: triangle-steps per second (deformable triangles × steps /
//! wall seconds, all phases included) on the paper's generated sample, for 1 and 2 threads, with
//! the split by phase.
//!
//! ```text
//! cargo run --release --example bench_solver -- [PACK_STEPS [TIMED_STEPS [POROSITY]]]
//!     [--checkpoint DIR_OR_FILE] [--config CASE.toml] [--set KEY=VALUE]... [--threads 1,2]
//!     [--rounds R] [--dt DT]
//! ```
//!
//! Default (self-packing): the sample is first packed as the settle stage packs it (untimed:
//! frictionless growth with the surface-aware potential and local damping, pausing while overlaps
//! are deep), so that the timed steps see the contacts of a dense packing.
//!
//! `--checkpoint`: instead, the state is loaded from the `checkpoint.json` of a run of the case
//! (`--config`, default `configs/paper_confined_compression.toml`, with the same `--set`s as the
//! run; written when `output.checkpoint_every > 0`, e.g. `fdem run CASE --set
//! output.checkpoint_every=50000 --output DIR`), with the motions and time step of the stage it
//! was written in (printed with its fraction of the loaded geometry's critical step). PACK_STEPS
//! and POROSITY are then ignored.
//!
//! Either way the same state is then stepped TIMED_STEPS times on each thread count with friction
//! and Munjiza's potential, as in the compress stage. With `--rounds R` the timed steps are run in
//! R rounds, the thread counts taking turns (1, 2, 1, 2, ...), each on its own copy of the state;
//! the figures are then the medians over the rounds, and the speed-up the median of the ratios of
//! neighbouring rounds, which a shared machine's drifting load disturbs far less. `--dt DT` steps
//! with a shorter Δt than the stage's own (a comparison with a peer code at its Δt).

use fdem::solver::{Solver, StepSettings};
use std::path::{Path, PathBuf};
use std::time::Instant;

struct Args {
    pack_steps: u64,
    timed_steps: u64,
    porosity: Option<String>,
    checkpoint: Option<PathBuf>,
    config: PathBuf,
    sets: Vec<String>,
    threads: Vec<usize>,
    rounds: usize,
    dt: Option<f64>,
}

fn usage(msg: &str) -> ! {
    eprintln!(
        "bench_solver: {msg}\nusage: bench_solver [PACK_STEPS [TIMED_STEPS [POROSITY]]] \
         [--checkpoint DIR_OR_FILE] [--config CASE.toml] [--set KEY=VALUE]... [--threads 1,2] \
         [--rounds R] [--dt DT]"
    );
    std::process::exit(2)
}

fn parse() -> Args {
    let mut a = Args {
        pack_steps: 10_000,
        timed_steps: 2_000,
        porosity: None,
        checkpoint: None,
        config: Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs/paper_confined_compression.toml"),
        sets: Vec::new(),
        threads: vec![1, 2],
        rounds: 1,
        dt: None,
    };
    let mut positional = 0;
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .unwrap_or_else(|| usage(&format!("{name} needs a value")))
        };
        match arg.as_str() {
            "--checkpoint" => a.checkpoint = Some(value("--checkpoint").into()),
            "--config" => a.config = value("--config").into(),
            "--set" => a.sets.push(value("--set")),
            "--threads" => {
                a.threads = value("--threads")
                    .split(',')
                    .map(|t| t.trim().parse().unwrap_or_else(|_| usage("bad --threads")))
                    .collect()
            }
            "--rounds" => {
                a.rounds = value("--rounds")
                    .parse()
                    .ok()
                    .filter(|&r| r > 0)
                    .unwrap_or_else(|| usage("bad --rounds"))
            }
            "--dt" => {
                a.dt = Some(
                    value("--dt")
                        .parse()
                        .ok()
                        .filter(|&d: &f64| d > 0.0 && d.is_finite())
                        .unwrap_or_else(|| usage("bad --dt")),
                )
            }
            _ if arg.starts_with("--") => usage(&format!("unknown option {arg}")),
            _ => {
                match positional {
                    0 => a.pack_steps = arg.parse().unwrap_or_else(|_| usage("bad PACK_STEPS")),
                    1 => a.timed_steps = arg.parse().unwrap_or_else(|_| usage("bad TIMED_STEPS")),
                    2 => a.porosity = Some(arg),
                    _ => usage("too many arguments"),
                }
                positional += 1;
            }
        }
    }
    a
}

fn main() {
    let args = parse();
    let mut sets = args.sets.clone();
    if args.checkpoint.is_none() {
        if let Some(n) = &args.porosity {
            sets.push(format!("sample.porosity={n}"));
        }
    }
    let case = fdem::case::load(&args.config, &sets).expect("case");
    let scene = fdem::scene::build(&case).expect("scene");
    let mut s = fdem::solver::build::for_scene(&case, &scene);
    let (dt, gravity) = match &args.checkpoint {
        Some(path) => {
            let dir = if path.is_file() {
                path.parent().unwrap_or(Path::new(".")).to_path_buf()
            } else {
                path.clone()
            };
            let (stage, st) =
                fdem::protocol::load_solver(&case, &dir, &mut s).unwrap_or_else(|e| {
                    eprintln!("bench_solver: {e}");
                    std::process::exit(1)
                });
            // a fresh detection marks the pairs the kernel can skip (a loaded checkpoint runs
            // the kernel on all of them until its next detection); the final state is the same
            s.detect();
            let g = case.stages[stage].gravity;
            let k = s.state.mass_scale;
            println!(
                "checkpoint {} (stage {:?}, step {}): {} triangles ({} on the surface), {} candidate pairs",
                dir.join(fdem::protocol::CHECKPOINT_FILE).display(),
                case.stages[stage].name,
                s.state.step_count,
                s.derived.active_tris.len(),
                s.model.surface.len(),
                s.state.pairs.len()
            );
            // the margin of the stage's step on the loaded geometry (the stage set its step
            // from the geometry at its start)
            let c = fdem::solver::timestep::critical(&s);
            println!(
                "stage step {:.4e} s; critical step of the loaded state {:.4e} s (element {:.4e}, contact {:.4e}): the step is {:.3} of it",
                st.step_dt(),
                c.min(),
                c.element,
                c.contact,
                st.step_dt() / c.min()
            );
            (st.step_dt(), [g[0] / k, g[1] / k])
        }
        None => {
            let (_, dt) = pack(&mut s, &case, args.pack_steps);
            (dt, [0.0, -9.81])
        }
    };
    // `--dt`: a shorter step than the stage's own (e.g. a peer code's, for a comparison at
    // equal Δt); a longer one would step past the stage's stability estimate
    let dt = match args.dt {
        Some(d) if d > dt => usage(&format!(
            "--dt {d:e} s is above the stage's own step {dt:e} s"
        )),
        Some(d) => {
            println!("time step {d:e} s (--dt; the stage's own: {dt:e} s)");
            d
        }
        None => dt,
    };
    pair_census(&s, dt);
    let set = StepSettings {
        dt,
        gravity,
        track_energy: false,
        measure: false,
        local_damping: 0.0,
        modes: fdem::solver::Modes::DEFAULT,
    };
    let steps = args.timed_steps;
    let per_round = steps.div_ceil(args.rounds as u64);
    let tris = s.derived.active_tris.len() as f64;
    struct Run {
        threads: usize,
        pool: rayon::ThreadPool,
        state: Solver,
        steps: u64,
        wall: f64,
        /// triangle-steps per second of each round
        rates: Vec<f64>,
    }
    let mut runs: Vec<Run> = args
        .threads
        .iter()
        .map(|&threads| Run {
            threads,
            pool: rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap(),
            state: {
                let mut c = s.clone_state();
                c.state.detections = 0; // count this run's own
                c
            },
            steps: 0,
            wall: 0.0,
            rates: Vec::new(),
        })
        .collect();
    for _ in 0..args.rounds {
        for r in runs.iter_mut() {
            let n = per_round.min(steps - r.steps);
            let t = &mut r.state;
            let t0 = Instant::now();
            r.pool.install(|| {
                for _ in 0..n {
                    t.step(&set);
                }
            });
            let wall = t0.elapsed().as_secs_f64();
            r.steps += n;
            r.wall += wall;
            r.rates.push(tris * n as f64 / wall.max(1e-12));
        }
    }
    let median = |v: &mut Vec<f64>| -> f64 {
        v.sort_by(f64::total_cmp);
        let n = v.len();
        if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        }
    };
    let base_rates = runs[0].rates.clone();
    for r in &runs {
        let t = &r.state;
        let tm = t.timers;
        let total = tm.total().as_secs_f64().max(1e-12);
        let pct = |d: std::time::Duration| 100.0 * d.as_secs_f64() / total;
        let us = |d: std::time::Duration| 1e6 * d.as_secs_f64() / r.steps.max(1) as f64;
        let rate = if args.rounds > 1 {
            median(&mut r.rates.clone())
        } else {
            tris * r.steps as f64 / r.wall
        };
        let speedup = if args.rounds > 1 && r.threads != runs[0].threads {
            let mut q: Vec<f64> = r
                .rates
                .iter()
                .zip(&base_rates)
                .map(|(a, b)| a / b)
                .collect();
            format!(
                ", {:.2} x {} thread(s) (median of {} rounds)",
                median(&mut q),
                runs[0].threads,
                q.len()
            )
        } else {
            String::new()
        };
        println!(
            "threads {}: {:.2} M triangle-steps/s ({} steps in {:.2} s, {:.0} us/step{speedup}); element {:.0} % ({:.0} us), detection {:.0} % ({:.0} us, {} detections), contact {:.0} % ({:.0} us), integration {:.0} % ({:.0} us)",
            r.threads,
            rate / 1e6,
            r.steps,
            r.wall,
            1e6 * r.wall / r.steps.max(1) as f64,
            pct(tm.element),
            us(tm.element),
            pct(tm.detection),
            us(tm.detection),
            t.state.detections,
            pct(tm.contact),
            us(tm.contact),
            pct(tm.integration),
            us(tm.integration),
        );
    }
    // the thread counts must have computed the same bits
    let bits = |t: &Solver| -> Vec<u64> {
        let m = &t.model;
        m.x.iter()
            .chain(&m.v)
            .chain(&m.f)
            .flat_map(|p| [p[0].to_bits(), p[1].to_bits()])
            .chain([
                t.state.ledger.work.to_bits(),
                t.state.ledger.dissipated.to_bits(),
            ])
            .collect()
    };
    let first = bits(&runs[0].state);
    let same = runs.iter().all(|r| bits(&r.state) == first);
    // FNV-1a of the bits, to compare builds back to back
    let hash = first.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b).wrapping_mul(0x0000_0100_0000_01b3)
    });
    println!(
        "final states (x, v, f, energy ledger) of all thread counts {} (hash {hash:016x})",
        if same { "bit-identical" } else { "DIFFER" }
    );
    if !same {
        std::process::exit(1);
    }
}

/// Packs the sample as the settle stage does (growth, pausing while an overlap is too deep),
/// on 2 threads; returns the particle scale reached and the time step of that geometry.
fn pack(s: &mut Solver, case: &fdem::case::Case, settle_steps: u64) -> (f64, f64) {
    let settle = &case.stages[0];
    s.set_motion(fdem::protocol::stage_motion(s, settle));
    let critical = |s: &Solver| case.solver.safety * fdem::solver::timestep::critical(s).min();
    let dt = critical(s);
    // pack: grow the particles (as the settle stage does, with its pauses) with local damping;
    // the step is the critical one of the current geometry, re-evaluated every 2 % of growth as
    // settle does (a damped triangle's limit falls as the square of its size, so the full-size
    // step × scale is unstable on the shrunken sample)
    let lambda = s.state.inflation.as_ref().map(|i| i.lambda).unwrap_or(1.0);
    let s0 = 1.0 / lambda;
    s.scale_particles(s0);
    let (mut dt_now, mut dt_scale) = (critical(s).min(dt), s0);
    let k = lambda.powf(1.0 / settle_steps.max(1) as f64);
    let mut scale = s0;
    let pool2 = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut packing_steps = 0u64;
    pool2.install(|| {
        let mut paused = false;
        while scale < 1.0 && packing_steps < 4 * settle_steps {
            if packing_steps.is_multiple_of(10) {
                paused = fdem::protocol::max_depth_ratio(s) > fdem::protocol::GROWTH_PAUSE_DEPTH;
            }
            if !paused {
                let next = (scale * k).min(1.0);
                s.scale_particles(next / scale);
                scale = next;
                if scale >= 1.02 * dt_scale {
                    (dt_now, dt_scale) = (critical(s).min(dt), scale);
                }
            }
            packing_steps += 1;
            let set = StepSettings {
                dt: dt_now,
                gravity: [0.0, -9.81],
                track_energy: false,
                measure: false,
                local_damping: 0.7,
                modes: fdem::solver::Modes {
                    surface_potential: true,
                    friction: false,
                    ..fdem::solver::Modes::DEFAULT
                },
            };
            s.step(&set);
        }
    });
    println!(
        "paper sample (porosity {}): {} triangles ({} on the surface), packed in {packing_steps} steps to {:.1} % of full size, {} candidate pairs",
        case.sample.as_ref().map_or(0.0, |p| p.porosity),
        s.derived.active_tris.len(),
        s.model.surface.len(),
        100.0 * scale,
        s.state.pairs.len()
    );
    (scale, dt_now)
}

/// Prints what the candidate pairs of the state are: boxes apart (the first quick reject), boxes
/// overlapping without force (separating axis, or an overlap without force), touching.
fn pair_census(s: &Solver, dt: f64) {
    let m = &s.model;
    let (mut apart, mut touching) = (0usize, 0usize);
    for p in &s.state.pairs {
        let (a, b) = (p.a as usize, p.b as usize);
        let (xa, xb) = (m.tri_x(a), m.tri_x(b));
        let lo = |x: &[[f64; 2]; 3], k: usize| x[0][k].min(x[1][k]).min(x[2][k]);
        let hi = |x: &[[f64; 2]; 3], k: usize| x[0][k].max(x[1][k]).max(x[2][k]);
        if (0..2).any(|k| hi(&xa, k) < lo(&xb, k) || hi(&xb, k) < lo(&xa, k)) {
            apart += 1;
            continue;
        }
        let (mut fa, mut fb, mut slip) = ([[0.0; 2]; 3], [[0.0; 2]; 3], p.slip);
        let o = fdem::contact::pair_forces(
            &xa,
            &m.tri_v(a),
            &xb,
            &m.tri_v(b),
            &s.config.law,
            dt,
            &mut slip,
            &mut fa,
            &mut fb,
        );
        touching += o.touching as usize;
    }
    let n = s.state.pairs.len().max(1) as f64;
    let pct = |k: usize| 100.0 * k as f64 / n;
    let far = s.state.pairs.iter().filter(|p| !p.near).count();
    println!(
        "candidate pairs the kernel skips (more than the buffer apart at the last detection): {:.1} % ({far})",
        pct(far)
    );
    println!(
        "candidate pairs: {:.1} % boxes apart, {:.1} % boxes overlapping without force, {:.1} % touching ({touching})",
        pct(apart),
        pct(s.state.pairs.len() - apart - touching),
        pct(touching)
    );
}
