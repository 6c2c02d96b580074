//! The consolidation phase that the servo-controlled tests share (biaxial, `docs/theory.md` §9;
//! direct shear, §10): the servo walls hold their targets while nothing else moves, until every
//! one has been within [`SERVO_TOLERANCE`] of its target for [`SERVO_HOLD_STEPS`] steps in a row;
//! then the test hands the motion over to its loading ([`Consolidation::hand_over`]) and records
//! a row every `record_every` steps of the loading.

use super::servo;
use super::stage::StepCx;
use crate::case::defaults::{SERVO_HOLD_STEPS, SERVO_TOLERANCE};
use crate::case::Motion;
use crate::geom::Vec2;
use crate::solver::Solver;
use serde::{Deserialize, Serialize};

/// Where a servo-controlled test is in its consolidation (checkpointed with the test's state,
/// under the keys `held` and `consolidated`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Consolidation {
    /// Steps in a row with every servo wall within the tolerance (while consolidating).
    pub held: u64,
    /// The consolidation's length in steps, once it is over (then the test loads).
    pub consolidated: Option<u64>,
}

impl Consolidation {
    /// Whether the consolidation is over.
    pub fn done(&self) -> bool {
        self.consolidated.is_some()
    }

    /// Counts one consolidation step whose largest relative servo error is `err`; true when the
    /// walls have now held for [`SERVO_HOLD_STEPS`] steps in a row (hand over then).
    pub fn hold(&mut self, err: f64) -> bool {
        self.held = if err <= SERVO_TOLERANCE {
            self.held + 1
        } else {
            0
        };
        self.held >= SERVO_HOLD_STEPS
    }

    /// Ends the consolidation after the stage's `cx.common.steps`: body `moving` takes the
    /// velocity `velocity`, body `stopped` is fixed, and the walls still servo-controlled keep
    /// the velocity their servo gave them for this step.
    pub fn hand_over(
        &mut self,
        s: &mut Solver,
        cx: &mut StepCx,
        moving: usize,
        velocity: Vec2,
        stopped: usize,
    ) {
        let mut motion = s.state.motion.clone();
        motion[moving] = Motion::Velocity(velocity);
        motion[stopped] = Motion::Fixed;
        s.set_motion(motion);
        cx.common.servo = servo::walls(s);
        servo::update(s, &cx.common.servo, cx.common.step_dt);
        self.consolidated = Some(cx.common.steps);
    }

    /// Whether the stage's step `steps` is a recording step of the loading (every
    /// `record_every` steps after the hand-over; never while consolidating).
    pub fn records_at(&self, steps: u64, record_every: u64) -> bool {
        self.consolidated
            .is_some_and(|c| (steps - c).is_multiple_of(record_every))
    }

    /// Whether a stage that ends at step `steps` still owes the loading's last row (it loaded,
    /// and the last step was not a recording step).
    pub fn owes_last_row(&self, steps: u64, record_every: u64) -> bool {
        self.done() && !self.records_at(steps, record_every)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_after_enough_steps_in_a_row_within_the_tolerance() {
        let mut c = Consolidation::default();
        for _ in 0..SERVO_HOLD_STEPS - 1 {
            assert!(!c.hold(0.5 * SERVO_TOLERANCE));
        }
        // one step out of tolerance starts the count again
        assert!(!c.hold(2.0 * SERVO_TOLERANCE));
        assert_eq!(c.held, 0);
        for _ in 0..SERVO_HOLD_STEPS - 1 {
            assert!(!c.hold(SERVO_TOLERANCE));
        }
        assert!(c.hold(SERVO_TOLERANCE));
        assert!(!c.done() && !c.records_at(10, 5) && !c.owes_last_row(10, 5));
        c.consolidated = Some(100);
        assert!(c.records_at(100, 5) && c.records_at(110, 5) && !c.records_at(112, 5));
        assert!(c.owes_last_row(112, 5) && !c.owes_last_row(115, 5));
    }

    #[test]
    fn checkpoints_under_the_old_keys() {
        let c = Consolidation {
            held: 3,
            consolidated: Some(7),
        };
        let v = serde_json::to_value(c).unwrap();
        assert_eq!(v, serde_json::json!({ "held": 3, "consolidated": 7 }));
    }
}
