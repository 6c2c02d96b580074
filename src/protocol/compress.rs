//! `compress`: the confined-compression (oedometer) test. Bottom, left and right walls are fixed;
//! the top platen is first lowered onto the sample's highest point, then moves down at
//! `platen_velocity` until `until_strain`. Every `record_every` steps a row of
//! `stress_strain.csv`; at the end the constrained modulus ([`super::modulus`]) and K0.

use super::modulus;
use super::relax::{extent, sample_top};
use super::stage::{EndedBy, Modes, Protocol, StepCx};
use crate::case::{Motion, Stage, StageKind};
use crate::error::Failure;
use crate::io::record::{num, Records};
use crate::io::summary::{CompressSummary, StageSummary};
use crate::solver::{Solver, StepSettings};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// The header of `stress_strain.csv`.
pub const HEADER: &str = "step,time,strain,stress,lateral_stress\n";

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

/// The compress stage's own state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Compress {
    pub platen: Platen,
    /// Platen displacement since the stage began (m).
    pub travel: f64,
    /// (strain, stress, lateral stress) of the last row.
    pub last_stress: (f64, f64, f64),
    /// (strain, stress) of every row.
    pub curve: Vec<(f64, f64)>,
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
    let mut c = Compress {
        platen,
        travel: 0.0,
        last_stress: (0.0, 0.0, 0.0),
        curve: Vec::new(),
    };
    c.record(s, records, step);
    c
}

impl Compress {
    /// One row of stress_strain.csv: strain = platen travel / h0, stress = vertical force on the
    /// platen / width, lateral stress = mean side-wall normal force / current height.
    fn record(&mut self, s: &Solver, records: &mut Records, step: u64) {
        let p = self.platen;
        let f = s.body_forces();
        let strain = self.travel / p.h0;
        let stress = f[p.top][1] / p.width;
        let lateral = 0.5 * (f[p.right][0] - f[p.left][0]) / (p.h0 - self.travel);
        let _ = writeln!(
            records.stress,
            "{step},{},{},{},{}",
            num(s.time),
            num(strain),
            num(stress),
            num(lateral)
        );
        self.curve.push((strain, stress));
        self.last_stress = (strain, stress, lateral);
    }

    fn velocity_and_until(stage: &Stage) -> (f64, f64) {
        match stage.kind {
            StageKind::Compress {
                platen_velocity,
                until_strain,
            } => (platen_velocity, until_strain),
            _ => unreachable!("a compress state belongs to a compress stage"),
        }
    }
}

impl Protocol for Compress {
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

    fn summarize(&self, _: &Solver, _: &mut StepCx, out: &mut StageSummary) -> Result<(), Failure> {
        let fit = modulus::fit(&self.curve);
        let ls = self.last_stress;
        out.compress = Some(CompressSummary {
            constrained_modulus: fit.as_ref().map(|f| f.modulus),
            modulus_strain_range: fit.as_ref().map(|f| [f.strain_lo, f.strain_hi]),
            k0: if ls.1.abs() > 0.0 { ls.2 / ls.1 } else { 0.0 },
            final_stress: ls.1,
            final_lateral_stress: ls.2,
            final_strain: ls.0,
        });
        Ok(())
    }
}
