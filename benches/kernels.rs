//! Criterion benchmarks of the hot kernels and of a whole step (`cargo bench --bench kernels`).
//!
//! The packing is generated in the bench, once: `configs/small_compression.toml`'s sample
//! (about 2,100 particle triangles) grown to full size the way the settle stage grows it
//! (frictionless, surface-aware potential, local damping), so that the kernels see the
//! candidate pairs and element shapes of a dense packing rather than hand-made ones.
//!
//! * `pair/candidates`, `pair/touching`: the full contact kernel (`pair_forces`: both orderings
//!   and friction) over every candidate pair of the packing, and over the touching ones only;
//!   the throughput is pairs, so criterion prints pairs per second (1e9 / ns per pair).
//! * `pair/bbox_rejected`, `pair/sat_rejected`: the two quick-reject paths alone.
//! * `cst/internal_forces`, `cst/internal_forces_x2`: the finite-strain CST kernel over every
//!   active triangle, one at a time and two per call as the solver runs it (throughput: triangles).
//! * `joint`: the cohesive joint kernel in four regimes (throughput: joints).
//! * `step/1_thread`, `step/2_threads`: one whole solver step of the packing, as in the compress
//!   stage (friction on, Munjiza's potential), throughput triangles.
//! * `mesh/octagon`, `scene/small_compression`: meshing one particle and generating the whole
//!   sample (what the removed `#[ignore]` timing tests printed).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use fdem::contact::pair_forces;
use fdem::fracture::{joint_forces, JointLaw, JointState};
use fdem::geom::Vec2;
use fdem::solver::{Solver, StepSettings};
use std::hint::black_box;
use std::path::Path;
use std::sync::OnceLock;

/// The small example's case.
fn small_case() -> fdem::case::Case {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/small_compression.toml");
    fdem::case::load(&path, &[]).expect("small_compression.toml loads")
}

/// A packed solver and the settings of a compress-like step, built once per bench process.
struct Packed {
    solver: Solver,
    set: StepSettings,
}

fn packed() -> &'static Packed {
    static P: OnceLock<Packed> = OnceLock::new();
    P.get_or_init(|| {
        let case = small_case();
        let scene = fdem::scene::build(&case).expect("scene");
        let mut s = fdem::solver::build::for_scene(&case, &scene);
        let settle = &case.stages[0];
        s.set_motion(fdem::protocol::stage_motion(&s, settle));
        let dt = case.solver.safety * fdem::solver::timestep::critical(&s).min();
        let lambda = s.state.inflation.as_ref().map_or(1.0, |i| i.lambda);
        let steps = 3000u64;
        let k = lambda.powf(1.0 / steps as f64);
        let mut scale = 1.0 / lambda;
        s.scale_particles(scale);
        let mut n = 0u64;
        let mut paused = false;
        while scale < 1.0 && n < 4 * steps {
            if n.is_multiple_of(10) {
                paused = fdem::protocol::max_depth_ratio(&s) > fdem::protocol::GROWTH_PAUSE_DEPTH;
            }
            if !paused {
                let next = (scale * k).min(1.0);
                s.scale_particles(next / scale);
                scale = next;
            }
            n += 1;
            s.step(&StepSettings {
                dt: dt * scale,
                gravity: [0.0, -9.81],
                track_energy: false,
                measure: false,
                local_damping: 0.7,
                modes: fdem::solver::Modes {
                    surface_potential: true,
                    friction: false,
                    ..fdem::solver::Modes::DEFAULT
                },
            });
        }
        Packed {
            solver: s,
            set: StepSettings {
                dt: dt * scale,
                gravity: [0.0, -9.81],
                track_energy: false,
                measure: false,
                local_damping: 0.0,
                modes: fdem::solver::Modes::DEFAULT,
            },
        }
    })
}

/// One candidate pair's inputs, copied out of the packing.
#[derive(Clone, Copy)]
struct PairIn {
    xa: [Vec2; 3],
    va: [Vec2; 3],
    xb: [Vec2; 3],
    vb: [Vec2; 3],
    slip: [f64; 6],
}

fn bench_pairs(c: &mut Criterion) {
    let p = packed();
    let (s, dt) = (&p.solver, p.set.dt);
    let m = &s.model;
    let law = s.config.law;
    let all: Vec<PairIn> = s
        .state
        .pairs
        .iter()
        .map(|q| {
            let (a, b) = (q.a as usize, q.b as usize);
            PairIn {
                xa: m.tri_x(a),
                va: m.tri_v(a),
                xb: m.tri_x(b),
                vb: m.tri_v(b),
                slip: q.slip,
            }
        })
        .collect();
    let run = |set: &[PairIn]| {
        let mut acc = 0.0;
        for q in set {
            let (mut fa, mut fb, mut slip) = ([[0.0; 2]; 3], [[0.0; 2]; 3], q.slip);
            let o = pair_forces(
                black_box(&q.xa),
                &q.va,
                black_box(&q.xb),
                &q.vb,
                &law,
                dt,
                &mut slip,
                &mut fa,
                &mut fb,
            );
            acc += o.potential + fa[0][0] + fb[2][1];
        }
        acc
    };
    let touches = |q: &PairIn| {
        let mut slip = q.slip;
        let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
        pair_forces(
            &q.xa, &q.va, &q.xb, &q.vb, &law, dt, &mut slip, &mut fa, &mut fb,
        )
        .touching
    };
    let boxes_apart = |q: &PairIn| {
        let lo = |x: &[Vec2; 3], k: usize| x[0][k].min(x[1][k]).min(x[2][k]);
        let hi = |x: &[Vec2; 3], k: usize| x[0][k].max(x[1][k]).max(x[2][k]);
        (0..2).any(|k| hi(&q.xa, k) < lo(&q.xb, k) || hi(&q.xb, k) < lo(&q.xa, k))
    };
    let touching: Vec<PairIn> = all.iter().copied().filter(touches).collect();
    let bbox: Vec<PairIn> = all.iter().copied().filter(boxes_apart).collect();
    let sat: Vec<PairIn> = all
        .iter()
        .copied()
        .filter(|q| !boxes_apart(q) && !touches(q))
        .collect();
    eprintln!(
        "packing: {} candidate pairs, {} touching ({:.1} %), {} rejected by the boxes, {} by \
         the separating axis or touching without force",
        all.len(),
        touching.len(),
        100.0 * touching.len() as f64 / all.len().max(1) as f64,
        bbox.len(),
        sat.len()
    );
    let mut g = c.benchmark_group("pair");
    for (name, set) in [
        ("candidates", &all),
        ("touching", &touching),
        ("bbox_rejected", &bbox),
        ("sat_rejected", &sat),
    ] {
        if set.is_empty() {
            continue;
        }
        g.throughput(Throughput::Elements(set.len() as u64));
        g.bench_function(name, |b| b.iter(|| run(set)));
    }
    g.finish();
}

fn bench_cst(c: &mut Criterion) {
    let s = &packed().solver;
    let m = &s.model;
    let eta_f = s.viscosity_factor();
    let tris: Vec<_> = s
        .derived
        .active_tris
        .iter()
        .map(|&t| {
            let t = t as usize;
            let mat = &m.materials[m.tri_mat[t] as usize];
            (
                m.tri_x(t),
                m.tri_v(t),
                m.inv_x0[t],
                mat.lame,
                mat.eta * eta_f,
            )
        })
        .collect();
    let mut g = c.benchmark_group("cst");
    g.throughput(Throughput::Elements(tris.len() as u64));
    g.bench_function("internal_forces", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (x, v, inv, lame, eta) in &tris {
                if let Ok(f) = fdem::fem::internal_forces(black_box(x), v, inv, *lame, *eta) {
                    acc += f[0][0] + f[2][1];
                }
            }
            acc
        })
    });
    // the solver's path: two elements per call in f64x2
    g.bench_function("internal_forces_x2", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for q in tris.chunks_exact(2) {
                let (a, c) = (&q[0], &q[1]);
                let (f, p, _) = fdem::fem::internal_forces_x2(
                    [black_box(&a.0), black_box(&c.0)],
                    [&a.1, &c.1],
                    [&a.2, &c.2],
                    [a.3, c.3],
                    [a.4, c.4],
                );
                acc += f[0][0][0] + f[1][2][1] + p[0];
            }
            acc
        })
    });
    g.finish();
}

fn bench_joint(c: &mut Criterion) {
    const H: f64 = 0.01;
    let law = JointLaw {
        ft: 5e6,
        cohesion: 8e6,
        mu_i: 0.6,
        gi: 50.0,
        gii: 150.0,
        penalty: 2e11,
    };
    let dp = 2.0 * H * law.ft / law.penalty;
    let mut g = c.benchmark_group("joint");
    g.throughput(Throughput::Elements(1));
    // (name, opening, damage already at the current level → no growth in the loop)
    for (name, o, held) in [
        ("pre_peak", 0.5 * dp, false),
        ("post_peak_growing", 3.0 * dp, false),
        ("post_peak_held", 3.0 * dp, true),
        ("compression", -dp, false),
    ] {
        let x = [[0.0, 0.0], [H, 0.0], [H + 0.1 * dp, o], [0.0, 0.9 * o]];
        let mut st0 = JointState::default();
        if held {
            joint_forces(&x, &law, &mut st0, &mut [[0.0; 2]; 4]);
        }
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut st = st0;
                let mut f = [[0.0; 2]; 4];
                let out = joint_forces(black_box(&x), black_box(&law), &mut st, &mut f);
                f[2][1] + out.dissipated
            })
        });
    }
    g.finish();
}

fn bench_step(c: &mut Criterion) {
    let p = packed();
    let mut g = c.benchmark_group("step");
    g.throughput(Throughput::Elements(
        p.solver.derived.active_tris.len() as u64
    ));
    g.sample_size(20);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let name = if threads == 1 {
            "1_thread"
        } else {
            "2_threads"
        };
        g.bench_function(name, |b| {
            b.iter_batched_ref(
                || p.solver.clone_state(),
                |s| pool.install(|| s.step(&p.set)),
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

fn bench_generate(c: &mut Criterion) {
    let octagon: Vec<Vec2> = (0..8)
        .map(|i| {
            let t = i as f64 * std::f64::consts::PI / 4.0;
            [0.5 * t.cos(), 0.5 * t.sin()]
        })
        .collect();
    let mut g = c.benchmark_group("generate");
    g.bench_function("mesh_octagon", |b| {
        b.iter(|| fdem::mesh::mesh_polygon(black_box(&octagon), 0.25, 25.0))
    });
    let case = small_case();
    g.sample_size(10);
    g.bench_function("scene_small_compression", |b| {
        b.iter(|| fdem::scene::build(black_box(&case)).expect("scene"))
    });
    g.finish();
}

criterion_group!(
    benches,
    bench_pairs,
    bench_cst,
    bench_joint,
    bench_step,
    bench_generate
);
criterion_main!(benches);
