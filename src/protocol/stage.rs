//! One stage: the driver loop every stage kind shares, and the [`Protocol`] each kind follows
//! (one file per kind: [`super::settle`], [`super::relax`], [`super::compress`],
//! [`super::dynamic`], [`super::biaxial`], [`super::shear`]).
//!
//! The driver owns what is common: the motions, the inertia (restored on every exit path) and
//! the time step of the stage, the solver modes (a value handed to every step), kinetic
//! damping, velocity resets, the stability checks, the records and frames, checkpoints and
//! interruption, and the stage's summary. A kind only says how it begins, what it does before
//! and after each step, when it is done, how it ends, and what it adds to the summary. A new
//! stage kind is a new file and one arm in [`KindState::begin`].

use super::checks::{self, Domain};
use super::{balance, biaxial, compress, dynamic, relax, servo, settle, shear};
use crate::case::{Case, Motion, Stage, StageKind, TimeStep, SHEAR_BOX};
use crate::error::Failure;
use crate::io::record::Records;
use crate::io::summary::{PhaseSeconds, StageSummary};
use crate::scene::BodyKind;
use crate::solver::{timestep, Solver, StepSettings};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// What the rest of the run needs to know about the stages so far.
pub struct Context<'a> {
    pub case: &'a Case,
    pub records: Records,
    pub history: Vec<usize>,
    pub interrupted: &'a AtomicBool,
    pub domain: Domain,
    /// Simulated time of the next frame (None = frames only at stage ends).
    pub next_frame: Option<f64>,
    pub global_step: u64,
    pub progress: super::progress::Progress,
    /// Act as if interrupted once this global step is reached ([`super::RunOptions`]).
    pub interrupt_at: Option<u64>,
    /// How the stage before the current one ended (`ended_by`).
    pub previous_ended_by: Option<String>,
}

/// The solver modes a stage runs in: the driver hands them to every step of the stage in
/// [`StepSettings::modes`]; the solver keeps none.
pub use crate::solver::Modes;

/// How a stage ended (`ended_by` in summary.json).
pub type EndedBy = &'static str;

/// What a stage kind does; the driver ([`continue_stage`]) calls these in order:
/// `prepare` once (also after a resume), then per step `before_step`, the solver step and
/// `after_step`, until `after_step` says the stage is done or `max_steps` is reached; then
/// `end` and `summarize` on a normal exit.
pub trait Protocol {
    /// The solver modes of this kind; `friction` is the stage's own key. By default a loading
    /// stage's: Munjiza's potential, joints break.
    fn modes(&self, stage: &Stage) -> Modes {
        Modes {
            friction: stage.friction,
            ..Modes::DEFAULT
        }
    }
    /// Adjusts the step settings when the loop starts (also after a resume).
    fn prepare(&self, _s: &Solver, _stage: &Stage, _set: &mut StepSettings) {}
    /// Whether the driver tracks the kinetic energy of each step (beside kinetic damping).
    fn tracks_kinetic_energy(&self) -> bool {
        false
    }
    /// Before each step.
    fn before_step(
        &mut self,
        _s: &mut Solver,
        _cx: &mut StepCx,
        _set: &mut StepSettings,
    ) -> Result<(), Failure> {
        Ok(())
    }
    /// After each step (and the driver's checks and records): `Some` when the stage is done.
    fn after_step(
        &mut self,
        s: &mut Solver,
        cx: &mut StepCx,
        set: &StepSettings,
    ) -> Option<EndedBy>;
    /// After the last step of a normal exit, with the stage's inertia still in force.
    fn end(&mut self, _s: &mut Solver, _cx: &mut StepCx) {}
    /// The kind's own fields of the summary (after the inertia is restored); an
    /// error if the stage did not reach its goal.
    fn summarize(&self, s: &Solver, cx: &mut StepCx, out: &mut StageSummary)
        -> Result<(), Failure>;
}

/// What a kind sees of the stage and the run while it steps.
pub struct StepCx<'c, 'a> {
    pub stage: &'c Stage,
    pub ctx: &'c mut Context<'a>,
    pub common: &'c mut Common,
}

/// What every stage carries from one step to the next.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Common {
    /// The stage's full-size time step and the one in use (smaller while particles grow).
    pub dt: f64,
    pub step_dt: f64,
    pub start_time: f64,
    /// Total energy at the start (the energy check's reference) and the work done before it.
    pub e_ref: f64,
    pub work0: f64,
    /// The ledger's dissipation when `e_ref` was measured (for the stage's energy balance,
    /// `super::balance`; absent in checkpoints written before it was kept).
    #[serde(default)]
    pub dissipated0: Option<f64>,
    pub steps: u64,
    /// Wall seconds spent on this stage before a resume.
    pub wall_before: f64,
    /// What selective mass scaling did, if the stage asked for it.
    pub selective: Option<crate::solver::inertia::Selective>,
    /// Largest kinetic energy of the stage so far (tracked under kinetic damping or when the
    /// kind asks).
    pub peak_ke: f64,
    /// Kinetic damping: the kinetic energy after the last step, and the number of resets so far.
    pub last_ke: f64,
    pub resets: u64,
    /// The largest kinetic energy since a kind last looked, and the peak of the kinetic-damping
    /// cycle that ended at the last step.
    pub window_ke: f64,
    pub cycle_peak: Option<f64>,
    /// The servo-controlled walls of the current motions (`docs/theory.md` §9); their
    /// velocities are set after every step.
    #[serde(default)]
    pub servo: Vec<servo::Wall>,
}

/// The kind's own part of a stage's state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum KindState {
    Settle(settle::Settle),
    Relax(relax::Relax),
    Compress(compress::Compress),
    Dynamic(dynamic::Dynamic),
    Biaxial(biaxial::Biaxial),
    Shear(shear::Shear),
}

impl KindState {
    /// The kind's own preparation at the start of a stage (after motions, inertia and the step
    /// are set); may change the step in use.
    fn begin(s: &mut Solver, stage: &Stage, ctx: &mut Context, common: &mut Common) -> Self {
        let case = ctx.case;
        match &stage.kind {
            StageKind::Settle { .. } => KindState::Settle(settle::begin(s, case, stage, common)),
            StageKind::Relax { seating_stress, .. } => {
                KindState::Relax(relax::begin(s, *seating_stress))
            }
            StageKind::Compress { .. } => {
                KindState::Compress(compress::begin(s, stage, &mut ctx.records, ctx.global_step))
            }
            StageKind::Dynamic { .. } => KindState::Dynamic(dynamic::Dynamic),
            StageKind::Biaxial { .. } => KindState::Biaxial(biaxial::begin(s, &mut ctx.records)),
            StageKind::Shear { .. } => KindState::Shear(shear::begin(s, &mut ctx.records)),
        }
    }

    fn protocol(&mut self) -> &mut dyn Protocol {
        match self {
            KindState::Settle(k) => k,
            KindState::Relax(k) => k,
            KindState::Compress(k) => k,
            KindState::Dynamic(k) => k,
            KindState::Biaxial(k) => k,
            KindState::Shear(k) => k,
        }
    }
}

/// Everything a stage carries from one step to the next: with the solver state, what a
/// checkpoint needs to continue the stage exactly.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StageState {
    pub common: Common,
    pub kind: KindState,
}

impl StageState {
    /// The time step in use.
    pub fn step_dt(&self) -> f64 {
        self.common.step_dt
    }
}

/// The stage's safety factor: its own `safety`, else `solver.safety`.
pub fn safety(case: &Case, stage: &Stage) -> f64 {
    stage.safety.unwrap_or(case.solver.safety)
}

/// The motions a stage gives the bodies: each kind's walls, then the stage's own overrides.
pub fn stage_motion(s: &Solver, stage: &Stage) -> Vec<Motion> {
    let m = &s.model;
    let mut motion: Vec<Motion> = m.bodies.iter().map(|b| b.motion).collect();
    let shear = matches!(stage.kind, StageKind::Shear { .. });
    for (i, b) in m.bodies.iter().enumerate() {
        // a shear stage also sets the motion of `[[body]]` entries forming its shear box
        let piece =
            matches!(b.kind, BodyKind::Wall) || shear && SHEAR_BOX.contains(&b.name.as_str());
        if !piece {
            continue;
        }
        let wall = match &stage.kind {
            StageKind::Relax {
                seating_stress: Some(stress),
                ..
            } if b.name == "top" => Some(Motion::Servo {
                stress: *stress,
                max_velocity: crate::case::defaults::SERVO_MAX_VELOCITY,
            }),
            StageKind::Settle { .. } | StageKind::Relax { .. } => Some(Motion::Fixed),
            StageKind::Compress { .. } => Some(compress::wall_motion(stage, &b.name)),
            StageKind::Dynamic { .. } => None,
            StageKind::Biaxial { .. } => Some(biaxial::wall_motion(stage)),
            StageKind::Shear { .. } => Some(shear::wall_motion(stage, &b.name)),
        };
        if let Some(w) = wall {
            motion[i] = w;
        }
    }
    for (name, mo) in &stage.motion {
        if let Some(i) = m.body_index(name) {
            motion[i] = *mo;
        }
    }
    motion
}

/// The stage's time step: `safety` × the critical step, or the fixed one (refused above the critical).
pub fn time_step(case: &Case, s: &Solver, stage: &Stage) -> Result<f64, Failure> {
    step_and_fraction(case, s, stage).map(|(dt, _)| dt)
}

/// The stage's time step ([`time_step`]) and that step as a fraction of the critical step on
/// the solver's state, from one evaluation of the critical step: the safety factor for the
/// automatic step, Δt / Δt_crit for a fixed one, 0 where nothing is deformable. The fraction
/// is what `case::advice` compares with the measured limits.
pub fn step_and_fraction(case: &Case, s: &Solver, stage: &Stage) -> Result<(f64, f64), Failure> {
    let crit = timestep::critical(s).min();
    if (crit.is_nan() || crit < MIN_TIME_STEP) && matches!(case.solver.time_step, TimeStep::Auto) {
        return Err(case
            .source
            .error(
                "solver.time_step",
                format!(
                    "the critical time step of stage '{}' is {crit:.3e} s, below {MIN_TIME_STEP:e} s: \
                     such a run cannot advance. Look for a material with a density near 0 or a \
                     stiffness far above the others, or a body with a sliver of an element (an \
                     almost degenerate polygon, or an element_size far below the body's size)",
                    stage.name
                ),
            )
            .into());
    }
    if let (StageKind::Dynamic { duration: Some(d) }, TimeStep::Fixed(dt)) =
        (&stage.kind, case.solver.time_step)
    {
        if d / dt > MAX_STAGE_STEPS && stage.max_steps as f64 > MAX_STAGE_STEPS {
            return Err(case
                .source
                .error(
                    "solver.time_step",
                    format!(
                        "{dt:e} s would take {:.1e} steps for the {d:e} s of stage '{}' (at most \
                         {MAX_STAGE_STEPS:e}): use a longer step, a shorter duration, or max_steps",
                        d / dt,
                        stage.name
                    ),
                )
                .into());
        }
    }
    match case.solver.time_step {
        TimeStep::Auto if crit.is_finite() => {
            let g = safety(case, stage);
            Ok((g * crit, g))
        }
        TimeStep::Auto => Ok((1e-4, 0.0)), // nothing deformable: any step is stable
        TimeStep::Fixed(dt) if dt > crit => Err(case
            .source
            .error("solver.time_step", format!("{dt:e} s is above the critical time step estimate {crit:.3e} s of stage '{}'; use at most that, or \"auto\"", stage.name))
            .into()),
        TimeStep::Fixed(dt) if crit.is_finite() => Ok((dt, dt / crit)),
        TimeStep::Fixed(dt) => Ok((dt, 0.0)),
    }
}

/// The smallest critical time step a run accepts (s): below it the elements are slivers or a
/// material is nearly massless, and a stage would need more steps than any machine can run.
pub const MIN_TIME_STEP: f64 = 1e-15;

/// The most steps a dynamic stage's `duration` may need at a fixed time step.
pub const MAX_STAGE_STEPS: f64 = 1e12;

/// Writes checkpoints (the run driver implements it; `()` writes none).
pub trait Saver {
    fn save(&mut self, s: &Solver, stage: &StageState, ctx: &Context) -> Result<(), Failure>;
}

impl Saver for () {
    fn save(&mut self, _: &Solver, _: &StageState, _: &Context) -> Result<(), Failure> {
        Ok(())
    }
}

/// What a finished stage hands back: its summary entry, and the stress–strain curve of a
/// compress stage (for the plot).
pub struct Finished {
    pub summary: StageSummary,
    pub curve: Option<Vec<(f64, f64)>>,
}

/// Runs one stage.
pub fn run_stage(
    s: &mut Solver,
    stage: &Stage,
    ctx: &mut Context,
    saver: &mut dyn Saver,
) -> Result<Finished, Failure> {
    let st = begin_stage(s, stage, ctx)?;
    continue_stage(s, stage, ctx, st, saver)
}

/// Sets up a stage: motions, mass scaling, time step, and the kind's own preparation.
pub fn begin_stage(
    s: &mut Solver,
    stage: &Stage,
    ctx: &mut Context,
) -> Result<StageState, Failure> {
    s.set_motion(stage_motion(s, stage));
    let selective = s.set_inertia(stage.mass_scaling, stage.selective_mass_scaling);
    let dt = time_step(ctx.case, s, stage)?;
    let mut common = Common {
        dt,
        step_dt: dt,
        start_time: s.state.time,
        e_ref: 0.0,
        work0: s.state.ledger.work,
        dissipated0: None,
        steps: 0,
        wall_before: 0.0,
        selective,
        peak_ke: 0.0,
        last_ke: 0.0,
        resets: 0,
        window_ke: 0.0,
        cycle_peak: None,
        servo: servo::walls(s),
    };
    let kind = KindState::begin(s, stage, ctx, &mut common);
    // measured before the stage's modes are handed to a step: in the default ones
    common.e_ref = checks::total_energy(s, Modes::DEFAULT);
    common.dissipated0 = Some(s.state.ledger.dissipated);
    Ok(StageState { common, kind })
}

/// Steps a stage from `st` to its end, handing the kind's modes to every step. The solver's
/// inertia is restored on every exit path, an error or an interruption included.
pub fn continue_stage(
    s: &mut Solver,
    stage: &Stage,
    ctx: &mut Context,
    mut st: StageState,
    saver: &mut dyn Saver,
) -> Result<Finished, Failure> {
    let wall0 = Instant::now();
    let timers0 = s.timers;
    ctx.progress.start_stage(&stage.name, stage.max_steps);
    let outcome = drive(s, stage, ctx, &mut st, saver, wall0);
    if outcome.is_ok() {
        let mut cx = StepCx {
            stage,
            ctx: &mut *ctx,
            common: &mut st.common,
        };
        st.kind.protocol().end(s, &mut cx);
    }
    ctx.progress.finish();
    // measured before the inertia is restored: the stage's kinetic energy is in its masses
    let balance = outcome
        .is_ok()
        .then(|| balance::of_stage(s, ctx.case, stage, &st.common))
        .flatten();
    s.set_inertia(1.0, 0.0);
    let (ended_by, set) = outcome?;
    let wall = st.common.wall_before + wall0.elapsed().as_secs_f64();
    let mut out = base_summary(s, stage, &st.common, &set, ended_by, wall, timers0);
    if let Some(b) = &balance {
        ctx.progress.line(&format!(
            "stage {}: energy created {:.2} % of start plus work (docs/theory.md §5.7)",
            stage.name,
            100.0 * b.created_fraction()
        ));
        out.energy_warning = balance::warning(&stage.name, b);
        if let Some(w) = &out.energy_warning {
            log::warn!("{w}");
        }
    }
    out.servo = servo::held(s, &st.common.servo);
    let mut cx = StepCx {
        stage,
        ctx,
        common: &mut st.common,
    };
    st.kind.protocol().summarize(s, &mut cx, &mut out)?;
    let curve = match &st.kind {
        KindState::Compress(c) => Some(c.curve()),
        _ => None,
    };
    Ok(Finished {
        summary: out,
        curve,
    })
}

/// The step loop: returns how the stage ended and its last step settings.
fn drive(
    s: &mut Solver,
    stage: &Stage,
    ctx: &mut Context,
    st: &mut StageState,
    saver: &mut dyn Saver,
    wall0: Instant,
) -> Result<(EndedBy, StepSettings), Failure> {
    let case = ctx.case;
    let track = case.output.energy_every > 0;
    let mut set = StepSettings {
        dt: st.common.step_dt,
        gravity: [
            stage.gravity[0] / stage.mass_scaling,
            stage.gravity[1] / stage.mass_scaling,
        ],
        track_energy: track,
        measure: false,
        local_damping: stage.local_damping,
        modes: st.kind.protocol().modes(stage),
    };
    st.kind.protocol().prepare(s, stage, &mut set);
    let kinetic = st.kind.protocol().tracks_kinetic_energy() || stage.kinetic_damping;
    loop {
        {
            let mut cx = StepCx {
                stage,
                ctx: &mut *ctx,
                common: &mut st.common,
            };
            st.kind.protocol().before_step(s, &mut cx, &mut set)?;
        }
        st.common.step_dt = set.dt;
        set.measure = track && ctx.global_step.is_multiple_of(case.output.energy_every);
        s.step(&set);
        st.common.steps += 1;
        ctx.global_step += 1;
        if let Some((t, j)) = s.inverted {
            let msg = format!("inverted element (J = {j:.3e})");
            let place = format!(
                "{} ({}); a collision or a load faster or stiffer than the mesh takes (more damping, \
                 slower growth or loading: inflation_steps, platen_velocity; a normal_penalty far \
                 above E crushes elements first), or too large a step (solver.safety): see \
                 docs/stability.md",
                checks::where_tri(s, t),
                checks::contacts_of_tri(s, t)
            );
            return Err(checks::located(s, stage, msg, place).into());
        }
        servo::update(s, &st.common.servo, set.dt);
        let steps = st.common.steps;
        if stage.velocity_reset_every > 0 && steps.is_multiple_of(stage.velocity_reset_every) {
            s.reset_velocities();
        }
        if kinetic {
            kinetic_damping(s, stage, &mut st.common);
        }
        if steps.is_multiple_of(case.solver.check_every) {
            let work = s.state.ledger.work - st.common.work0;
            let growing = matches!(&st.kind, KindState::Settle(k) if k.growth.is_some());
            let energy = (st.common.e_ref, work);
            checks::check(s, stage, &ctx.domain, energy, growing, set.modes)?;
        }
        record(s, stage, ctx, steps)?;
        let done = {
            let mut cx = StepCx {
                stage,
                ctx: &mut *ctx,
                common: &mut st.common,
            };
            st.kind.protocol().after_step(s, &mut cx, &set)
        };
        if let Some(why) = done {
            return Ok((why, set));
        }
        if steps >= stage.max_steps {
            return Ok(("max_steps", set));
        }
        checkpoint_or_interrupt(s, ctx, st, saver, wall0)?;
        let scale = match &st.kind {
            KindState::Settle(k) => k.growth.map(|g| g.0),
            _ => None,
        };
        ctx.progress.update(steps, s.state.time, scale);
    }
}

/// Kinetic energy bookkeeping after a step: the stage's peak, the window a kind looks at, and
/// under kinetic damping the reset at each peak (all velocities zeroed where the kinetic energy
/// passed a maximum; `docs/theory.md` §5.4).
fn kinetic_damping(s: &mut Solver, stage: &Stage, c: &mut Common) {
    let ke = crate::solver::energy::kinetic(s);
    c.peak_ke = c.peak_ke.max(ke);
    if !stage.kinetic_damping {
        c.window_ke = c.window_ke.max(ke);
    }
    if stage.kinetic_damping && ke < c.last_ke {
        c.cycle_peak = Some(c.last_ke);
        s.reset_velocities();
        c.resets += 1;
        c.last_ke = 0.0;
    } else {
        c.last_ke = ke;
    }
}

/// The records of one step: energy row, body rows, frame.
fn record(s: &mut Solver, stage: &Stage, ctx: &mut Context, steps: u64) -> Result<(), Failure> {
    if let Some((t, row)) = s.last_energy.take() {
        ctx.records.energy_row(ctx.global_step - 1, t, &row);
    }
    if !ctx.history.is_empty() && steps.is_multiple_of(stage.record_every) {
        let hist = std::mem::take(&mut ctx.history);
        ctx.records.body_rows(s, ctx.global_step, &hist);
        ctx.history = hist;
    }
    if let Some(t) = ctx.next_frame {
        if s.state.time >= t {
            ctx.records.frame(s)?;
            ctx.next_frame = Some(t + ctx.case.output.frame_every);
        }
    }
    Ok(())
}

/// Writes a checkpoint every `checkpoint_every` global steps and on an interruption, then stops
/// if interrupted.
fn checkpoint_or_interrupt(
    s: &Solver,
    ctx: &mut Context,
    st: &mut StageState,
    saver: &mut dyn Saver,
    wall0: Instant,
) -> Result<(), Failure> {
    let every = ctx.case.output.checkpoint_every;
    let interrupted =
        ctx.interrupted.load(Ordering::Relaxed) || ctx.interrupt_at == Some(ctx.global_step);
    if every > 0 && (ctx.global_step.is_multiple_of(every) || interrupted) {
        st.common.wall_before += wall0.elapsed().as_secs_f64();
        saver.save(s, st, ctx)?;
        st.common.wall_before -= wall0.elapsed().as_secs_f64();
    }
    if interrupted {
        return Err(Failure::Interrupted);
    }
    Ok(())
}

/// The summary fields every stage has.
fn base_summary(
    s: &Solver,
    stage: &Stage,
    c: &Common,
    set: &StepSettings,
    ended_by: EndedBy,
    wall: f64,
    timers0: crate::solver::Timers,
) -> StageSummary {
    let tris = s.derived.active_tris.len() as f64;
    let t = s.timers;
    let phase = |a: std::time::Duration, b: std::time::Duration| (a - b).as_secs_f64();
    StageSummary {
        name: stage.name.clone(),
        kind: stage.kind.word().to_string(),
        steps: c.steps,
        time_step: set.dt,
        sim_time: s.state.time - c.start_time,
        wall_seconds: wall,
        element_steps_per_second: if wall > 0.0 {
            tris * c.steps as f64 / wall
        } else {
            0.0
        },
        ended_by: ended_by.to_string(),
        mass_scaling: stage.mass_scaling,
        selective_mass_scaling: c.selective,
        phase_seconds: PhaseSeconds {
            element: phase(t.element, timers0.element),
            detection: phase(t.detection, timers0.detection),
            contact: phase(t.contact, timers0.contact),
            integration: phase(t.integration, timers0.integration),
            joint: s
                .model
                .fracture
                .as_ref()
                .map(|_| phase(t.joint, timers0.joint)),
        },
        contact_pairs: s.state.pairs.len(),
        detections: s.state.detections,
        kinetic_damping_resets: stage.kinetic_damping.then_some(c.resets),
        joints_broken: s.model.fracture.as_ref().map(|fr| fr.broken_count()),
        settle: None,
        relax: None,
        compress: None,
        biaxial: None,
        shear: None,
        servo: None,
        energy_warning: None,
    }
}
