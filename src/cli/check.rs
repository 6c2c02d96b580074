//! `fdem check`: validate the case, build the scene as a run would, and print what would be built
//! with its time steps and estimated cost.

use crate::case::{self, StageKind};
use crate::error::Failure;
use crate::protocol::stage;
use crate::scene;
use crate::solver::build::{for_scene, thread_pool};
use crate::solver::timestep;
use std::path::Path;
use std::time::Instant;

/// Triangle-steps per second assumed by `fdem check` for its run-time estimate (one core; see the
/// `docs/benchmarks.md`).
pub const ASSUMED_TRIANGLE_STEPS_PER_SECOND: f64 = 1.5e7;

pub fn check(path: &Path, set: &[String]) -> Result<(), Failure> {
    let case = case::load(path, set)?;
    let t0 = Instant::now();
    // Build the scene as a run would (cheap: placement and meshing take milliseconds), so that the
    // counts, the placement's success and the time steps are exactly those of the run.
    let scene = thread_pool(case.run.threads).install(|| scene::build(&case))?;
    println!(
        "case {} ({}), seed {}",
        case.run.name,
        case.source.file.display(),
        case.run.seed
    );
    if let Some(s) = &scene.sample {
        let sp = case.sample.as_ref().expect("a sample");
        println!(
            "sample: box {} x {} m, porosity {}, {} size classes, n0 = {:.4}, lambda = {:.4}",
            sp.width,
            sp.height,
            sp.porosity,
            s.classes.len(),
            s.n0,
            s.lambda
        );
        for c in &s.classes {
            let tris: usize = scene
                .bodies
                .iter()
                .filter(|b| matches!(b.kind, scene::BodyKind::Particle { class } if s.classes[class as usize].d == c.d))
                .map(|b| b.mesh.tris.len())
                .sum();
            println!(
                "  class d = [{:.4}, {:.4}] m, fraction {:.4}: {} particles, {tris} triangles",
                c.d[0], c.d[1], c.fraction_target, c.count
            );
        }
    }
    for b in scene
        .bodies
        .iter()
        .filter(|b| !matches!(b.kind, scene::BodyKind::Particle { .. }))
    {
        println!("body {}: {} triangles", b.name, b.mesh.tris.len());
    }
    println!(
        "particles: {}\ntriangles: {}\nnodes: {}",
        scene.sample.as_ref().map_or(0, |s| s.particles),
        scene.triangles(),
        scene.nodes()
    );
    let mut solver = for_scene(&case, &scene);
    let height = case
        .sample
        .as_ref()
        .map_or_else(|| free_height(&solver), |s| s.height);
    let first = timestep::critical(&solver);
    if solver.model.fracture.is_some() {
        println!(
            "fracture: {} joints; split nodes: {}",
            solver.model.joints(),
            solver.model.x.len()
        );
        println!(
            "critical time step: element {:.3e} s, contact {:.3e} s, joint {:.3e} s, all three combined {:.3e} s (all bodies free; each stage below uses its own motions)",
            first.element, first.contact, first.joint, first.min()
        );
    } else {
        println!(
            "critical time step: element {:.3e} s, contact {:.3e} s, both combined {:.3e} s (all bodies free; each stage below uses its own motions)",
            first.element, first.contact, first.min()
        );
    }
    let fractions = print_stages(&case, &mut solver, height)?;
    let mut advice = case::advice::time_step(&case, &fractions);
    advice.extend(scene.overlapping_bodies());
    advice.extend(case::advice::unused_materials(&case));
    for w in advice {
        println!("warning: {w}");
    }
    println!("checked in {:.2} s", t0.elapsed().as_secs_f64());
    Ok(())
}

/// One line per stage: its time step, mass scaling, step count (bounded or estimated), the
/// simulated time and the run time at [`ASSUMED_TRIANGLE_STEPS_PER_SECOND`]. Returns each
/// stage's step as a fraction of its critical step (`stage::step_and_fraction`).
fn print_stages(
    case: &case::Case,
    solver: &mut crate::solver::Solver,
    height: f64,
) -> Result<Vec<f64>, Failure> {
    let mut fractions = Vec::with_capacity(case.stages.len());
    for st in &case.stages {
        solver.set_motion(stage::stage_motion(solver, st));
        let selective = solver.set_inertia(st.mass_scaling, st.selective_mass_scaling);
        let (dt, fraction) = stage::step_and_fraction(case, solver, st)?;
        fractions.push(fraction);
        let tris = solver.derived.active_tris.len();
        let steps = match st.kind {
            // a biaxial stage's loading phase (consolidation comes on top)
            StageKind::Compress {
                platen_velocity,
                until_strain,
                ..
            }
            | StageKind::Biaxial {
                platen_velocity,
                until_strain,
                ..
            } => (((until_strain * height / platen_velocity) / dt).ceil() as u64).min(st.max_steps),
            StageKind::Dynamic { duration: Some(d) } => ((d / dt).ceil() as u64).min(st.max_steps),
            // the shearing phase (consolidation comes on top)
            StageKind::Shear {
                shear_velocity,
                until_displacement,
                ..
            } => ((until_displacement / shear_velocity / dt).ceil() as u64).min(st.max_steps),
            _ => st.max_steps,
        };
        let secs = steps as f64 * tris as f64 / ASSUMED_TRIANGLE_STEPS_PER_SECOND;
        let bound = matches!(st.kind, StageKind::Settle { .. } | StageKind::Relax { .. });
        let consolidation = matches!(st.kind, StageKind::Biaxial { .. } | StageKind::Shear { .. });
        println!(
            "stage {} ({}): time step {dt:.3e} s{}{}, {} {} steps{}, {:.3e} s simulated, about {} on one core",
            st.name,
            st.kind.word(),
            inertia_note(st.mass_scaling, selective),
            if st.kinetic_damping {
                ", kinetic damping"
            } else {
                ""
            },
            if bound { "at most" } else { "about" },
            steps,
            if consolidation {
                " after consolidation"
            } else {
                ""
            },
            steps as f64 * dt,
            human(secs)
        );
    }
    Ok(fractions)
}

/// How `check` names a stage's mass scaling.
fn inertia_note(kappa: f64, selective: Option<crate::solver::inertia::Selective>) -> String {
    let mut parts = Vec::new();
    if kappa > 1.0 {
        parts.push(format!("mass scaling {kappa}"));
    }
    if let Some(sel) = selective {
        parts.push(format!(
            "selective mass scaling at quantile {}: {} triangles heavier, +{:.2} % mass",
            sel.quantile,
            sel.triangles,
            100.0 * sel.added_mass_fraction
        ));
    }
    if parts.is_empty() {
        String::new()
    } else {
        format!(" ({})", parts.join("; "))
    }
}

fn human(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// Without `[sample]`: the height of the free bodies above the `bottom` wall's top (what a compress
/// stage's platen would travel through), or their own height without a `bottom` body; 0 without
/// free bodies.
fn free_height(s: &crate::solver::Solver) -> f64 {
    use crate::protocol::relax::{extent, sample_top};
    let top = sample_top(s);
    let low = match s.model.body_index("bottom") {
        Some(b) => extent(s, b, 1).1,
        None => s
            .derived
            .free_nodes
            .iter()
            .map(|&n| s.model.x[n as usize][1])
            .fold(f64::INFINITY, f64::min),
    };
    if top.is_finite() && low.is_finite() && top > low {
        top - low
    } else {
        0.0
    }
}
