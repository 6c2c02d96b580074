//! `fdem run`: generate the sample, then run the case's stages in order, writing frames, CSV
//! files and `summary.json`.

pub mod breakage;
pub mod checkpoint;
pub mod checks;
pub mod modulus;
pub mod progress;
pub mod record;
pub mod stage;

use crate::app;
use crate::case::Case;
use crate::cli::CaseArgs;
use crate::contact::ContactLaw;
use crate::error::Failure;
use crate::model::Model;
use crate::scene::{BodyKind, Scene};
use crate::solver::{Inflation, Solver};
use serde_json::json;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// The contact law of a case: penalties and μ = tan(friction angle).
pub fn contact_law(case: &Case) -> ContactLaw {
    ContactLaw {
        pn: case.contact.normal_penalty,
        pt: case.contact.tangential_penalty,
        mu: case.contact.friction_angle.tan(),
    }
}

/// A solver for a built scene (the generated particles are registered for gradual inflation).
pub fn solver_for(case: &Case, scene: &Scene) -> Solver {
    let model = Model::from_scene(case, scene);
    let mut s = Solver::new(model, contact_law(case));
    if let Some(rep) = &scene.sample {
        let (bodies, centres) = scene
            .bodies
            .iter()
            .enumerate()
            .filter(|(_, b)| matches!(b.kind, BodyKind::Particle { .. }))
            .map(|(i, b)| (i as u32, b.centre))
            .unzip();
        s.inflation = Some(Inflation {
            lambda: rep.lambda,
            bodies,
            centres,
            first: true,
            max_radius: 0.0,
        });
    }
    s
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

pub fn run(args: &CaseArgs) -> Result<(), Failure> {
    let case = app::load_case(args)?;
    if case.stages.is_empty() {
        return Err(crate::error::CaseError {
            file: Some(case.source.file.clone()),
            ..crate::error::CaseError::new(
                "the case has no [[stage]]: add stages (settle, relax, compress or dynamic) to run",
            )
        }
        .into());
    }
    let pool = app::pool(case.run.threads);
    pool.install(|| run_case(&case, args.quiet, args.resume))
}

fn run_case(case: &Case, quiet: bool, resume: bool) -> Result<(), Failure> {
    let t0 = Instant::now();
    let scene = crate::scene::build(case)?;
    let mut solver = solver_for(case, &scene);
    // refuse a fixed time step above any stage's critical estimate before writing anything
    for st in &case.stages {
        let mut probe = Solver::new(solver.model.clone(), solver.law);
        probe.set_motion(stage::stage_motion(&probe, st));
        stage::time_step(case, &probe, st)?;
    }
    let mut history = Vec::new();
    for n in &case.output.body_history {
        match solver.model.body_index(n) {
            Some(b) => history.push(b),
            None => {
                let particles = scene.sample.as_ref().map_or(0, |s| s.particles);
                let msg = format!(
                    "no body is named \"{n}\"; the sample has particles p0 … p{}",
                    particles.saturating_sub(1)
                );
                return Err(case.source.error("output.body_history", msg).into());
            }
        }
    }
    let checkpoint = if resume {
        Some(checkpoint::read(case, &case.run.output)?)
    } else {
        None
    };
    app::prepare_output(case)?;
    app::write_sample(case, &scene)?;
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));

    let mut ctx = stage::Context {
        case,
        records: record::Records::new(&case.run.output, &case.run.name, &case.output.fields),
        history,
        interrupted: &INTERRUPTED,
        domain: checks::Domain::of(&solver),
        next_frame: (case.output.frame_every > 0.0).then_some(0.0),
        global_step: 0,
        progress: progress::Progress::new(quiet),
        // test hook: behave as if Ctrl-C came after this many steps (for interrupt/resume tests)
        interrupt_at: std::env::var("FDEM_INTERRUPT_AT_STEP")
            .ok()
            .and_then(|v| v.parse().ok()),
    };
    let mut writer = checkpoint::Writer {
        path: case.run.output.join(checkpoint::FILE),
        fingerprint: checkpoint::fingerprint(case),
        stage: 0,
        stages_done: Vec::new(),
    };
    let mut summary = app::summary_head(case, &scene);
    if solver.model.fracture.is_some() {
        // split breakable bodies: three nodes per triangle
        summary["nodes"] = json!(solver.model.x.len());
        summary["joints"] = json!(solver.model.joints());
    }
    let mut resumed = None;
    match checkpoint {
        Some(cp) => {
            let (stage, st, next_frame, global_step, done) =
                checkpoint::restore(cp, &mut solver, &mut ctx.records);
            ctx.next_frame = next_frame;
            ctx.global_step = global_step;
            writer.stage = stage;
            writer.stages_done = done;
            resumed = Some(st);
            ctx.progress.line(&format!(
                "resuming stage {} at step {global_step}",
                case.stages[stage].name
            ));
        }
        None => ctx.records.frame(&solver)?,
    }
    let mut outcome = Ok(());
    for (i, st) in case.stages.iter().enumerate().skip(writer.stage) {
        writer.stage = i;
        let result = match resumed.take() {
            Some(state) => stage::continue_stage(&mut solver, st, &mut ctx, state, &mut writer),
            None => stage::run_stage(&mut solver, st, &mut ctx, &mut writer),
        };
        match result {
            Ok(v) => {
                ctx.progress.line(&format!(
                    "stage {}: {} steps, ended by {}, {:.1} s",
                    st.name,
                    v["steps"],
                    v["ended_by"].as_str().unwrap_or(""),
                    v["wall_seconds"].as_f64().unwrap_or(0.0)
                ));
                writer.stages_done.push(v);
            }
            Err(e) => {
                outcome = Err(e);
                break;
            }
        }
    }
    // last frame (unless one was just taken at this time, or the run was interrupted)
    if !matches!(outcome, Err(Failure::Interrupted))
        && ctx.records.frames.last().map(|f| f.0) != Some(solver.time)
    {
        ctx.records.frame(&solver)?;
    }
    let stages = &writer.stages_done;
    summary["stages"] = json!(stages);
    summary["total_wall_seconds"] = json!(t0.elapsed().as_secs_f64());
    if let Err(e) = &outcome {
        summary["error"] = json!(e.to_string());
    }
    ctx.records
        .flush(case.output.energy_every > 0, !ctx.history.is_empty())?;
    if let Some(b) = breakage::summary(&solver) {
        summary["fracture"] = b;
    }
    if let Some(st) = stages.iter().rev().find(|s| s["kind"] == "compress") {
        summary["constrained_modulus"] = st["constrained_modulus"].clone();
        summary["k0"] = st["k0"].clone();
        if let Some(curve) = st["curve"].as_array() {
            let pts: Vec<(f64, f64)> = curve
                .iter()
                .filter_map(|p| Some((p[0].as_f64()?, p[1].as_f64()?)))
                .collect();
            let fit =
                modulus::fit(&pts).map(|f| (f.modulus, f.intercept, f.strain_lo, f.strain_hi));
            let title = format!(
                "{}: stage {}",
                case.run.name,
                st["name"].as_str().unwrap_or("")
            );
            crate::output::plot::stress_strain_png(
                &case.run.output.join("stress_strain.png"),
                &title,
                &pts,
                fit,
            )?;
        }
    }
    // the curve was carried for the plot only
    if let Some(arr) = summary["stages"].as_array_mut() {
        for st in arr {
            if let Some(o) = st.as_object_mut() {
                o.remove("curve");
            }
        }
    }
    app::write_summary(case, &summary)?;
    outcome
}
