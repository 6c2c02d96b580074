//! `fdem verify`: the built-in verification suite.
use crate::error::Failure;
use std::path::Path;

pub fn run(quick: bool, output: Option<&Path>, quiet: bool) -> Result<(), Failure> {
    let _ = (quick, output, quiet);
    Err(Failure::Run(crate::error::RunError::Other(
        "fdem verify: not built yet".into(),
    )))
}
