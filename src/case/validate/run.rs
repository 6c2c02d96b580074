//! `[run]`: name, seed, output folder, threads.

use super::check::Check;
use super::R;
use crate::case::defaults as D;
use crate::case::raw::RawRun;
use crate::case::RunSpec;
use std::path::Path;

pub(super) fn validate_run(c: &Check, rr: RawRun) -> R<RunSpec> {
    let src = c.src;
    let case_dir = src.file.parent().map(Path::to_path_buf).unwrap_or_default();
    let name = match rr.name {
        Some(n) => {
            if n.is_empty()
                || n.contains(['/', '\\'])
                || n.chars().any(char::is_control)
                || n.starts_with('.')
                || n.len() > MAX_NAME_BYTES
            {
                return Err(c.err(
                    "run.name",
                    format!(
                        "must be a non-empty name of at most {MAX_NAME_BYTES} bytes, without \
                         slashes or control characters and not starting with a dot (it is used \
                         in file names, such as frames/NAME_joints_000000.vtu)"
                    ),
                ));
            }
            n
        }
        None => src
            .file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "case".into()),
    };
    let output = case_dir.join(rr.output.unwrap_or_else(|| format!("out/{name}")));
    Ok(RunSpec {
        name,
        seed: rr.seed.unwrap_or(D::SEED),
        output,
        threads: match rr.threads.unwrap_or(D::THREADS) {
            t if t as usize > crate::case::MAX_THREADS => {
                return Err(c.err(
                    "run.threads",
                    format!(
                        "must be at most {} (0 = all cores)",
                        crate::case::MAX_THREADS
                    ),
                ))
            }
            t => t as usize,
        },
    })
}

/// The longest `run.name`: file names (at most 255 bytes) add up to 18 bytes to it.
const MAX_NAME_BYTES: usize = 200;
