//! `settle`: the walls hold; the particles grow from their shrunken size to the inflated one
//! (`docs/theory.md` §7.4, eq. 21) over `inflation_steps` steps (reference and current geometry
//! scaled together, so growth itself strains nothing; growth pauses while an overlap is deeper
//! than [`GROWTH_PAUSE_DEPTH`] of its triangles' altitude), velocities are reset every
//! `velocity_reset_every` steps, and the stage ends when the deepest overlap relative to its
//! particle's diameter is below `until_max_overlap`.

use super::checks;
use super::stage::{Common, EndedBy, Modes, Protocol, StepCx};
use crate::case::{Case, Stage, StageKind};
use crate::error::Failure;
use crate::io::summary::{SettleSummary, StageSummary};
use crate::solver::{timestep, Solver, StepSettings};
use serde::{Deserialize, Serialize};

/// Growth also pauses while an overlap is deeper than this share of the smaller triangle's
/// altitude (the contact force must stay on the rising side of the potential).
pub const GROWTH_PAUSE_DEPTH: f64 = 0.1;
/// Local damping once the particles have their full size (the light damping of the growth lets
/// them rearrange; what is left is to push the last overlaps apart and come to rest).
pub const POST_GROWTH_DAMPING: f64 = 0.7;
/// Steps between two looks at the overlap during growth.
const GROWTH_CHECK_EVERY: u64 = 10;
/// The time step of the growing particles is re-evaluated each time their scale has grown by
/// this factor (it is the critical step of the geometry at the start of each such interval, and
/// the limits only grow with the size).
const GROWTH_DT_INTERVAL: f64 = 1.02;
/// Steps between two looks at the stop criterion once grown.
const CRITERION_EVERY: u64 = 100;

/// The settle stage's own state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Settle {
    /// Current particle scale and per-step growth factor, while growing.
    pub growth: Option<(f64, f64)>,
    pub paused: bool,
}

/// The step while the particles grow, from the critical step of the current (scaled) geometry.
/// It does not simply scale with the size: an element's $\omega$ falls as $1/s$ but its viscous
/// rate $c$ as $1/s^2$ ([`crate::fem::timestep::element_limit`], `docs/theory.md` §5.2), so the limit of a
/// heavily damped triangle falls as $s^2$ (at a fifth of the size, 25× shorter instead of 5×).
fn growth_dt(case: &Case, s: &Solver, stage: &Stage, full: f64) -> f64 {
    let crit = timestep::critical(s).min();
    if crit.is_finite() {
        full.min(super::stage::safety(case, stage) * crit)
    } else {
        full
    }
}

/// Which [`GROWTH_DT_INTERVAL`] the particle scale is in.
fn growth_interval(scale: f64) -> i64 {
    (scale.ln() / GROWTH_DT_INTERVAL.ln()).floor() as i64
}

/// Shrinks the particles to their generated size when the stage grows them.
pub fn begin(s: &mut Solver, case: &Case, stage: &Stage, common: &mut Common) -> Settle {
    let mut growth = None;
    if let Some(n) = stage.inflation_steps.filter(|&n| n > 0) {
        if let Some(lambda) = s.state.inflation.as_ref().map(|i| i.lambda) {
            let s0 = 1.0 / lambda;
            s.scale_particles(s0);
            growth = Some((s0, lambda.powf(1.0 / n as f64)));
            common.step_dt = growth_dt(case, s, stage, common.dt);
        }
    }
    Settle {
        growth,
        paused: false,
    }
}

impl Protocol for Settle {
    fn modes(&self, stage: &Stage) -> Modes {
        // packing uses the surface-aware potential (its deep overlaps find no valleys), and
        // joints hold: inflating the shrunken sample is a procedure, not a load
        Modes {
            surface_potential: true,
            friction: stage.friction,
            joint_breakage: false,
        }
    }

    fn prepare(&self, s: &Solver, stage: &Stage, set: &mut StepSettings) {
        let grows = stage.inflation_steps.is_some_and(|n| n > 0) && s.state.inflation.is_some();
        if grows && self.growth.is_none() {
            set.local_damping = set.local_damping.max(POST_GROWTH_DAMPING); // resumed after growth
        }
    }

    fn before_step(
        &mut self,
        s: &mut Solver,
        cx: &mut StepCx,
        set: &mut StepSettings,
    ) -> Result<(), Failure> {
        let steps = cx.common.steps;
        if self.growth.is_some() && steps.is_multiple_of(GROWTH_CHECK_EVERY) {
            self.paused = checks::max_depth_ratio(s) > GROWTH_PAUSE_DEPTH;
            if log::log_enabled!(log::Level::Debug) && steps.is_multiple_of(5000) {
                let (ratio, w) = checks::deepest_pair(s);
                log::debug!(
                    "settle step {steps}: scale {:?}, deepest overlap ratio {ratio:.3} at {:?}",
                    self.growth.map(|g| g.0),
                    w.map(|(a, b)| (checks::where_tri(s, a), checks::where_tri(s, b)))
                );
            }
        }
        if let (Some((scale, k)), false) = (self.growth, self.paused) {
            let next = (scale * k).min(1.0);
            s.scale_particles(next / scale);
            if growth_interval(next) != growth_interval(scale) {
                set.dt = growth_dt(cx.ctx.case, s, cx.stage, cx.common.dt);
            }
            self.growth = if next >= 1.0 { None } else { Some((next, k)) };
            if self.growth.is_none() {
                // full size: displacements count from here; from rest, the packing is damped
                // with POST_GROWTH_DAMPING while the last overlaps are pushed apart
                s.model.x_ref = s.model.x.clone();
                s.reset_velocities();
                set.local_damping = set.local_damping.max(POST_GROWTH_DAMPING);
                set.dt = cx.common.dt;
                cx.common.e_ref = checks::total_energy(s, set.modes);
            }
        }
        Ok(())
    }

    fn after_step(&mut self, s: &mut Solver, cx: &mut StepCx, _: &StepSettings) -> Option<EndedBy> {
        let StageKind::Settle { until_max_overlap } = cx.stage.kind else {
            unreachable!("a settle state belongs to a settle stage")
        };
        let done = self.growth.is_none()
            && cx.common.steps.is_multiple_of(CRITERION_EVERY)
            && checks::max_relative_overlap(s) < until_max_overlap;
        done.then_some("criterion")
    }

    fn end(&mut self, s: &mut Solver, _: &mut StepCx) {
        s.reset_velocities(); // the next stage starts from rest, as after the paper's resets
    }

    fn summarize(
        &self,
        s: &Solver,
        cx: &mut StepCx,
        out: &mut StageSummary,
    ) -> Result<(), Failure> {
        let case = cx.ctx.case;
        if let Some((scale, _)) = self.growth {
            let porosity = case.sample.as_ref().map_or(f64::NAN, |sp| sp.porosity);
            let reached = 1.0 - (1.0 - porosity) * scale * scale;
            // as many decimals as tell the figures from their targets (99.96 %, not 100.0 %)
            let (dp, dn) = (
                decimals_apart(100.0 * scale, 100.0, 1),
                decimals_apart(reached, porosity, 3),
            );
            let msg = format!(
                "the particles reached only {:.dp$} % of their inflated size in max_steps = {} steps, a porosity of {reached:.dn$} instead of {porosity:.dn$} (growth pauses while overlaps are deeper than {GROWTH_PAUSE_DEPTH} of the element altitude); raise max_steps, or ask for a larger porosity if the packing has jammed",
                100.0 * scale,
                cx.stage.max_steps,
            );
            return Err(checks::located(s, cx.stage, msg, "whole sample".into()).into());
        }
        out.settle = Some(SettleSummary {
            max_relative_overlap: checks::max_relative_overlap(s),
            overlap_area_fraction: checks::overlap_area_fraction(s),
            porosity_settled: case
                .sample
                .as_ref()
                .map(|sp| checks::porosity(s, sp.width * sp.height)),
        });
        Ok(())
    }
}

/// The decimals that print `a` and `b` apart: one more than the place of their first
/// difference (99.963 against 100: 3; 0.20029 against 0.2: 5), at least `min`, at most 12.
fn decimals_apart(a: f64, b: f64, min: usize) -> usize {
    let d = (a - b).abs();
    if !(d.is_finite() && d > 0.0) {
        return min;
    }
    ((-d.log10()).ceil().max(0.0) as usize + 1).clamp(min, 12)
}

#[cfg(test)]
mod tests {
    #[test]
    fn figures_short_of_their_target_are_printed_apart_from_it() {
        let show = |a: f64, b: f64, min: usize| {
            let d = super::decimals_apart(a, b, min);
            (format!("{a:.d$}"), format!("{b:.d$}"))
        };
        let (a, b) = show(99.963, 100.0, 1);
        assert!(a != b && a.starts_with("99.96"), "{a} {b}");
        let (a, b) = show(0.20029, 0.2, 3);
        assert!(a != b, "{a} {b}");
        assert_eq!(show(61.6, 100.0, 1).0, "61.6");
        assert_eq!(super::decimals_apart(0.5, 0.5, 3), 3);
    }
}
