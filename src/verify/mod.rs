//! `fdem verify`: the built-in verification suite (docs/theory.md §6).
//!
//! Every problem compares a computed quantity with an analytic value at a stated tolerance and
//! reports the wall time, so the table shows error against run time. Where the error depends on
//! the element size or the time step, the problem is run on a sequence of refinements. The table
//! goes to the terminal and to `verify.csv`; any failure gives a non-zero exit code.

pub mod brazilian;
mod contact;
mod contact_step;
mod elastic;
mod joint;
mod servo;
mod shear;
mod stability;
mod threads;
mod waves;

use crate::case::{self, Case};
use crate::error::{Failure, RunError};
use crate::io::atomic;
use crate::solver::{timestep, Solver, StepSettings};
use std::path::Path;
use std::time::Instant;

/// One line of the table.
#[derive(Debug, Clone)]
pub(crate) struct Row {
    pub problem: String,
    pub quantity: String,
    pub expected: f64,
    pub computed: f64,
    pub tolerance: f64,
    pub seconds: f64,
}

impl Row {
    pub fn rel_error(&self) -> f64 {
        if self.expected != 0.0 {
            ((self.computed - self.expected) / self.expected).abs()
        } else {
            self.computed.abs()
        }
    }
    pub fn pass(&self) -> bool {
        self.rel_error() <= self.tolerance
    }
}

/// A verification problem builds its case from TOML text, like a user would.
pub(crate) fn setup(text: &str) -> (Case, Solver) {
    let case = case::from_text("verify.toml", text).expect("verification case is valid");
    let scene = crate::scene::build(&case).expect("verification scene builds");
    let s = crate::solver::build::for_scene(&case, &scene);
    (case, s)
}

/// `safety` × the critical step of the current motions.
pub(crate) fn auto_dt(s: &Solver, safety: f64) -> f64 {
    safety * timestep::critical(s).min()
}

pub(crate) fn settings(dt: f64, gravity: [f64; 2]) -> StepSettings {
    StepSettings {
        dt,
        gravity,
        track_energy: true,
        measure: false,
        local_damping: 0.0,
        modes: crate::solver::Modes::DEFAULT,
    }
}

/// Time a closure that returns rows without timings; the time is shared equally among them.
pub(crate) fn timed(f: impl FnOnce() -> Vec<Row>) -> Vec<Row> {
    let t0 = Instant::now();
    let mut rows = f();
    let dt = t0.elapsed().as_secs_f64();
    let n = rows.len().max(1) as f64;
    for r in &mut rows {
        if r.seconds == 0.0 {
            r.seconds = dt / n;
        }
    }
    rows
}

/// All problems; `quick` runs the short variants (and fewer refinements).
pub(crate) fn suite(quick: bool) -> Vec<Row> {
    let mut rows = Vec::new();
    rows.extend(elastic::patch_test());
    rows.extend(elastic::rigid_rotation(quick));
    rows.extend(elastic::uniaxial_stress(quick));
    rows.extend(elastic::confined_block(quick));
    rows.extend(elastic::plane_stress(quick));
    rows.extend(waves::p_wave(quick));
    rows.extend(stability::element_limit(quick));
    rows.extend(contact_step::contact_limit(quick));
    rows.extend(contact::incline(quick));
    rows.extend(contact::collision(quick));
    rows.extend(contact::penetration());
    rows.extend(contact::tangential_stiffness());
    rows.extend(joint::single_joint());
    rows.extend(brazilian::brazilian(quick));
    rows.extend(servo::hold(quick));
    rows.extend(servo::biaxial());
    rows.extend(shear::blocks());
    rows
}

/// `fdem verify`: runs the suite and writes `verify.csv` into `output` (default: the current
/// folder); fails when a row is outside its tolerance.
pub(crate) fn run(quick: bool, output: Option<&Path>, quiet: bool) -> Result<(), Failure> {
    let rows = crate::solver::build::thread_pool(0).install(|| suite(quick));
    let mut csv =
        String::from("problem,quantity,expected,computed,rel_error,tolerance,wall_seconds,pass\n");
    if !quiet {
        println!(
            "{:<22} {:<34} {:>12} {:>12} {:>9} {:>8} {:>8}  result",
            "problem", "quantity", "expected", "computed", "rel.err", "tol", "time s"
        );
    }
    for r in &rows {
        csv.push_str(&format!(
            "{},{},{:e},{:e},{:e},{:e},{:.4},{}\n",
            r.problem,
            r.quantity,
            r.expected,
            r.computed,
            r.rel_error(),
            r.tolerance,
            r.seconds,
            r.pass()
        ));
        if !quiet {
            println!(
                "{:<22} {:<34} {:>12.5e} {:>12.5e} {:>9.2e} {:>8.1e} {:>8.3}  {}",
                r.problem,
                r.quantity,
                r.expected,
                r.computed,
                r.rel_error(),
                r.tolerance,
                r.seconds,
                if r.pass() { "pass" } else { "FAIL" }
            );
        }
    }
    let dir = output.unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)
        .map_err(|e| RunError::io(format!("cannot create {}", dir.display()), e))?;
    atomic::write(&dir.join("verify.csv"), csv.as_bytes())?;
    let failed = rows.iter().filter(|r| !r.pass()).count();
    if !quiet {
        println!("{} passed, {} failed", rows.len() - failed, failed);
    }
    if failed > 0 {
        return Err(RunError::Other(format!("{failed} verification problem(s) failed")).into());
    }
    Ok(())
}
