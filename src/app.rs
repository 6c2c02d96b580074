//! The commands: what `fdem run | generate | check | verify` do, from a parsed command line to
//! files in the output folder.

use crate::case::{self, Case, StageKind};
use crate::cli::{CaseArgs, Cli, Command};
use crate::error::{CaseError, Failure, RunError};
use crate::geom::Vec2;
use crate::output::{atomic, vtu};
use crate::scene::{self, Scene};
use crate::solver::timestep;
use serde_json::{json, Value};
use std::path::Path;
use std::time::Instant;

pub fn execute(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Generate(args) => generate(&args),
        Command::Run(args) => crate::run::run(&args),
        Command::Check { case, set } => check(&case, &set),
        Command::Verify {
            quick,
            output,
            quiet,
        } => crate::verify::run(quick, output.as_deref(), quiet),
    }
}

/// Loads the case and applies the command-line overrides of `run.output` and `run.threads`.
pub fn load_case(args: &CaseArgs) -> Result<Case, CaseError> {
    let mut case = case::load(&args.case, &args.set)?;
    if let Some(o) = &args.output {
        case.run.output = o.clone();
    }
    if let Some(t) = args.threads {
        case.run.threads = t;
    }
    Ok(case)
}

/// A thread pool of the requested size (0 = all cores), local to this run.
pub fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

/// Makes sure the output folder exists and can be written, before anything else is written.
pub fn prepare_output(case: &Case) -> Result<(), CaseError> {
    let dir = &case.run.output;
    let fail = |e: std::io::Error| {
        case.source.error(
            "run.output",
            format!("cannot write the output folder {}: {e}", dir.display()),
        )
    };
    std::fs::create_dir_all(dir).map_err(fail)?;
    let probe = dir.join(".fdem-write-probe");
    std::fs::write(&probe, b"").map_err(fail)?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

fn generate(args: &CaseArgs) -> Result<(), Failure> {
    let case = load_case(args)?;
    let t0 = Instant::now();
    let scene = pool(case.run.threads).install(|| scene::build(&case))?;
    prepare_output(&case)?;
    write_sample(&case, &scene)?;
    let mut summary = summary_head(&case, &scene);
    summary["generate_wall_seconds"] = json!(t0.elapsed().as_secs_f64());
    write_summary(&case, &summary)?;
    if !args.quiet {
        print_scene(&case, &scene);
        eprintln!("wrote {}", case.run.output.display());
    }
    Ok(())
}

/// `sample.vtu` (shrunken particles) and `sample_inflated.vtu`, with cell data `particle`.
pub fn write_sample(case: &Case, scene: &Scene) -> Result<(), RunError> {
    for (file, shrunk) in [("sample.vtu", true), ("sample_inflated.vtu", false)] {
        let mut pts: Vec<Vec2> = Vec::with_capacity(scene.nodes());
        let mut tris = Vec::with_capacity(scene.triangles());
        let mut ids = Vec::with_capacity(scene.triangles());
        for b in &scene.bodies {
            let base = pts.len() as u32;
            match (&b.shrunk, shrunk) {
                (Some(s), true) => pts.extend_from_slice(s),
                _ => pts.extend_from_slice(&b.mesh.nodes),
            }
            tris.extend(
                b.mesh
                    .tris
                    .iter()
                    .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
            );
            ids.extend(std::iter::repeat_n(b.id, b.mesh.tris.len()));
        }
        vtu::write_triangles(
            &case.run.output.join(file),
            &pts,
            &tris,
            vec![vtu::Field::I32("particle", ids)],
            vec![],
        )?;
    }
    Ok(())
}

/// The summary fields every command writes: version, case, counts and the sample section.
pub fn summary_head(case: &Case, scene: &Scene) -> Value {
    let sample = scene.sample.as_ref().map(|s| {
        json!({
            "porosity_target": s.porosity_target,
            "porosity_achieved": s.porosity_achieved,
            "n0": s.n0,
            "lambda": s.lambda,
            "omega": s.omega,
            "grading": s.classes.iter().map(|c| json!({
                "d": c.d, "fraction_target": c.fraction_target,
                "fraction_achieved": c.fraction_achieved, "particles": c.count,
            })).collect::<Vec<_>>(),
        })
    });
    json!({
        "fdem_version": env!("CARGO_PKG_VERSION"),
        "case": case.source.file.display().to_string(),
        "name": case.run.name,
        "seed": case.run.seed,
        "threads": case.run.threads,
        "particles": scene.sample.as_ref().map_or(0, |s| s.particles),
        "bodies": scene.bodies.len(),
        "triangles": scene.triangles(),
        "nodes": scene.nodes(),
        "joints": 0,
        "sample": sample,
        "stages": [],
    })
}

pub fn write_summary(case: &Case, summary: &Value) -> Result<(), RunError> {
    let mut text =
        serde_json::to_string_pretty(summary).map_err(|e| RunError::Other(e.to_string()))?;
    text.push('\n');
    atomic::write(&case.run.output.join("summary.json"), text.as_bytes())
}

fn print_scene(case: &Case, scene: &Scene) {
    if let Some(s) = &scene.sample {
        eprintln!(
            "sample: {} particles, porosity {:.4} (target {:.4}), n0 = {:.4}, lambda = {:.4}, omega = {}",
            s.particles, s.porosity_achieved, s.porosity_target, s.n0, s.lambda, s.omega
        );
        for c in &s.classes {
            eprintln!(
                "  class d = [{:.4}, {:.4}] m: {:5} particles, fraction {:.4} (target {:.4})",
                c.d[0], c.d[1], c.count, c.fraction_achieved, c.fraction_target
            );
        }
    }
    eprintln!(
        "{}: {} bodies, {} triangles, {} nodes",
        case.run.name,
        scene.bodies.len(),
        scene.triangles(),
        scene.nodes()
    );
}

/// Triangle-steps per second assumed by `fdem check` for its run-time estimate (one core; see the
/// README's benchmark).
pub const ASSUMED_TRIANGLE_STEPS_PER_SECOND: f64 = 1.5e7;

fn check(path: &Path, set: &[String]) -> Result<(), Failure> {
    let case = case::load(path, set)?;
    let t0 = Instant::now();
    // Build the scene as a run would (cheap: placement and meshing take milliseconds), so that the
    // counts, the placement's success and the time steps are exactly those of the run.
    let scene = pool(case.run.threads).install(|| scene::build(&case))?;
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
    let mut solver = crate::run::solver_for(&case, &scene);
    let height = case.sample.as_ref().map_or(0.0, |s| s.height);
    let first = timestep::critical(&solver);
    if solver.model.fracture.is_some() {
        println!(
            "fracture: {} joints; split nodes: {}",
            solver.model.joints(),
            solver.model.x.len()
        );
        println!(
            "critical time step: element {:.3e} s, contact {:.3e} s, joint {:.3e} s (all bodies free; each stage below uses its own motions)",
            first.element, first.contact, first.joint
        );
    } else {
        println!(
            "critical time step: element {:.3e} s, contact {:.3e} s (all bodies free; each stage below uses its own motions)",
            first.element, first.contact
        );
    }
    for st in &case.stages {
        solver.set_motion(crate::run::stage::stage_motion(&solver, st));
        let selective = solver.set_inertia(st.mass_scaling, st.selective_mass_scaling);
        let dt = crate::run::stage::time_step(&case, &solver, st)?;
        let tris = solver.active_tris.len();
        let steps = match st.kind {
            StageKind::Compress {
                platen_velocity,
                until_strain,
            } => ((until_strain * height / platen_velocity) / dt).ceil() as u64,
            StageKind::Dynamic { duration: Some(d) } => ((d / dt).ceil() as u64).min(st.max_steps),
            _ => st.max_steps,
        };
        let secs = steps as f64 * tris as f64 / ASSUMED_TRIANGLE_STEPS_PER_SECOND;
        let bound = matches!(st.kind, StageKind::Settle { .. } | StageKind::Relax { .. });
        println!(
            "stage {} ({}): time step {dt:.3e} s{}{}, {} {} steps, {:.3e} s simulated, about {} on one core",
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
            steps as f64 * dt,
            human(secs)
        );
    }
    println!("checked in {:.2} s", t0.elapsed().as_secs_f64());
    Ok(())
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
