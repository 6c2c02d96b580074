//! Command line: `fdem run | generate | check | verify` (the contract's §Command line).

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(name = "fdem", version, about = "2-D FEM/DEM for coarse granular materials: sample generation, confined compression", long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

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
    /// Worker threads; 0 = all cores (overrides run.threads). Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Print nothing but errors
    #[arg(long)]
    pub quiet: bool,
    /// Continue from the last checkpoint in the output folder
    #[arg(long)]
    pub resume: bool,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Generate the sample and run every stage of the case
    Run(CaseArgs),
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
}
