//! `[solver]`: the time step (automatic or fixed), the safety factor and the check interval.

use super::check::Check;
use super::R;
use crate::case::defaults as D;
use crate::case::raw::RawSolver;
use crate::case::{SolverSpec, TimeStep};

pub(super) fn validate_solver(c: &Check, rs: RawSolver) -> R<SolverSpec> {
    let time_step = match &rs.time_step {
        None => TimeStep::Auto,
        Some(toml::Value::String(s)) if s == "auto" => TimeStep::Auto,
        Some(toml::Value::Float(f)) => {
            TimeStep::Fixed(c.positive("solver.time_step", *f, "time step (s)")?)
        }
        Some(toml::Value::Integer(i)) => {
            TimeStep::Fixed(c.positive("solver.time_step", *i as f64, "time step (s)")?)
        }
        Some(_) => {
            return Err(c.err(
                "solver.time_step",
                "must be \"auto\" or a time step in seconds",
            ))
        }
    };
    Ok(SolverSpec {
        time_step,
        safety: c.range(
            "solver.safety",
            rs.safety.unwrap_or(D::SAFETY),
            0.0,
            1.0,
            false,
            true,
            "safety factor",
        )?,
        check_every: c.at_least(
            "solver.check_every",
            rs.check_every.unwrap_or(D::CHECK_EVERY),
            1,
            "check_every",
        )?,
    })
}
