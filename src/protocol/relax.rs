//! `relax`: the top platen is lifted clear of the sample; by default under kinetic damping (all
//! velocities zeroed whenever the kinetic energy passes a peak, so that particles thrown up by
//! the released stresses stop instead of flying for tens of ms; `docs/theory.md` §5.4). The
//! stage ends when the peak kinetic energy of a reset-to-reset cycle (without kinetic damping:
//! the largest of a [`RELAX_WINDOW`]-step window) falls below `until_kinetic_ratio` × the
//! stage's peak.

use super::checks;
use super::stage::{EndedBy, Modes, Protocol, StepCx};
use crate::case::{Stage, StageKind};
use crate::error::Failure;
use crate::io::summary::{RelaxSummary, StageSummary};
use crate::scene::BodyKind;
use crate::solver::{Solver, StepSettings};
use serde::{Deserialize, Serialize};

/// Steps between two looks at the kinetic energy without kinetic damping (the stop criterion
/// compares the largest kinetic energy of each such window with the stage's peak).
const RELAX_WINDOW: u64 = 100;
/// The criterion is not looked at before this many steps.
const MIN_STEPS: u64 = 1000;

/// The relax stage's own state (everything it needs is in the common kinetic-energy record).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Relax;

/// The lowest and highest coordinate of a body's nodes along `axis`.
pub fn extent(s: &Solver, body: usize, axis: usize) -> (f64, f64) {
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
pub fn sample_top(s: &Solver) -> f64 {
    s.derived
        .free_nodes
        .iter()
        .map(|&n| s.model.x[n as usize][1])
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Lifts the top platen (if there is one) clear of the sample by 5 % of its thickness.
pub fn begin(s: &mut Solver) -> Relax {
    if let Some(t) = s.model.body_index("top") {
        let (lo, hi) = extent(s, t, 1);
        let gap = 0.05 * (hi - lo).max(1e-3);
        let lift = (sample_top(s) - lo).max(0.0) + gap;
        s.translate_body(t, [0.0, lift]);
    }
    Relax
}

impl Protocol for Relax {
    fn modes(&self, stage: &Stage) -> Modes {
        Modes {
            surface_potential: false,
            friction: stage.friction,
            joint_breakage: false,
        }
    }

    fn tracks_kinetic_energy(&self) -> bool {
        true
    }

    fn after_step(
        &mut self,
        s: &mut Solver,
        cx: &mut StepCx,
        set: &StepSettings,
    ) -> Option<EndedBy> {
        let StageKind::Relax {
            until_kinetic_ratio,
            until_force_ratio,
        } = cx.stage.kind
        else {
            unreachable!("a relax state belongs to a relax stage")
        };
        let c = &mut *cx.common;
        // under kinetic damping, the peak of each reset-to-reset cycle (the energy is zero right
        // after a reset, so a sample of it says nothing); otherwise the largest kinetic energy of
        // each RELAX_WINDOW steps
        let probe = if cx.stage.kinetic_damping {
            c.cycle_peak.take()
        } else if c.steps.is_multiple_of(RELAX_WINDOW) {
            Some(std::mem::take(&mut c.window_ke))
        } else {
            None
        };
        let kinetic_done = probe.is_some_and(|e| {
            c.steps >= MIN_STEPS && c.peak_ke > 0.0 && e < until_kinetic_ratio * c.peak_ke
        });
        let forces_done = || {
            until_force_ratio
                .is_none_or(|tol| checks::force_ratio(s, set.gravity).is_some_and(|r| r < tol))
        };
        (kinetic_done && forces_done()).then_some("criterion")
    }

    fn summarize(
        &self,
        s: &Solver,
        cx: &mut StepCx,
        out: &mut StageSummary,
    ) -> Result<(), Failure> {
        out.relax = Some(equilibrium(s, cx.stage));
        Ok(())
    }
}

/// How close to equilibrium the sample is at the end of a relax stage: the unbalanced-force
/// ratio, and the walls' forces against the weight (`docs/theory.md` §8).
pub fn equilibrium(s: &Solver, stage: &Stage) -> RelaxSummary {
    let k = stage.mass_scaling;
    let gravity = [stage.gravity[0] / k, stage.gravity[1] / k];
    let weight = super::compress::weight(s, stage);
    let f = s.body_forces();
    let (mut net, mut scale) = (weight, weight[0].hypot(weight[1]));
    let mut walls = 0.0;
    for (i, b) in s.model.bodies.iter().enumerate() {
        if matches!(b.kind, BodyKind::Wall) {
            net[0] -= f[i][0];
            net[1] -= f[i][1];
            walls += f[i][0].hypot(f[i][1]);
        }
    }
    scale = scale.max(walls);
    RelaxSummary {
        force_ratio: checks::force_ratio(s, gravity),
        wall_imbalance: (scale > 0.0).then(|| net[0].hypot(net[1]) / scale),
    }
}
