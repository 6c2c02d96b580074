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
            if n.is_empty() || n.contains(['/', '\\']) || n.chars().any(char::is_control) {
                return Err(c.err(
                    "run.name",
                    "must be a non-empty name without slashes (it is used in file names)",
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
        threads: rr.threads.unwrap_or(D::THREADS) as usize,
    })
}
