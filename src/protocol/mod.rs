//! The protocol layer: a run's stages in order ([`run_case`]), each driven by
//! `stage::continue_stage` under its kind's `stage::Protocol` (one file per kind), writing
//! frames, CSV files, checkpoints and `summary.json` through `crate::io`.

pub(crate) mod balance;
pub(crate) mod biaxial;
mod biaxial_summary;
pub(crate) mod breakage;
pub(crate) mod checkpoint;
pub(crate) mod checks;
pub(crate) mod compress;
pub(crate) mod compress_summary;
pub(crate) mod consolidation;
pub(crate) mod dynamic;
pub(crate) mod modulus;
pub(crate) mod progress;
pub(crate) mod relax;
pub(crate) mod servo;
pub(crate) mod settle;
pub(crate) mod shear;
mod shear_summary;
pub(crate) mod stage;
#[cfg(test)]
mod stage_tests;

pub use checkpoint::{load_solver, FILE as CHECKPOINT_FILE};
pub use checks::max_depth_ratio;
pub use settle::GROWTH_PAUSE_DEPTH;
pub use stage::stage_motion;

use crate::case::Case;
use crate::error::Failure;
use crate::io::summary::Summary;
use crate::io::{self, record};
use crate::scene::Scene;
use crate::solver::{build, Solver};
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
    let t0 = Instant::now();
    let scene = crate::scene::build(case)?;
    let mut solver = build::for_scene(case, &scene);
    let mut advice = time_step_advice(case, &solver)?;
    advice.extend(scene.overlapping_bodies());
    advice.extend(crate::case::advice::unused_materials(case));
    for w in &advice {
        log::warn!("{w}");
    }
    let history = body_history(case, &scene, &solver)?;
    let checkpoint = if opts.resume {
        Some(checkpoint::read(case, &case.run.output)?)
    } else {
        None
    };
    let _lock = io::prepare_output(case)?; // held to the end of the run
    io::sample::write(case, &scene)?;
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    let mut ctx = stage::Context {
        case,
        records: record::Records::new(&case.run.output, &case.run.name, &case.output.fields),
        history,
        interrupted: &INTERRUPTED,
        domain: checks::Domain::of(&solver),
        // the first frame is taken at t = 0 below (a fresh run), the next one frame_every later
        next_frame: (case.output.frame_every > 0.0).then_some(case.output.frame_every),
        global_step: 0,
        progress: progress::Progress::new(opts.quiet),
        interrupt_at: opts.interrupt_at,
        previous_ended_by: None,
    };
    let mut writer = checkpoint::Writer::new(case);
    let mut summary = Summary::head(case, &scene);
    summary.case_fingerprint = Some(checkpoint::fingerprint(case));
    if solver.model.fracture.is_some() {
        // split breakable bodies: three nodes per triangle
        summary.nodes = solver.model.x.len();
        summary.joints = solver.model.joints();
    }
    let outcome = run_stages(case, &mut solver, &mut ctx, &mut writer, checkpoint);
    // last frame (unless one was just taken at this time, or the run was interrupted)
    if !matches!(outcome, Err(Failure::Interrupted))
        && ctx.records.frames.last().map(|f| f.0) != Some(solver.state.time)
    {
        ctx.records.frame(&solver)?;
    }
    summary.stages = writer.stages_done.clone();
    summary.total_wall_seconds = Some(t0.elapsed().as_secs_f64());
    if let Err(e) = &outcome {
        summary.error = Some(e.to_string());
    }
    ctx.records
        .flush(case.output.energy_every > 0, !ctx.history.is_empty())?;
    summary.fracture = breakage::summary(&solver);
    summary.warnings = advice;
    results(case, &writer, &mut summary)?;
    summary.write(case)?;
    outcome
}

/// Refuses a fixed time step above any stage's critical estimate before anything is written,
/// and returns the time-step warning (`case::advice`) from each stage's step as a fraction of
/// its critical step, on the scene as built, with the stage's motions and mass scaling (as
/// `fdem check` prints them).
fn time_step_advice(case: &Case, solver: &Solver) -> Result<Vec<String>, Failure> {
    let mut fractions = Vec::with_capacity(case.stages.len());
    for st in &case.stages {
        let mut probe = Solver::new(solver.model.clone(), solver.config.law);
        probe.set_motion(stage::stage_motion(&probe, st));
        probe.set_inertia(st.mass_scaling, st.selective_mass_scaling);
        fractions.push(stage::step_and_fraction(case, &probe, st)?.1);
    }
    Ok(crate::case::advice::time_step(case, &fractions))
}

/// The bodies listed in `output.body_history`, by index.
fn body_history(case: &Case, scene: &Scene, solver: &Solver) -> Result<Vec<usize>, Failure> {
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
    Ok(history)
}

/// Runs the stages from the first (or from the checkpoint's stage), recording each finished
/// stage's summary in `writer`.
fn run_stages(
    case: &Case,
    solver: &mut Solver,
    ctx: &mut stage::Context,
    writer: &mut checkpoint::Writer,
    checkpoint: Option<checkpoint::Checkpoint>,
) -> Result<(), Failure> {
    let mut resumed = None;
    match checkpoint {
        Some(cp) => {
            let r = checkpoint::restore(cp, solver, &mut ctx.records);
            ctx.next_frame = r.next_frame;
            ctx.global_step = r.global_step;
            writer.stage = r.stage;
            writer.stages_done = r.stages_done;
            writer.last_curve = r.last_curve;
            ctx.previous_ended_by = writer.stages_done.last().map(|s| s.ended_by.clone());
            resumed = Some(r.stage_state);
            ctx.progress.line(&format!(
                "resuming stage {} at step {}",
                case.stages[r.stage].name, r.global_step
            ));
        }
        None => ctx.records.frame(solver)?,
    }
    for (i, st) in case.stages.iter().enumerate().skip(writer.stage) {
        writer.stage = i;
        let done = match resumed.take() {
            Some(state) => stage::continue_stage(solver, st, ctx, state, writer)?,
            None => stage::run_stage(solver, st, ctx, writer)?,
        };
        let v = &done.summary;
        ctx.progress.line(&format!(
            "stage {}: {} steps, ended by {}, {:.1} s",
            st.name, v.steps, v.ended_by, v.wall_seconds
        ));
        ctx.previous_ended_by = Some(done.summary.ended_by.clone());
        if let Some(curve) = done.curve {
            writer.last_curve = Some((st.name.clone(), curve));
        }
        writer.stages_done.push(done.summary);
    }
    Ok(())
}

/// The run's results from its last compress stage: modulus and K0 in the summary, and the
/// stress–strain plot.
fn results(case: &Case, writer: &checkpoint::Writer, summary: &mut Summary) -> Result<(), Failure> {
    let stages = &writer.stages_done;
    let energy = stages.iter().filter_map(|s| s.energy_warning.clone());
    summary.warnings.extend(energy);
    let compress = stages.iter().filter_map(|s| s.compress.as_ref());
    summary
        .warnings
        .extend(compress.flat_map(|c| c.warnings.iter().cloned()));
    let Some(last) = writer
        .stages_done
        .iter()
        .rev()
        .find(|s| s.compress.is_some())
    else {
        return Ok(());
    };
    let c = last.compress.as_ref().expect("a compress stage");
    summary.constrained_modulus = Some(c.constrained_modulus);
    summary.k0 = Some(c.k0);
    summary.secant_modulus = Some(c.secant_modulus);
    summary.k0_incremental = Some(c.k0_incremental);
    if let Some((name, pts)) = writer.last_curve.as_ref().filter(|(n, _)| *n == last.name) {
        let fit = modulus::fit(pts).map(|f| (f.modulus, f.intercept, f.strain_lo, f.strain_hi));
        let title = format!("{}: stage {name}", case.run.name);
        io::plot::stress_strain_png(&case.run.output.join("stress_strain.png"), &title, pts, fit)?;
    }
    Ok(())
}
