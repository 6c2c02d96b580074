//! `biaxial`: the plane-strain biaxial test (`docs/theory.md` §9) in the box of walls `bottom`,
//! `left`, `right`, `top`. The walls are first brought onto the sample, then all four are
//! servo-controlled to `confining_stress` until every wall's stress is within
//! [`SERVO_TOLERANCE`] of it for [`SERVO_HOLD_STEPS`] steps in a row (consolidation). Then the
//! top platen moves down at `platen_velocity`, the bottom wall holds still and the side walls
//! keep `confining_stress` by servo, until the axial strain reaches `until_strain`. Every
//! `record_every` steps of that shearing phase a row of `biaxial.csv`:
//!
//! * `axial_strain` = (h0 − h)/h0 and `volumetric_strain` = 1 − h w/(h0 w0), with h the inner
//!   height (top − bottom) and w the inner width (right − left) of the box, h0 and w0 at the end
//!   of consolidation (compression positive);
//! * `sigma1` = the top platen's force / w, `sigma3` = the side walls' mean normal force / h
//!   (Pa, compression positive), q = σ1 − σ3, p = (σ1 + σ3)/2;
//! * `left_x`, `right_x`: the side walls' inner faces; `servo_error` = the larger side wall's
//!   |σ − σ3|/σ3.

use super::consolidation::Consolidation;
use super::relax::{extent, sample_top};
use super::stage::{EndedBy, Modes, Protocol, StepCx};
use super::{biaxial_summary, servo};
use crate::case::defaults::SERVO_MAX_VELOCITY;
use crate::case::{Motion, Stage, StageKind};
use crate::error::Failure;
use crate::io::record::{num, Records};
use crate::io::summary::StageSummary;
use crate::solver::{Solver, StepSettings};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// The header of `biaxial.csv` (defined with the records, which pick the file by it).
pub use crate::io::record::BIAXIAL_HEADER as HEADER;

/// The walls' motion while consolidating: all four servo-controlled to the confining stress.
pub fn wall_motion(stage: &Stage) -> Motion {
    Motion::Servo {
        stress: confining(stage),
        max_velocity: SERVO_MAX_VELOCITY,
    }
}

fn confining(stage: &Stage) -> f64 {
    match stage.kind {
        StageKind::Biaxial {
            confining_stress, ..
        } => confining_stress,
        _ => unreachable!("a biaxial state belongs to a biaxial stage"),
    }
}

/// The four walls, by body index.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Box4 {
    pub top: usize,
    pub bottom: usize,
    pub left: usize,
    pub right: usize,
}

impl Box4 {
    /// Inner (width, height) of the box.
    fn size(&self, s: &Solver) -> (f64, f64) {
        (
            extent(s, self.right, 0).0 - extent(s, self.left, 0).1,
            extent(s, self.top, 1).0 - extent(s, self.bottom, 1).1,
        )
    }
}

/// One row of `biaxial.csv` (see the module doc).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Row {
    pub axial: f64,
    pub volumetric: f64,
    /// Lateral strain (w0 − w)/w0, compression positive.
    pub lateral: f64,
    pub sigma1: f64,
    pub sigma3: f64,
    pub servo_error: f64,
}

impl Row {
    pub fn q(&self) -> f64 {
        self.sigma1 - self.sigma3
    }
    pub fn p(&self) -> f64 {
        0.5 * (self.sigma1 + self.sigma3)
    }
}

/// The biaxial stage's own state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Biaxial {
    pub walls: Box4,
    /// The consolidation (`held`, `consolidated` in the checkpoint).
    #[serde(flatten)]
    pub consolidation: Consolidation,
    /// Inner width and height at the end of consolidation.
    pub w0: f64,
    pub h0: f64,
    /// Every row so far.
    pub rows: Vec<Row>,
}

/// Brings the walls onto the sample (each moved inward to the free bodies' extent, never out).
pub fn begin(s: &mut Solver, records: &mut Records) -> Biaxial {
    let idx = |n: &str| {
        s.model
            .body_index(n)
            .unwrap_or_else(|| unreachable!("validation requires a '{n}' wall"))
    };
    let walls = Box4 {
        top: idx("top"),
        bottom: idx("bottom"),
        left: idx("left"),
        right: idx("right"),
    };
    let lo = |axis: usize| {
        s.derived
            .free_nodes
            .iter()
            .map(|&n| s.model.x[n as usize][axis])
            .fold(f64::INFINITY, f64::min)
    };
    let (x_lo, y_lo) = (lo(0), lo(1));
    let x_hi = s
        .derived
        .free_nodes
        .iter()
        .map(|&n| s.model.x[n as usize][0])
        .fold(f64::NEG_INFINITY, f64::max);
    let y_hi = sample_top(s);
    if x_lo.is_finite() && y_hi.is_finite() {
        let moves = [
            (
                walls.top,
                [0.0, (y_hi - extent(s, walls.top, 1).0).min(0.0)],
            ),
            (
                walls.bottom,
                [0.0, (y_lo - extent(s, walls.bottom, 1).1).max(0.0)],
            ),
            (
                walls.left,
                [(x_lo - extent(s, walls.left, 0).1).max(0.0), 0.0],
            ),
            (
                walls.right,
                [(x_hi - extent(s, walls.right, 0).0).min(0.0), 0.0],
            ),
        ];
        for (b, d) in moves {
            if d != [0.0, 0.0] {
                s.translate_body(b, d);
            }
        }
    }
    records.stress = HEADER.into();
    Biaxial {
        walls,
        consolidation: Consolidation::default(),
        w0: 0.0,
        h0: 0.0,
        rows: Vec::new(),
    }
}

impl Biaxial {
    /// The largest |σ − σ_c|/σ_c of the walls still servo-controlled.
    fn servo_error(&self, s: &Solver, walls: &[servo::Wall], target: f64) -> f64 {
        let f = s.body_forces();
        walls
            .iter()
            .map(|w| (servo::stress(s, w, &f) - target).abs() / target)
            .fold(0.0, f64::max)
    }

    /// Ends the consolidation: the top platen moves at `platen_velocity`, the bottom wall
    /// stops, the side walls keep their servo.
    fn start_shearing(&mut self, s: &mut Solver, cx: &mut StepCx) {
        let StageKind::Biaxial {
            platen_velocity, ..
        } = cx.stage.kind
        else {
            unreachable!("a biaxial state belongs to a biaxial stage")
        };
        let (top, bottom) = (self.walls.top, self.walls.bottom);
        self.consolidation
            .hand_over(s, cx, top, [0.0, -platen_velocity], bottom);
        let (w, h) = self.walls.size(s);
        (self.w0, self.h0) = (w, h);
    }

    fn record(&mut self, s: &Solver, cx: &mut StepCx) {
        let target = confining(cx.stage);
        let f = s.body_forces();
        let b = self.walls;
        let (w, h) = b.size(s);
        let left = -f[b.left][0] / h;
        let right = f[b.right][0] / h;
        let row = Row {
            axial: (self.h0 - h) / self.h0,
            volumetric: 1.0 - h * w / (self.h0 * self.w0),
            lateral: (self.w0 - w) / self.w0,
            sigma1: f[b.top][1] / w,
            sigma3: 0.5 * (left + right),
            servo_error: (left - target).abs().max((right - target).abs()) / target,
        };
        let _ = writeln!(
            cx.ctx.records.stress,
            "{},{},{},{},{},{},{},{},{},{},{}{}",
            cx.ctx.global_step,
            num(s.state.time),
            num(row.axial),
            num(row.volumetric),
            num(row.sigma1),
            num(row.sigma3),
            num(row.q()),
            num(row.p()),
            num(extent(s, b.left, 0).1),
            num(extent(s, b.right, 0).0),
            num(row.servo_error),
            crate::io::record::contact_columns(s)
        );
        self.rows.push(row);
    }
}

impl Protocol for Biaxial {
    fn modes(&self, stage: &Stage) -> Modes {
        Modes {
            surface_potential: false,
            friction: stage.friction,
            joint_breakage: true,
        }
    }

    fn after_step(
        &mut self,
        s: &mut Solver,
        cx: &mut StepCx,
        _set: &StepSettings,
    ) -> Option<EndedBy> {
        let StageKind::Biaxial { until_strain, .. } = cx.stage.kind else {
            unreachable!("a biaxial state belongs to a biaxial stage")
        };
        if !self.consolidation.done() {
            let err = self.servo_error(s, &cx.common.servo, confining(cx.stage));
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
        let (_, h) = self.walls.size(s);
        ((self.h0 - h) / self.h0 >= until_strain).then_some("until_strain")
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
        out.biaxial = Some(biaxial_summary::summarize(self, confining(cx.stage)));
        Ok(())
    }
}
