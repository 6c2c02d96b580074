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

/// The file in an output folder that a run holds locked while it writes there.
pub const LOCK_FILE: &str = ".fdem.lock";

/// Held while a run writes its output folder: the operating system's exclusive lock on the
/// folder's [`LOCK_FILE`], released when the guard drops or the process ends, however it ends
/// (a killed run leaves the empty file, not the lock).
#[derive(Debug)]
pub struct OutputLock {
    _file: Option<std::fs::File>,
}

/// Makes sure the output folder exists and can be written, and locks it, before anything else
/// is written: a second run into a folder that another fdem run is writing (two replicas'
/// outputs mixed, a result overwritten mid-run) is refused, and writes nothing.
pub fn prepare_output(case: &Case) -> Result<OutputLock, CaseError> {
    let dir = &case.run.output;
    let fail = |e: std::io::Error| {
        case.source.error(
            "run.output",
            format!("cannot write the output folder {}: {e}", dir.display()),
        )
    };
    std::fs::create_dir_all(dir).map_err(fail)?;
    let path = dir.join(LOCK_FILE);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(fail)?;
    match file.try_lock() {
        Ok(()) => Ok(OutputLock { _file: Some(file) }),
        Err(std::fs::TryLockError::WouldBlock) => Err(case.source.error(
            "run.output",
            format!(
                "the output folder {} is being written by another fdem run (it holds {} \
                 locked): give this run another output folder (--output), or wait until that \
                 run has finished",
                dir.display(),
                path.display()
            ),
        )),
        // a file system without locks (some network mounts): run unguarded, as before locks
        Err(std::fs::TryLockError::Error(e)) if e.kind() == std::io::ErrorKind::Unsupported => {
            Ok(OutputLock { _file: None })
        }
        Err(std::fs::TryLockError::Error(e)) => Err(fail(e)),
    }
}
