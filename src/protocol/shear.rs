//! `shear`: the direct shear test (`docs/theory.md` §10) in the shear box of bodies `lower`,
//! `upper` and `top`. The platen `top` is first brought onto the sample and servo-controlled to
//! `normal_stress` while both halves hold still, until its stress is within [`SERVO_TOLERANCE`]
//! of the target for [`SERVO_HOLD_STEPS`] steps in a row (consolidation). Then the lower half
//! moves along +x at `shear_velocity`, the upper half stays fixed and the platen keeps the
//! normal stress by servo (it moves only vertically: free to dilate, never dragged sideways),
//! until the lower half's displacement reaches `until_displacement`. Every `record_every` steps
//! of that shearing phase a row of `shear.csv`:
//!
//! * `shear_displacement` d: the lower half's travel since shearing began;
//! * `shear_stress` τ = −F_x / L: the lower half's horizontal reaction (the force the sample
//!   puts on it, along −x while it pushes along +x) over the current contact length of the
//!   shear plane L = W − d, with W the box's inner width (the platen's width);
//! * `normal_stress` σ_n = N / L: the platen's vertical reaction over the same length (the
//!   servo's target is rescaled every step so that it holds σ_n on L);
//! * `normal_displacement`: the platen's rise since shearing began (positive for dilation).

use super::consolidation::Consolidation;
use super::relax::{extent, sample_top};
use super::servo;
use super::stage::{EndedBy, Modes, Protocol, StepCx};
use crate::case::defaults::SERVO_MAX_VELOCITY;
use crate::case::{Motion, Stage, StageKind};
use crate::error::Failure;
use crate::io::record::{num, Records};
use crate::io::summary::StageSummary;
use crate::solver::{Solver, StepSettings};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// The header of `shear.csv` (defined with the records, which pick the file by it).
pub use crate::io::record::SHEAR_HEADER as HEADER;

/// The motion of a shear box body while consolidating: the platen `top` servo-controlled to
/// the normal stress, everything else fixed.
pub fn wall_motion(stage: &Stage, name: &str) -> Motion {
    if name == "top" {
        Motion::Servo {
            stress: keys(stage).0,
            max_velocity: SERVO_MAX_VELOCITY,
        }
    } else {
        Motion::Fixed
    }
}

/// (normal_stress, shear_velocity, until_displacement) of a shear stage.
fn keys(stage: &Stage) -> (f64, f64, f64) {
    match stage.kind {
        StageKind::Shear {
            normal_stress,
            shear_velocity,
            until_displacement,
        } => (normal_stress, shear_velocity, until_displacement),
        _ => unreachable!("a shear state belongs to a shear stage"),
    }
}

/// One row of `shear.csv` (see the module doc).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Row {
    pub displacement: f64,
    pub tau: f64,
    pub sigma: f64,
    pub dilation: f64,
    /// |σ_n − target| / target.
    pub servo_error: f64,
}

impl Row {
    /// τ/σ_n (`None` without normal stress).
    pub fn ratio(&self) -> Option<f64> {
        (self.sigma > 0.0).then(|| self.tau / self.sigma)
    }
}

/// The shear stage's own state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Shear {
    pub lower: usize,
    pub upper: usize,
    pub top: usize,
    /// The box's inner width W: the platen's width.
    pub width: f64,
    /// The consolidation (`held`, `consolidated` in the checkpoint).
    #[serde(flatten)]
    pub consolidation: Consolidation,
    /// The lower half's left edge and the platen's underside when shearing began.
    pub x0: f64,
    pub y0: f64,
    /// Every row so far.
    pub rows: Vec<Row>,
}

/// Brings the platen down onto the sample (never up) and starts `shear.csv`.
pub fn begin(s: &mut Solver, records: &mut Records) -> Shear {
    let idx = |n: &str| {
        s.model
            .body_index(n)
            .unwrap_or_else(|| unreachable!("validation requires a '{n}' body"))
    };
    let (lower, upper, top) = (idx("lower"), idx("upper"), idx("top"));
    let y_hi = sample_top(s);
    if y_hi.is_finite() {
        let d = (y_hi - extent(s, top, 1).0).min(0.0);
        if d != 0.0 {
            s.translate_body(top, [0.0, d]);
        }
    }
    let (x_lo, x_hi) = extent(s, top, 0);
    records.stress = HEADER.into();
    Shear {
        lower,
        upper,
        top,
        width: x_hi - x_lo,
        consolidation: Consolidation::default(),
        x0: 0.0,
        y0: 0.0,
        rows: Vec::new(),
    }
}

impl Shear {
    /// The lower half's travel since shearing began (0 while consolidating).
    fn displacement(&self, s: &Solver) -> f64 {
        if self.consolidation.done() {
            extent(s, self.lower, 0).0 - self.x0
        } else {
            0.0
        }
    }

    /// The current contact length of the shear plane, W − d.
    fn length(&self, s: &Solver) -> f64 {
        self.width - self.displacement(s)
    }

    /// The platen's normal stress N / L from the forces of the last step.
    fn sigma(&self, s: &Solver, forces: &[[f64; 2]]) -> f64 {
        forces[self.top][1] / self.length(s)
    }

    /// Ends the consolidation: the lower half moves at `shear_velocity`, the upper half and
    /// the platen's servo stay.
    fn start_shearing(&mut self, s: &mut Solver, cx: &mut StepCx) {
        let (_, velocity, _) = keys(cx.stage);
        let (lower, upper) = (self.lower, self.upper);
        self.consolidation
            .hand_over(s, cx, lower, [velocity, 0.0], upper);
        self.x0 = extent(s, self.lower, 0).0;
        self.y0 = extent(s, self.top, 1).0;
    }

    fn record(&mut self, s: &Solver, cx: &mut StepCx) {
        let (target, _, _) = keys(cx.stage);
        let f = s.body_forces();
        let len = self.length(s);
        let row = Row {
            displacement: self.displacement(s),
            tau: -f[self.lower][0] / len,
            sigma: self.sigma(s, &f),
            dilation: extent(s, self.top, 1).0 - self.y0,
            servo_error: (self.sigma(s, &f) - target).abs() / target,
        };
        let _ = writeln!(
            cx.ctx.records.stress,
            "{},{},{},{},{},{}{}",
            cx.ctx.global_step,
            num(s.state.time),
            num(row.displacement),
            num(row.tau),
            num(row.sigma),
            num(row.dilation),
            crate::io::record::contact_columns(s)
        );
        self.rows.push(row);
    }
}

impl Protocol for Shear {
    fn modes(&self, stage: &Stage) -> Modes {
        Modes {
            surface_potential: false,
            friction: stage.friction,
            joint_breakage: true,
        }
    }

    /// Rescales the platen's servo target so that it holds σ_n on the current length of the
    /// shear plane: the servo holds N / span, so its target is σ_n L / span.
    fn before_step(
        &mut self,
        s: &mut Solver,
        cx: &mut StepCx,
        _set: &mut StepSettings,
    ) -> Result<(), Failure> {
        let (target, _, _) = keys(cx.stage);
        let len = self.length(s);
        if let Some(w) = cx.common.servo.iter().find(|w| w.body == self.top) {
            let span = servo::span(s, w);
            if let Motion::Servo { stress, .. } = &mut s.state.motion[self.top] {
                *stress = target * len / span;
            }
        }
        Ok(())
    }

    fn after_step(
        &mut self,
        s: &mut Solver,
        cx: &mut StepCx,
        _set: &StepSettings,
    ) -> Option<EndedBy> {
        let (target, _, until) = keys(cx.stage);
        if !self.consolidation.done() {
            let err = (self.sigma(s, &s.body_forces()) - target).abs() / target;
            if self.consolidation.hold(err) {
                self.start_shearing(s, cx);
                self.record(s, cx);
            }
            return None;
        }
        if self
            .consolidation
            .records_at(cx.common.steps, cx.stage.record_every)
        {
            self.record(s, cx);
        }
        (self.displacement(s) >= until).then_some("until_displacement")
    }

    fn end(&mut self, s: &mut Solver, cx: &mut StepCx) {
        if self
            .consolidation
            .owes_last_row(cx.common.steps, cx.stage.record_every)
        {
            self.record(s, cx);
        }
    }

    fn summarize(
        &self,
        _: &Solver,
        cx: &mut StepCx,
        out: &mut StageSummary,
    ) -> Result<(), Failure> {
        out.shear = Some(super::shear_summary::summarize(self, keys(cx.stage).0));
        Ok(())
    }
}
