//! `fdem run`: generate the sample, then run the case's stages ([`crate::protocol::run_case`]).

use super::{load_case, CaseArgs};
use crate::error::Failure;
use crate::protocol::{self, RunOptions};
use crate::solver::build::thread_pool;

pub fn run(args: &CaseArgs) -> Result<(), Failure> {
    let case = load_case(args)?;
    let opts = RunOptions {
        quiet: args.quiet,
        resume: args.resume,
        interrupt_at: None,
    };
    thread_pool(case.run.threads).install(|| protocol::run_case(&case, &opts))
}
