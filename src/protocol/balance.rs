//! The energy balance of a finished stage (docs/theory.md §5.7, eq. 5.7a): the energy the
//! stage created, $E_\text{created} = E_1 + D - E_0 - W$, against what it started with plus the
//! work done on it, $B = E_0 + \max(W, 0)$. An explicit scheme run near or past its stability
//! limit can create energy that friction or kinetic damping then removes, so the run neither
//! diverges nor trips the energy check (which waits for tenfold growth) while its figures mean
//! nothing; a stage that created more than [`CREATED_LIMIT`] of its budget is warned about.

use super::stage::Common;
use crate::case::{Case, Stage, StageKind};
use crate::solver::{Modes, Solver};

/// The created fraction above which a stage is warned about. Damped runs of the shipped
/// configurations create at most 4.4 % (`docs/stability.md` § "Energy balance"); undamped paper
/// samples at safety 0.366 created 54–83 %.
pub const CREATED_LIMIT: f64 = 0.2;

/// A stage's energy terms (J per m of thickness), all in the default modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Balance {
    /// Kinetic + strain + contact energy at the start and at the end.
    pub start: f64,
    pub end: f64,
    /// Work done on the model and energy dissipated during the stage.
    pub work: f64,
    pub dissipated: f64,
}

impl Balance {
    /// $E_1 + D - E_0 - W$ (eq. 5.7a): positive where the scheme created energy.
    pub fn created(&self) -> f64 {
        self.end + self.dissipated - self.start - self.work
    }

    /// The created energy over $E_0 + \max(W, 0)$ (0 where that is 0).
    pub fn created_fraction(&self) -> f64 {
        let budget = self.start + self.work.max(0.0);
        if budget > 0.0 {
            self.created() / budget
        } else {
            0.0
        }
    }
}

/// The balance of the stage that just ended on `s`, or `None` where it is not kept: energy not
/// tracked (`output.energy_every = 0` leaves the viscous dissipation out of the ledger), a
/// settle stage that grows a sample's particles (growth feeds energy in), or a stage resumed
/// from a checkpoint that lacks the dissipation at its start.
pub fn of_stage(s: &Solver, case: &Case, stage: &Stage, c: &Common) -> Option<Balance> {
    let grows = matches!(stage.kind, StageKind::Settle { .. }) && case.sample.is_some();
    if case.output.energy_every == 0 || grows {
        return None;
    }
    let ledger = &s.state.ledger;
    Some(Balance {
        start: c.e_ref,
        end: super::checks::total_energy(s, Modes::DEFAULT),
        work: ledger.work - c.work0,
        dissipated: ledger.dissipated - c.dissipated0?,
    })
}

/// The warning for a stage that created more than [`CREATED_LIMIT`] of its budget.
pub fn warning(stage: &str, b: &Balance) -> Option<String> {
    let f = b.created_fraction();
    (f > CREATED_LIMIT).then(|| {
        format!(
            "stage '{stage}' created energy: {:.1} % of its start energy plus the work done on \
             it (end {:.4e} + dissipated {:.4e} - start {:.4e} - work {:.4e} = {:.4e} J/m; \
             bound {:.0} %), so its results are not to be trusted. Known causes: a step near \
             the stability limit (lower solver.safety or a fixed solver.time_step, or add \
             damping) and a soft tangential spring, whose stiffness changes at fixed slip \
             (contact.tangential_penalty far below normal_penalty); see docs/stability.md, \
             \"Energy balance\"",
            100.0 * f,
            b.end,
            b.dissipated,
            b.start,
            b.work,
            b.created(),
            100.0 * CREATED_LIMIT
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn created_energy_against_the_budget() {
        // a compress stage: 100 J of work, 90 J stored, 5 J dissipated: 5 J lost, not created
        let lost = Balance {
            start: 1.0,
            end: 91.0,
            work: 100.0,
            dissipated: 5.0,
        };
        assert!((lost.created() + 5.0).abs() < 1e-12);
        assert!(warning("load", &lost).is_none());
        // 50 J dissipated by friction besides the 90 J stored: 45 J created of 101
        let created = Balance {
            dissipated: 55.0,
            ..lost
        };
        assert!((created.created_fraction() - 45.0 / 101.0).abs() < 1e-12);
        let w = warning("load", &created).unwrap();
        assert!(w.contains("stage 'load'") && w.contains("44.6 %"), "{w}");
        // work extracted (a relax whose walls take energy out): the budget is the start energy
        let relax = Balance {
            start: 10.0,
            end: 9.0,
            work: -2.0,
            dissipated: 4.0,
        };
        assert!((relax.created_fraction() - 0.5).abs() < 1e-12);
        // nothing to balance
        let none = Balance {
            start: 0.0,
            end: 0.0,
            work: 0.0,
            dissipated: 0.0,
        };
        assert_eq!(none.created_fraction(), 0.0);
    }
}
