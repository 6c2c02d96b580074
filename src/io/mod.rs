//! Everything written to the output folder. Each file is written whole or not at all
//! ([`atomic::write`]): to a temporary name in the same folder, then renamed.

pub mod atomic;
pub mod plot;
pub mod record;
pub mod sample;
pub mod summary;
pub mod vtu;

use crate::case::Case;
use crate::error::CaseError;

/// Makes sure the output folder exists and can be written, before anything else is written.
pub fn prepare_output(case: &Case) -> Result<(), CaseError> {
    let dir = &case.run.output;
    let fail = |e: std::io::Error| {
        case.source.error(
            "run.output",
            format!("cannot write the output folder {}: {e}", dir.display()),
        )
    };
    std::fs::create_dir_all(dir).map_err(fail)?;
    let probe = dir.join(".fdem-write-probe");
    std::fs::write(&probe, b"").map_err(fail)?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}
