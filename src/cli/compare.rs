//! `fdem compare REFERENCE RESULT`: prints the table of the largest differences and fails (exit 1)
//! outside tolerance; `--update` re-mints the reference ([`crate::compare`]).

use crate::compare::{self, Frames, Options};
use crate::error::{Failure, RunError};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct CompareArgs {
    /// The reference output folder (with an optional compare.toml of tolerances)
    pub reference: PathBuf,
    /// The output folder to check
    pub result: PathBuf,
    /// Relative tolerance (default 1e-6; compare.toml's per-file and per-column values win)
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub rtol: Option<f64>,
    /// Absolute tolerance, the floor near zero (default 1e-9)
    #[arg(long, value_name = "A", allow_negative_numbers = true)]
    pub atol: Option<f64>,
    /// Compare only these files (paths inside the folders, comma-separated or repeated)
    #[arg(long, value_name = "FILES", value_delimiter = ',')]
    pub only: Vec<String>,
    /// Which VTU frames to compare
    #[arg(long, value_enum, default_value_t = Frames::Last)]
    pub frames: Frames,
    /// Do not fail on columns, summary fields and VTU arrays that only the result has (a newer
    /// fdem writes more); they are listed. A further stage, warning or row still fails
    #[arg(long)]
    pub allow_new: bool,
    /// After the table, copy the result over the reference (keeping its compare.toml)
    #[arg(long)]
    pub update: bool,
}

/// Runs `fdem compare`.
pub fn compare(args: &CompareArgs) -> Result<(), Failure> {
    let opts = Options {
        rtol: args.rtol,
        atol: args.atol,
        only: args.only.clone(),
        frames: args.frames,
        allow_new: args.allow_new,
    };
    // a missing reference is minted by --update: nothing to compare with first
    let minting = args.update && !args.reference.exists();
    let report = if minting {
        compare::Report::default()
    } else {
        compare::compare(&args.reference, &args.result, &opts)?
    };
    // a closed stdout (`fdem compare … | head`) must not turn into a panic
    let mut out = std::io::stdout().lock();
    if minting {
        let _ = writeln!(out, "no reference at {}", args.reference.display());
    } else {
        let _ = write!(out, "{report}");
    }
    if args.update {
        let files = compare::update::update(&args.reference, &args.result, &opts)?;
        let _ = writeln!(
            out,
            "re-minted {} from {}: {} files",
            args.reference.display(),
            args.result.display(),
            files.len()
        );
        return Ok(());
    }
    if report.passed() {
        Ok(())
    } else {
        Err(RunError::Other(format!(
            "{} differs from {}: {}",
            args.result.display(),
            args.reference.display(),
            report.verdict()
        ))
        .into())
    }
}
