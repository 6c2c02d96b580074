//! `fdem run`: the stages of a case.
use crate::cli::CaseArgs;
use crate::error::Failure;

pub fn run(args: &CaseArgs) -> Result<(), Failure> {
    let _ = args;
    Err(Failure::Run(crate::error::RunError::Other("fdem run: the solver stages are not built yet".into())))
}
