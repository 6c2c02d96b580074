//! `relax`: the top platen is lifted clear of the sample; by default under kinetic damping (all
//! velocities zeroed whenever the kinetic energy passes a peak, so that particles thrown up by
//! the released stresses stop instead of flying for tens of ms; `docs/theory.md` §5.4). The
//! stage ends when the peak kinetic energy of a reset-to-reset cycle (without kinetic damping:
//! the largest of a [`RELAX_WINDOW`]-step window) falls below `until_kinetic_ratio` × the
//! stage's peak, and, with `until_force_ratio` (default 0.01), the unbalanced-force ratio below
//! it with the walls in balance with the weight to [`START_IMBALANCE_BOUND`] (`docs/theory.md`
//! §8).
//!
//! With `seating_stress` the platen is not lifted: it is lowered onto the sample's highest point
//! and driven by servo (`Motion::Servo`, `docs/theory.md` §9) towards that stress while the
//! sample relaxes, so that the upper part relaxes against a seated platen instead of unloading
//! to its own weight; the force criterion then also needs the platen's stress within
//! [`SEATING_TOLERANCE`] of the target (the stress it ends at is in the summary's `servo`
//! entry; `docs/validation/equilibrium.md`).

use super::checks;
use super::compress::START_IMBALANCE_BOUND;
use super::stage::{EndedBy, Modes, Protocol, StepCx};
use crate::case::WALLS;
use crate::case::{Stage, StageKind};
use crate::error::Failure;
use crate::io::summary::{RelaxSummary, StageSummary, WallStresses};
use crate::scene::BodyKind;
use crate::solver::{Solver, StepSettings};
use serde::{Deserialize, Serialize};

/// Steps between two looks at the kinetic energy without kinetic damping (the stop criterion
/// compares the largest kinetic energy of each such window with the stage's peak).
const RELAX_WINDOW: u64 = 100;
/// Steps between two debug lines with the unbalanced-force ratio (`fdem -vv`).
const FORCE_LOG_EVERY: u64 = 5000;
/// With `seating_stress` σ_s, the force criterion also needs the seated platen's stress within
/// this share of σ_s.
pub const SEATING_TOLERANCE: f64 = 0.05;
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

/// Lifts the top platen (if there is one) clear of the sample by 5 % of its thickness; with a
/// `seating_stress`, lowers it onto the sample's highest point instead (the servo then holds it).
pub fn begin(s: &mut Solver, seating_stress: Option<f64>) -> Relax {
    if let Some(t) = s.model.body_index("top") {
        let (lo, hi) = extent(s, t, 1);
        let top = sample_top(s);
        let shift = if seating_stress.is_some() {
            if top.is_finite() {
                top - lo
            } else {
                0.0
            }
        } else {
            (top - lo).max(0.0) + 0.05 * (hi - lo).max(1e-3)
        };
        s.translate_body(t, [0.0, shift]);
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
            seating_stress,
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
        if log::log_enabled!(log::Level::Debug) && c.steps.is_multiple_of(FORCE_LOG_EVERY) {
            let r = checks::force_ratio(s, set.gravity);
            log::debug!("relax: step {}, unbalanced-force ratio {r:?}", c.steps);
        }
        // the force criterion: R below the tolerance, the walls in balance with the weight to
        // the bound a compress stage checks at its start, and a seated platen at its target
        let stage = cx.stage;
        let forces_done = || {
            until_force_ratio.is_none_or(|tol| {
                let eq = equilibrium(s, stage);
                eq.force_ratio.is_some_and(|r| r < tol)
                    && eq.wall_imbalance.is_none_or(|w| w <= START_IMBALANCE_BOUND)
                    && seating_stress.is_none_or(|target| {
                        eq.walls.is_some_and(|w| {
                            (w.top_stress - target).abs() <= SEATING_TOLERANCE * target
                        })
                    })
            })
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
/// ratio, the walls' forces against the weight (`docs/theory.md` §8), and with the four
/// container walls their stresses (compression positive, as in `stress_strain.csv`: top and
/// bottom over the inner width, the side walls' mean over the inner height).
pub fn equilibrium(s: &Solver, stage: &Stage) -> RelaxSummary {
    let k = stage.mass_scaling;
    let gravity = [stage.gravity[0] / k, stage.gravity[1] / k];
    let weight = super::compress::weight(s, stage);
    let f = s.body_forces();
    let (mut net, mut scale) = (weight, weight[0].hypot(weight[1]));
    let mut walls = 0.0;
    for (i, b) in s.model.bodies.iter().enumerate() {
        // the supports: the container walls, and any body the stage fixes or moves (a floor)
        if matches!(b.kind, BodyKind::Wall) || s.derived.kinematic[i] {
            net[0] -= f[i][0];
            net[1] -= f[i][1];
            walls += f[i][0].hypot(f[i][1]);
        }
    }
    scale = scale.max(walls);
    RelaxSummary {
        force_ratio: checks::force_ratio(s, gravity),
        wall_imbalance: (scale > 0.0).then(|| net[0].hypot(net[1]) / scale),
        walls: wall_stresses(s, &f),
    }
}

/// The four container walls' stresses from the body forces `f` (`None` without all four).
fn wall_stresses(s: &Solver, f: &[[f64; 2]]) -> Option<WallStresses> {
    let idx: Vec<Option<usize>> = WALLS.iter().map(|n| s.model.body_index(n)).collect();
    let [Some(bottom), Some(left), Some(right), Some(top)] = idx[..] else {
        return None;
    };
    let width = extent(s, right, 0).0 - extent(s, left, 0).1;
    let height = extent(s, top, 1).0 - extent(s, bottom, 1).1;
    (width > 0.0 && height > 0.0).then(|| WallStresses {
        top_stress: f[top][1] / width,
        bottom_stress: -f[bottom][1] / width,
        lateral_stress: 0.5 * (f[right][0] - f[left][0]) / height,
    })
}
