//! Command line: `fdem run | generate | check | verify` (the contract's §Command line, see
//! `docs/case-format.md`). One file per command; each only loads, dispatches and prints.

mod check;
mod compare;
mod ensemble;
mod generate;
mod logger;
mod run;

use crate::case::{self, Case};
use crate::error::{CaseError, Failure};
use clap::{ArgAction, Args, Parser, Subcommand};
use std::path::PathBuf;

pub(crate) use run::RunArgs;

/// The parsed command line of the `fdem` binary (`Cli::parse()`), run by [`execute`].
#[derive(Parser, Debug)]
#[command(name = "fdem", version, about = "2-D FEM/DEM for coarse granular materials: sample generation, confined compression", long_about = None)]
pub struct Cli {
    /// More diagnostics on stderr (-v: info, -vv: debug)
    #[arg(short, long, global = true, action = ArgAction::Count)]
    pub(crate) verbose: u8,
    #[command(subcommand)]
    pub(crate) command: Command,
}

/// The arguments that name a case: the file, its `--set` overrides and the run options.
#[derive(Args, Debug, Clone)]
pub struct CaseArgs {
    /// The case file (TOML)
    pub case: PathBuf,
    /// Override one key before validation, e.g. --set sample.porosity=0.2 (repeatable)
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output folder (overrides run.output)
    #[arg(long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Worker threads, at most 1024; 0 = all cores (overrides run.threads). Results do not
    /// depend on it.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(0..=crate::case::MAX_THREADS as i64))]
    pub threads: Option<u16>,
    /// Print nothing but errors
    #[arg(long)]
    pub quiet: bool,
    /// Continue from the last checkpoint in the output folder
    #[arg(long)]
    pub resume: bool,
}

#[derive(Subcommand, Debug)]
pub(crate) enum Command {
    /// Generate the sample and run every stage of the case
    Run(RunArgs),
    /// Collect the replica folders under DIR into DIR/ensemble.json and DIR/ensemble.csv
    Ensemble(ensemble::EnsembleArgs),
    /// Generate the sample only: grading → polygons → placement → mesh → inflation
    Generate(CaseArgs),
    /// Validate the case and print what would be built and its estimated cost
    Check {
        case: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Run the built-in verification suite (error against run time)
    Verify {
        /// The short suite (under a minute)
        #[arg(long)]
        quick: bool,
        /// Folder for verify.csv (default: the current folder)
        #[arg(long, value_name = "DIR")]
        output: Option<PathBuf>,
        #[arg(long)]
        quiet: bool,
    },
    /// Compare an output folder with a reference folder (exit 0 within tolerance, 1 outside, 2 bad arguments)
    Compare(compare::CompareArgs),
}

/// Runs one parsed command line.
pub fn execute(cli: Cli) -> Result<(), Failure> {
    logger::init(cli.verbose);
    match cli.command {
        Command::Generate(args) => generate::generate(&args),
        Command::Run(args) => run::run(&args),
        Command::Ensemble(args) => ensemble::ensemble(&args),
        Command::Check { case, set } => check::check(&case, &set),
        Command::Verify {
            quick,
            output,
            quiet,
        } => crate::verify::run(quick, output.as_deref(), quiet),
        Command::Compare(args) => compare::compare(&args),
    }
}

/// Loads the case and applies the command-line overrides of `run.output` and `run.threads`.
pub fn load_case(args: &CaseArgs) -> Result<Case, CaseError> {
    let mut case = case::load(&args.case, &args.set)?;
    if let Some(o) = &args.output {
        case.run.output = o.clone();
    }
    if let Some(t) = args.threads {
        case.run.threads = t.into();
    }
    Ok(case)
}
