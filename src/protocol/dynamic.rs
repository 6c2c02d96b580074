//! `dynamic`: the bodies' own motions with the stage's overrides, for `duration` or `max_steps`.

use super::stage::{EndedBy, Protocol, StepCx};
use crate::case::StageKind;
use crate::error::Failure;
use crate::io::summary::StageSummary;
use crate::solver::{Solver, StepSettings};
use serde::{Deserialize, Serialize};

/// The dynamic stage has no state of its own.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Dynamic;

impl Protocol for Dynamic {
    fn after_step(
        &mut self,
        s: &mut Solver,
        cx: &mut StepCx,
        set: &StepSettings,
    ) -> Option<EndedBy> {
        match cx.stage.kind {
            StageKind::Dynamic { duration: Some(d) } => {
                (s.state.time - cx.common.start_time >= d - 0.5 * set.dt).then_some("duration")
            }
            _ => None,
        }
    }

    fn summarize(&self, _: &Solver, _: &mut StepCx, _: &mut StageSummary) -> Result<(), Failure> {
        Ok(())
    }
}
