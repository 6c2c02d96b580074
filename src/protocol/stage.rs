//! One stage: its motions, its time step, the step loop with checks, records and stop criteria.
//!
//! * `settle` — the walls hold; the particles grow from their shrunken size to the inflated one
//!   (eq. 21) over `inflation_steps` steps (reference and current geometry scaled together, so
//!   growth itself strains nothing; growth pauses while an overlap is deeper than
//!   [`GROWTH_PAUSE_DEPTH`] of its triangles' altitude), velocities are reset every `velocity_reset_every` steps, and
//!   the stage ends when the deepest overlap relative to its particle's diameter is below
//!   `until_max_overlap`.
//! * `relax` — the top platen is lifted clear of the sample; by default under kinetic damping
//!   (all velocities zeroed whenever the kinetic energy passes a peak, so that particles thrown
//!   up by the released stresses stop instead of flying for tens of ms); the stage ends when the
//!   peak kinetic energy of a reset-to-reset cycle (without kinetic damping: the largest of a
//!   100-step window) falls below `until_kinetic_ratio` × the stage's peak.
//! * `compress` — bottom, left, right fixed; the top platen is first lowered onto the sample's
//!   highest point, then moves down at `platen_velocity` until `until_strain`.
//! * `dynamic` — the bodies' own motions with the stage's overrides, for `duration` or
//!   `max_steps`.

use super::checks::{self, Domain};
use crate::case::{Case, Motion, Stage, StageKind, TimeStep};
use crate::error::Failure;
use crate::io::record::{num, Records};
use crate::scene::BodyKind;
use crate::solver::{timestep, Solver, StepSettings};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Settle: growth also pauses while an overlap is deeper than this share of the smaller
/// triangle's altitude (the contact force must stay on the rising side of the potential).
pub const GROWTH_PAUSE_DEPTH: f64 = 0.1;
/// Settle: local damping once the particles have their full size (the light damping of the
/// growth lets them rearrange; what is left is to push the last overlaps apart and come to rest).
pub const POST_GROWTH_DAMPING: f64 = 0.7;
/// Relax: steps between two looks at the kinetic energy (the stop criterion compares the largest
/// kinetic energy of each such window with the stage's peak).
const RELAX_WINDOW: u64 = 100;
/// Steps between two looks at the overlap during growth.
const GROWTH_CHECK_EVERY: u64 = 10;
/// Settle: the time step of the growing particles is re-evaluated each time their scale has grown
/// by this factor (it is the critical step of the geometry at the start of each such interval,
/// and the limits only grow with the size).
const GROWTH_DT_INTERVAL: f64 = 1.02;

/// Settle: the step while the particles grow, from the critical step of the current (scaled)
/// geometry. It does not simply scale with the size: an element's $\omega$ falls as $1/s$ but its
/// viscous rate $c$ as $1/s^2$ ([`crate::fem::element_limit`]), so the limit of a heavily damped
/// triangle falls as $s^2$ (at a fifth of the size, 25× shorter instead of 5×).
fn growth_dt(case: &Case, s: &Solver, stage: &Stage, full: f64) -> f64 {
    let crit = timestep::critical(s).min();
    if crit.is_finite() {
        full.min(safety(case, stage) * crit)
    } else {
        full
    }
}

/// The stage's safety factor: its own `safety`, else `solver.safety`.
fn safety(case: &Case, stage: &Stage) -> f64 {
    stage.safety.unwrap_or(case.solver.safety)
}

/// Which [`GROWTH_DT_INTERVAL`] the particle scale is in.
fn growth_interval(scale: f64) -> i64 {
    (scale.ln() / GROWTH_DT_INTERVAL.ln()).floor() as i64
}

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
    /// Act as if interrupted once this global step is reached (tests).
    pub interrupt_at: Option<u64>,
}

/// The motions a stage gives the bodies.
pub fn stage_motion(s: &Solver, stage: &Stage) -> Vec<Motion> {
    let m = &s.model;
    let mut motion: Vec<Motion> = m.bodies.iter().map(|b| b.motion).collect();
    for (i, b) in m.bodies.iter().enumerate() {
        match (&stage.kind, b.kind, b.name.as_str()) {
            (StageKind::Settle { .. } | StageKind::Relax { .. }, BodyKind::Wall, _) => {
                motion[i] = Motion::Fixed
            }
            (
                StageKind::Compress {
                    platen_velocity, ..
                },
                BodyKind::Wall,
                "top",
            ) => motion[i] = Motion::Velocity([0.0, -platen_velocity]),
            (StageKind::Compress { .. }, BodyKind::Wall, _) => motion[i] = Motion::Fixed,
            _ => {}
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
    let crit = timestep::critical(s).min();
    match case.solver.time_step {
        TimeStep::Auto if crit.is_finite() => Ok(safety(case, stage) * crit),
        TimeStep::Auto => Ok(1e-4), // nothing deformable: any step is stable
        TimeStep::Fixed(dt) if dt > crit => Err(case
            .source
            .error("solver.time_step", format!("{dt:e} s is above the critical time step estimate {crit:.3e} s of stage '{}'; use at most that, or \"auto\"", stage.name))
            .into()),
        TimeStep::Fixed(dt) => Ok(dt),
    }
}

fn extent(s: &Solver, body: usize, axis: usize) -> (f64, f64) {
    let b = &s.model.bodies[body];
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for n in b.nodes.clone() {
        let v = s.model.x[n as usize][axis];
        lo = lo.min(v);
        hi = hi.max(v);
    }
    (lo, hi)
}

/// Highest point of the free bodies.
fn sample_top(s: &Solver) -> f64 {
    s.free_nodes
        .iter()
        .map(|&n| s.model.x[n as usize][1])
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The compress stage's platen and box: body indices, box width and the sample height at the
/// start of the stage.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Platen {
    pub top: usize,
    pub bottom: usize,
    pub left: usize,
    pub right: usize,
    pub width: f64,
    pub h0: f64,
}

/// Everything a stage carries from one step to the next: with the solver state, what a
/// checkpoint needs to continue the stage exactly.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StageState {
    /// The stage's full-size time step and the one in use (smaller while particles grow).
    pub dt: f64,
    pub step_dt: f64,
    pub platen: Option<Platen>,
    /// Settle: current particle scale and per-step growth factor, while growing.
    pub growth: Option<(f64, f64)>,
    pub paused: bool,
    pub start_time: f64,
    pub peak_ke: f64,
    pub e_ref: f64,
    pub work0: f64,
    pub steps: u64,
    pub last_stress: (f64, f64, f64),
    pub curve: Vec<(f64, f64)>,
    /// Wall seconds spent on this stage before a resume.
    pub wall_before: f64,
    /// What selective mass scaling did, if the stage asked for it.
    #[serde(default)]
    pub selective: Option<crate::solver::inertia::Selective>,
    /// Kinetic damping: the kinetic energy after the last step, and the number of resets so far.
    #[serde(default)]
    pub last_ke: f64,
    #[serde(default)]
    pub resets: u64,
    /// Relax: the largest kinetic energy since the stop criterion last looked, and the peak of
    /// the kinetic-damping cycle that ended at the last step.
    #[serde(default)]
    pub window_ke: f64,
    #[serde(default)]
    pub cycle_peak: Option<f64>,
}

/// Runs one stage; returns its summary entry.
pub fn run_stage(
    s: &mut Solver,
    stage: &Stage,
    ctx: &mut Context,
    saver: &mut dyn Saver,
) -> Result<Value, Failure> {
    let st = begin_stage(s, stage, ctx)?;
    continue_stage(s, stage, ctx, st, saver)
}

/// Writes checkpoints (the run driver implements it; `()` writes none).
pub trait Saver {
    fn save(&mut self, s: &Solver, stage: &StageState, ctx: &Context) -> Result<(), Failure>;
}

impl Saver for () {
    fn save(&mut self, _: &Solver, _: &StageState, _: &Context) -> Result<(), Failure> {
        Ok(())
    }
}

/// Sets up a stage: motions, mass scaling, time step, and the kind's own preparation.
pub fn begin_stage(
    s: &mut Solver,
    stage: &Stage,
    ctx: &mut Context,
) -> Result<StageState, Failure> {
    let case = ctx.case;
    s.set_motion(stage_motion(s, stage));
    let selective = s.set_inertia(stage.mass_scaling, stage.selective_mass_scaling);
    let dt = time_step(case, s, stage)?;
    let idx = |s: &Solver, n: &str| s.model.body_index(n);
    let mut platen = None;
    let mut growth: Option<(f64, f64)> = None;
    let mut growth_step = None;
    match &stage.kind {
        StageKind::Relax { .. } => {
            if let Some(t) = idx(s, "top") {
                let gap = 0.05 * (extent(s, t, 1).1 - extent(s, t, 1).0).max(1e-3);
                let lift = (sample_top(s) - extent(s, t, 1).0).max(0.0) + gap;
                s.translate_body(t, [0.0, lift]);
            }
        }
        StageKind::Compress { .. } => {
            let (t, b, l, r) = (
                idx(s, "top").unwrap(),
                idx(s, "bottom").unwrap(),
                idx(s, "left").unwrap(),
                idx(s, "right").unwrap(),
            );
            let drop = extent(s, t, 1).0 - sample_top(s);
            if drop > 0.0 && sample_top(s).is_finite() {
                s.translate_body(t, [0.0, -drop]);
            }
            let width = extent(s, r, 0).0 - extent(s, l, 0).1;
            let h0 = extent(s, t, 1).0 - extent(s, b, 1).1;
            platen = Some(Platen {
                top: t,
                bottom: b,
                left: l,
                right: r,
                width,
                h0,
            });
            ctx.records.stress = "step,time,strain,stress,lateral_stress\n".into();
        }
        StageKind::Settle { .. } => {
            if let Some(n) = stage.inflation_steps.filter(|&n| n > 0) {
                if let Some(lambda) = s.inflation.as_ref().map(|i| i.lambda) {
                    let s0 = 1.0 / lambda;
                    s.scale_particles(s0);
                    growth = Some((s0, lambda.powf(1.0 / n as f64)));
                    growth_step = Some(growth_dt(case, s, stage, dt));
                }
            }
        }
        StageKind::Dynamic { .. } => {}
    }
    s.platen_travel = 0.0;
    let mut st = StageState {
        dt,
        step_dt: growth_step.unwrap_or(dt),
        platen,
        growth,
        paused: false,
        start_time: s.time,
        peak_ke: 0.0,
        e_ref: checks::total_energy(s),
        work0: s.ledger.work,
        steps: 0,
        last_stress: (0.0, 0.0, 0.0),
        curve: Vec::new(),
        wall_before: 0.0,
        selective,
        last_ke: 0.0,
        resets: 0,
        window_ke: 0.0,
        cycle_peak: None,
    };
    if platen.is_some() {
        st.last_stress = record_stress(s, &mut st, ctx);
    }
    Ok(st)
}

/// One row of stress_strain.csv: strain = platen travel / h0, stress = vertical force on the
/// platen / width, lateral stress = mean side-wall normal force / current height.
fn record_stress(s: &Solver, st: &mut StageState, ctx: &mut Context) -> (f64, f64, f64) {
    let p = st.platen.expect("compress stage");
    let f = s.body_forces();
    let disp = s.platen_travel;
    let strain = disp / p.h0;
    let stress = f[p.top][1] / p.width;
    let lateral = 0.5 * (f[p.right][0] - f[p.left][0]) / (p.h0 - disp);
    let _ = writeln!(
        ctx.records.stress,
        "{},{},{},{},{}",
        ctx.global_step,
        num(s.time),
        num(strain),
        num(stress),
        num(lateral)
    );
    st.curve.push((strain, stress));
    (strain, stress, lateral)
}

/// Steps a stage from `st` to its end.
pub fn continue_stage(
    s: &mut Solver,
    stage: &Stage,
    ctx: &mut Context,
    mut st: StageState,
    saver: &mut dyn Saver,
) -> Result<Value, Failure> {
    let case = ctx.case;
    let wall0 = Instant::now();
    let timers0 = s.timers;
    let track = case.output.energy_every > 0;
    let gravity = [
        stage.gravity[0] / stage.mass_scaling,
        stage.gravity[1] / stage.mass_scaling,
    ];
    let mut set = StepSettings {
        dt: st.step_dt,
        gravity,
        track_energy: track,
        measure: false,
        local_damping: stage.local_damping,
    };
    let grows = stage.inflation_steps.is_some_and(|n| n > 0) && s.inflation.is_some();
    if matches!(stage.kind, StageKind::Settle { .. }) && grows && st.growth.is_none() {
        set.local_damping = set.local_damping.max(POST_GROWTH_DAMPING); // resumed after growth
    }
    // packing (settle) uses the surface-aware potential: its deep overlaps find no valleys
    s.surface_potential = matches!(stage.kind, StageKind::Settle { .. });
    s.friction = stage.friction;
    // packing (inflation of the shrunken sample, with deep transient overlaps) is a procedure, not
    // a load: joints hold there; particles break only in compress and dynamic stages
    s.joint_breakage = !matches!(
        stage.kind,
        StageKind::Settle { .. } | StageKind::Relax { .. }
    );
    let mut ended_by = "max_steps";
    ctx.progress.start_stage(&stage.name, stage.max_steps);
    loop {
        if st.growth.is_some() && st.steps.is_multiple_of(GROWTH_CHECK_EVERY) {
            st.paused = checks::max_depth_ratio(s) > GROWTH_PAUSE_DEPTH;
            if std::env::var_os("FDEM_DEBUG").is_some() && st.steps.is_multiple_of(5000) {
                let (ratio, w) = checks::deepest_pair(s);
                eprintln!(
                    "debug: step {} scale {:?} ratio {ratio:.3} pair {:?}",
                    st.steps,
                    st.growth.map(|g| g.0),
                    w.map(|(a, b)| (checks::where_tri(s, a), checks::where_tri(s, b)))
                );
            }
        }
        if let (Some((scale, k)), false) = (st.growth, st.paused) {
            let next = (scale * k).min(1.0);
            s.scale_particles(next / scale);
            if growth_interval(next) != growth_interval(scale) {
                set.dt = growth_dt(case, s, stage, st.dt);
            }
            st.growth = if next >= 1.0 { None } else { Some((next, k)) };
            if st.growth.is_none() {
                // full size: displacements count from here; from rest, the packing is damped
                // with POST_GROWTH_DAMPING while the last overlaps are pushed apart
                s.model.x_ref = s.model.x.clone();
                s.reset_velocities();
                set.local_damping = set.local_damping.max(POST_GROWTH_DAMPING);
                set.dt = st.dt;
                st.e_ref = checks::total_energy(s);
            }
        }
        st.step_dt = set.dt;
        set.measure = track && ctx.global_step.is_multiple_of(case.output.energy_every);
        s.step(&set);
        st.steps += 1;
        ctx.global_step += 1;
        if let StageKind::Compress {
            platen_velocity, ..
        } = stage.kind
        {
            s.platen_travel += platen_velocity * set.dt;
        }
        if let Some((t, j)) = s.inverted {
            return Err(checks::located(
                s,
                stage,
                format!("inverted element (J = {j:.3e})"),
                checks::where_tri(s, t),
            )
            .into());
        }
        if stage.velocity_reset_every > 0 && st.steps.is_multiple_of(stage.velocity_reset_every) {
            s.reset_velocities();
        }
        let relaxing = matches!(stage.kind, StageKind::Relax { .. });
        if relaxing || stage.kinetic_damping {
            let ke = crate::solver::energy::kinetic(s);
            st.peak_ke = st.peak_ke.max(ke);
            if !stage.kinetic_damping {
                st.window_ke = st.window_ke.max(ke); // the criterion's window (see below)
            }
            if stage.kinetic_damping && ke < st.last_ke {
                // the kinetic energy passed a peak: stop everything there (theory.md §5.4); the
                // relax criterion looks at the peaks of these cycles
                st.cycle_peak = Some(st.last_ke);
                s.reset_velocities();
                st.resets += 1;
                st.last_ke = 0.0;
            } else {
                st.last_ke = ke;
            }
        }
        if st.steps.is_multiple_of(case.solver.check_every) {
            checks::check(
                s,
                stage,
                &ctx.domain,
                st.e_ref,
                s.ledger.work - st.work0,
                st.growth.is_some(),
            )?;
        }
        if let Some((t, row)) = s.last_energy.take() {
            ctx.records.energy_row(ctx.global_step - 1, t, &row);
        }
        if !ctx.history.is_empty() && st.steps.is_multiple_of(stage.record_every) {
            let hist = ctx.history.clone();
            ctx.records.body_rows(s, ctx.global_step, &hist);
        }
        if let Some(t) = ctx.next_frame {
            if s.time >= t {
                ctx.records.frame(s)?;
                ctx.next_frame = Some(t + case.output.frame_every);
            }
        }
        let done = match &stage.kind {
            StageKind::Settle { until_max_overlap } => {
                st.growth.is_none()
                    && st.steps.is_multiple_of(100)
                    && checks::max_relative_overlap(s) < *until_max_overlap
            }
            StageKind::Relax {
                until_kinetic_ratio,
            } => {
                // under kinetic damping, the peak of each reset-to-reset cycle (the energy is
                // zero right after a reset, so a sample of it says nothing); otherwise the
                // largest kinetic energy of each RELAX_WINDOW steps
                let probe = if stage.kinetic_damping {
                    st.cycle_peak.take()
                } else if st.steps.is_multiple_of(RELAX_WINDOW) {
                    Some(std::mem::take(&mut st.window_ke))
                } else {
                    None
                };
                probe.is_some_and(|e| {
                    st.steps >= 1000 && st.peak_ke > 0.0 && e < until_kinetic_ratio * st.peak_ke
                })
            }
            StageKind::Compress { until_strain, .. } => {
                if st.steps.is_multiple_of(stage.record_every) {
                    st.last_stress = record_stress(s, &mut st, ctx);
                }
                s.platen_travel / st.platen.unwrap().h0 >= *until_strain
            }
            StageKind::Dynamic { duration: Some(d) } => s.time - st.start_time >= d - 0.5 * set.dt,
            StageKind::Dynamic { duration: None } => false,
        };
        if done {
            ended_by = match stage.kind {
                StageKind::Compress { .. } => "until_strain",
                StageKind::Dynamic { .. } => "duration",
                _ => "criterion",
            };
            break;
        }
        if st.steps >= stage.max_steps {
            break;
        }
        let every = case.output.checkpoint_every;
        let interrupted =
            ctx.interrupted.load(Ordering::Relaxed) || ctx.interrupt_at == Some(ctx.global_step);
        if every > 0 && (ctx.global_step.is_multiple_of(every) || interrupted) {
            st.wall_before += wall0.elapsed().as_secs_f64();
            saver.save(s, &st, ctx)?;
            st.wall_before -= wall0.elapsed().as_secs_f64();
        }
        if interrupted {
            return Err(Failure::Interrupted);
        }
        ctx.progress
            .update(st.steps, s.time, st.growth.map(|g| g.0));
    }
    if matches!(stage.kind, StageKind::Settle { .. }) {
        s.reset_velocities(); // the next stage starts from rest, as after the paper's resets
    }
    if st.platen.is_some() && !st.steps.is_multiple_of(stage.record_every) {
        st.last_stress = record_stress(s, &mut st, ctx);
    }
    ctx.progress.finish();
    s.set_inertia(1.0, 0.0);
    s.surface_potential = false;
    s.friction = true;
    s.joint_breakage = true;
    let wall = st.wall_before + wall0.elapsed().as_secs_f64();
    let tris = s.active_tris.len() as f64;
    let t = s.timers;
    let phase = |a: std::time::Duration, b: std::time::Duration| (a - b).as_secs_f64();
    let steps = st.steps;
    let mut v = json!({
        "name": stage.name,
        "kind": stage.kind.word(),
        "steps": steps,
        "time_step": set.dt,
        "sim_time": s.time - st.start_time,
        "wall_seconds": wall,
        "element_steps_per_second": if wall > 0.0 { tris * steps as f64 / wall } else { 0.0 },
        "ended_by": ended_by,
        "mass_scaling": stage.mass_scaling,
        "selective_mass_scaling": st.selective,
        "phase_seconds": {
            "element": phase(t.element, timers0.element),
            "detection": phase(t.detection, timers0.detection),
            "contact": phase(t.contact, timers0.contact),
            "integration": phase(t.integration, timers0.integration),
        },
        "contact_pairs": s.pairs.len(),
        "detections": s.detections,
    });
    if stage.kinetic_damping {
        v["kinetic_damping_resets"] = json!(st.resets);
    }
    if let Some(fr) = &s.model.fracture {
        v["phase_seconds"]["joint"] = json!(phase(t.joint, timers0.joint));
        v["joints_broken"] = json!(fr.broken_count());
    }
    if let Some((scale, _)) = st.growth {
        return Err(checks::located(
            s,
            stage,
            format!(
                "the particles reached only {:.1} % of their inflated size in max_steps = {} steps, a porosity of {:.3} instead of {:.3} (growth pauses while overlaps are deeper than {GROWTH_PAUSE_DEPTH} of the element altitude); raise max_steps, or ask for a larger porosity if the packing has jammed",
                100.0 * scale,
                stage.max_steps,
                case.sample.as_ref().map_or(f64::NAN, |sp| 1.0 - (1.0 - sp.porosity) * scale * scale),
                case.sample.as_ref().map_or(f64::NAN, |sp| sp.porosity)
            ),
            "whole sample".into(),
        )
        .into());
    }
    if let StageKind::Settle { .. } = stage.kind {
        v["max_relative_overlap"] = json!(checks::max_relative_overlap(s));
        v["overlap_area_fraction"] = json!(checks::overlap_area_fraction(s));
        if let Some(sp) = &case.sample {
            v["porosity_settled"] = json!(checks::porosity(s, sp.width * sp.height));
        }
    }
    if st.platen.is_some() {
        let fit = super::modulus::fit(&st.curve);
        v["constrained_modulus"] = json!(fit.as_ref().map(|f| f.modulus));
        v["modulus_strain_range"] = json!(fit.as_ref().map(|f| [f.strain_lo, f.strain_hi]));
        let ls = st.last_stress;
        v["k0"] = json!(if ls.1.abs() > 0.0 { ls.2 / ls.1 } else { 0.0 });
        v["final_stress"] = json!(ls.1);
        v["final_lateral_stress"] = json!(ls.2);
        v["final_strain"] = json!(ls.0);
        v["curve"] = json!(st.curve.iter().map(|p| [p.0, p.1]).collect::<Vec<_>>());
    }
    Ok(v)
}
