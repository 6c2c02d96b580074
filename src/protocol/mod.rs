//! `fdem run`: generate the sample, then run the case's stages in order, writing frames, CSV
//! files and `summary.json`.

pub mod breakage;
pub mod checkpoint;
pub mod checks;
pub mod modulus;
pub mod progress;
pub mod stage;

use crate::case::Case;
use crate::error::Failure;
use crate::io::{self, record, summary};
use crate::solver::{build, Solver};
use serde_json::json;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// How a run is driven, beside its case.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Print nothing but errors.
    pub quiet: bool,
    /// Continue from the checkpoint in the output folder.
    pub resume: bool,
    /// Act as if interrupted (Ctrl-C) once this global step is reached: the hook by which tests
    /// cut a run to resume it.
    pub interrupt_at: Option<u64>,
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Runs every stage of a validated case (in the current thread pool), writing all outputs.
pub fn run_case(case: &Case, opts: &RunOptions) -> Result<(), Failure> {
    if case.stages.is_empty() {
        return Err(crate::error::CaseError {
            file: Some(case.source.file.clone()),
            ..crate::error::CaseError::new(
                "the case has no [[stage]]: add stages (settle, relax, compress or dynamic) to run",
            )
        }
        .into());
    }
    let (quiet, resume) = (opts.quiet, opts.resume);
    let t0 = Instant::now();
    let scene = crate::scene::build(case)?;
    let mut solver = build::for_scene(case, &scene);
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
    io::prepare_output(case)?;
    io::sample::write(case, &scene)?;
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
        interrupt_at: opts.interrupt_at,
    };
    let mut writer = checkpoint::Writer {
        path: case.run.output.join(checkpoint::FILE),
        fingerprint: checkpoint::fingerprint(case),
        stage: 0,
        stages_done: Vec::new(),
    };
    let mut summary = summary::head(case, &scene);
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
            io::plot::stress_strain_png(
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
    summary::write(case, &summary)?;
    outcome
}
