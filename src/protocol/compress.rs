//! `compress`: the confined-compression (oedometer) test. Bottom, left and right walls are fixed;
//! the top platen is first lowered onto the sample's highest point, then moves down at
//! `platen_velocity` until `until_strain`. Every `record_every` steps a row of
//! `stress_strain.csv` with every wall's force (`docs/theory.md` §8); at the end the constrained
//! modulus ([`super::modulus`]), K0, the state the stage started from, and warnings where the
//! test was not quasi-static.
//!
//! Wall stresses are compression-positive: `stress` = the top platen's vertical force / inner
//! width, `bottom_stress` = the bottom wall's, `left_stress`, `right_stress` = each side wall's
//! normal force / current sample height, `wall_shear` = the side walls' summed vertical
//! (tangential) force / inner width, the load they carry. In static balance
//! `stress + weight/width = bottom_stress + wall_shear`. `imbalance` = |Σ of the four walls'
//! forces on the sample + its weight| / max(|top force|, weight): 0 in static balance.

use super::relax::{extent, sample_top};
use super::stage::{EndedBy, Protocol, StepCx};
use crate::case::{Motion, Stage, StageKind};
use crate::error::Failure;
use crate::io::record::{num, Records};
use crate::io::summary::StageSummary;
use crate::solver::{Solver, StepSettings};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// The header of `stress_strain.csv` (the contract's five columns, then fdem's).
pub const HEADER: &str = "step,time,strain,stress,lateral_stress,bottom_stress,left_stress,right_stress,wall_shear,imbalance,contacts,wall_contacts,coordination\n";
/// The seating strain is the first strain at which the platen stress reaches this share of
/// its peak.
pub const SEATING_FRACTION: f64 = 0.01;
/// A compress stage warns when it starts with the walls out of balance by more than this share
/// of the walls' forces (`wall_imbalance`: packing locks in wall forces far above the weight) ...
pub const START_IMBALANCE_BOUND: f64 = 0.02;
/// ... or with an unbalanced-force ratio above this ...
pub const START_FORCE_RATIO_BOUND: f64 = 0.01;
/// ... or with a kinetic energy above this share of the stored (strain + contact) energy.
pub const START_KINETIC_BOUND: f64 = 0.01;
/// A compress stage warns when the median imbalance over its modulus window exceeds this (the
/// typical row is out of static balance: not quasi-static) ...
pub const WINDOW_IMBALANCE_BOUND: f64 = 0.05;
/// ... or when the largest does (a collapse; single stick-slip events of a granular packing
/// reach 0.1–0.2 in quasi-static tests).
pub const WINDOW_MAX_IMBALANCE_BOUND: f64 = 0.25;

/// The walls' motion in a compress stage: the top platen moves down, the others hold.
pub fn wall_motion(stage: &Stage, name: &str) -> Motion {
    match (&stage.kind, name) {
        (
            StageKind::Compress {
                platen_velocity, ..
            },
            "top",
        ) => Motion::Velocity([0.0, -platen_velocity]),
        _ => Motion::Fixed,
    }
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

/// One row of `stress_strain.csv` (stresses in Pa, compression positive).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Row {
    pub strain: f64,
    pub stress: f64,
    pub lateral: f64,
    pub bottom: f64,
    pub left: f64,
    pub right: f64,
    pub shear: f64,
    pub imbalance: f64,
}

/// The state of the sample when the stage began.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Start {
    /// Kinetic energy / (strain + contact energy).
    pub kinetic_ratio: f64,
    /// The unbalanced-force ratio ([`super::checks::force_ratio`]) and the walls' balance
    /// ([`super::relax::equilibrium`]).
    pub force_ratio: Option<f64>,
    pub wall_imbalance: Option<f64>,
}

/// The compress stage's own state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Compress {
    pub platen: Platen,
    /// Platen displacement since the stage began (m).
    pub travel: f64,
    /// The weight of the free bodies (N/m, a vector: the stage's gravity on the true masses).
    pub weight: [f64; 2],
    pub start: Start,
    /// Every row so far.
    pub rows: Vec<Row>,
}

/// Lowers the top platen onto the sample, measures the box, writes the header and first row.
pub fn begin(s: &mut Solver, stage: &Stage, records: &mut Records, step: u64) -> Compress {
    let idx = |n: &str| {
        s.model.body_index(n).unwrap_or_else(|| {
            unreachable!("validation requires a '{n}' wall for '{}'", stage.name)
        })
    };
    let (t, b, l, r) = (idx("top"), idx("bottom"), idx("left"), idx("right"));
    let drop = extent(s, t, 1).0 - sample_top(s);
    if drop > 0.0 && sample_top(s).is_finite() {
        s.translate_body(t, [0.0, -drop]);
    }
    let width = extent(s, r, 0).0 - extent(s, l, 0).1;
    let h0 = extent(s, t, 1).0 - extent(s, b, 1).1;
    let platen = Platen {
        top: t,
        bottom: b,
        left: l,
        right: r,
        width,
        h0,
    };
    records.stress = HEADER.into();
    // measured before the stage's modes are handed to a step: in the default ones
    let modes = crate::solver::Modes::DEFAULT;
    let stored = crate::solver::energy::strain(s, modes) + crate::solver::energy::contact(s, modes);
    let kinetic = crate::solver::energy::kinetic(s);
    let eq = super::relax::equilibrium(s, stage);
    let mut c = Compress {
        platen,
        travel: 0.0,
        weight: weight(s, stage),
        start: Start {
            kinetic_ratio: if stored > 0.0 { kinetic / stored } else { 0.0 },
            force_ratio: eq.force_ratio,
            wall_imbalance: eq.wall_imbalance,
        },
        rows: Vec::new(),
    };
    c.record(s, records, step);
    c
}

/// The weight of the free bodies under the stage's gravity: Σ m g over their nodes, with the
/// true masses (gravity is applied as g/κ to masses κ× the true ones).
pub(super) fn weight(s: &Solver, stage: &Stage) -> [f64; 2] {
    let m = s.free_mass() / stage.mass_scaling;
    [m * stage.gravity[0], m * stage.gravity[1]]
}

impl Compress {
    /// One row of stress_strain.csv: strain = platen travel / h0, the walls' stresses (see the
    /// module doc), lateral stress = mean side-wall normal force / current height.
    fn record(&mut self, s: &Solver, records: &mut Records, step: u64) {
        let p = self.platen;
        let f = s.body_forces();
        let h = p.h0 - self.travel;
        let walls = [p.top, p.bottom, p.left, p.right];
        // the walls' forces on the sample are minus the sample's forces on the walls
        let net = [0, 1].map(|k| self.weight[k] - walls.iter().map(|&w| f[w][k]).sum::<f64>());
        let scale = f[p.top][1].abs().max(self.weight[0].hypot(self.weight[1]));
        let row = Row {
            strain: self.travel / p.h0,
            stress: f[p.top][1] / p.width,
            lateral: 0.5 * (f[p.right][0] - f[p.left][0]) / h,
            bottom: -f[p.bottom][1] / p.width,
            left: -f[p.left][0] / h,
            right: f[p.right][0] / h,
            shear: -(f[p.left][1] + f[p.right][1]) / p.width,
            imbalance: if scale > 0.0 {
                net[0].hypot(net[1]) / scale
            } else {
                0.0
            },
        };
        let _ = writeln!(
            records.stress,
            "{step},{},{},{},{},{},{},{},{},{}{}",
            num(s.state.time),
            num(row.strain),
            num(row.stress),
            num(row.lateral),
            num(row.bottom),
            num(row.left),
            num(row.right),
            num(row.shear),
            num(row.imbalance),
            crate::io::record::contact_columns(s)
        );
        self.rows.push(row);
    }

    /// (strain, platen stress) of every row: the curve of the plot.
    pub fn curve(&self) -> Vec<(f64, f64)> {
        self.rows.iter().map(|r| (r.strain, r.stress)).collect()
    }

    fn velocity_and_until(stage: &Stage) -> (f64, f64) {
        match stage.kind {
            StageKind::Compress {
                platen_velocity,
                until_strain,
                ..
            } => (platen_velocity, until_strain),
            _ => unreachable!("a compress state belongs to a compress stage"),
        }
    }
}

impl Protocol for Compress {
    fn after_step(
        &mut self,
        s: &mut Solver,
        cx: &mut StepCx,
        set: &StepSettings,
    ) -> Option<EndedBy> {
        let (v, until) = Self::velocity_and_until(cx.stage);
        self.travel += v * set.dt;
        if cx.common.steps.is_multiple_of(cx.stage.record_every) {
            self.record(s, &mut cx.ctx.records, cx.ctx.global_step);
        }
        (self.travel / self.platen.h0 >= until).then_some("until_strain")
    }

    fn end(&mut self, s: &mut Solver, cx: &mut StepCx) {
        if !cx.common.steps.is_multiple_of(cx.stage.record_every) {
            self.record(s, &mut cx.ctx.records, cx.ctx.global_step);
        }
    }

    fn summarize(
        &self,
        _: &Solver,
        cx: &mut StepCx,
        out: &mut StageSummary,
    ) -> Result<(), Failure> {
        let StageKind::Compress {
            modulus_window: window,
            modulus_from: from,
            ..
        } = cx.stage.kind
        else {
            unreachable!("a compress state belongs to a compress stage")
        };
        out.compress = Some(super::compress_summary::summarize(
            self,
            &cx.stage.name,
            (window, from),
            cx.ctx.previous_ended_by.clone(),
        ));
        Ok(())
    }
}
