//! The two kinds of failure and their exit codes.
//!
//! * [`CaseError`] — the case is invalid (exit code 2, nothing written). It names the file, the
//!   key path, the line and column where the text has one, the offending value and what is allowed:
//!   `case.toml:12:11: sample.porosity = 1.3: porosity must be in [0, 1)`.
//! * [`RunError`] — the run failed (exit code 1): I/O, or an instability the solver detected, with
//!   what, at which step and time, and where.

use std::fmt;
use std::path::PathBuf;

/// Where an invalid value came from.
#[derive(Clone, Debug, PartialEq)]
pub enum Origin {
    /// A position in the case file (1-based line and column).
    File {
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        col: usize,
    },
    /// A `--set KEY=VALUE` argument (the whole argument).
    Set(String),
    /// The file as a whole (no position).
    Whole,
}

/// An invalid case: exit code 2.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseError {
    /// The case file (`None`: a case built in code).
    pub file: Option<PathBuf>,
    /// Where in the file, or which `--set`.
    pub origin: Origin,
    /// Key path such as `sample.porosity` or `stage.load.until_strain`.
    pub key: Option<String>,
    /// The offending value as written.
    pub value: Option<String>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl CaseError {
    /// An error with only a message (no file, key or position yet).
    pub fn new(message: impl Into<String>) -> Self {
        CaseError {
            file: None,
            origin: Origin::Whole,
            key: None,
            value: None,
            message: message.into(),
        }
    }
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.origin, &self.file) {
            (Origin::Set(arg), _) => write!(f, "--set {arg}: ")?,
            (Origin::File { line, col }, Some(p)) => write!(f, "{}:{line}:{col}: ", p.display())?,
            (Origin::File { line, col }, None) => write!(f, "{line}:{col}: ")?,
            (Origin::Whole, Some(p)) => write!(f, "{}: ", p.display())?,
            (Origin::Whole, None) => {}
        }
        match (&self.key, &self.value) {
            (Some(k), Some(v)) if !matches!(self.origin, Origin::Set(_)) => {
                write!(f, "{k} = {v}: ")?
            }
            (Some(k), _) if !matches!(self.origin, Origin::Set(_)) => write!(f, "{k}: ")?,
            _ => {}
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for CaseError {}

/// A failed run: exit code 1.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Reading or writing a file failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being done, with the path.
        context: String,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// An instability found by the solver's checks.
    #[error("stage '{stage}', step {step}, t = {time:.6e} s: {what} ({location})")]
    Unstable {
        /// The stage's name.
        stage: String,
        /// The solver's step count.
        step: u64,
        /// Simulated time (s).
        time: f64,
        /// What went wrong (an inverted element, a deep overlap, a non-finite value, ...).
        what: String,
        /// Where: the body, triangle or node, and its position.
        location: String,
    },
    /// Any other run failure (the message says what).
    #[error("{0}")]
    Other(String),
}

impl RunError {
    /// An I/O error with what was being done.
    pub fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        RunError::Io {
            context: context.into(),
            source,
        }
    }
}

/// Any failure of a command, mapped to the contract's exit codes.
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    /// The case is invalid (exit code 2).
    #[error("{0}")]
    Case(#[from] CaseError),
    /// The run failed (exit code 1).
    #[error("{0}")]
    Run(#[from] RunError),
    /// Ctrl-C (exit code 130); the last checkpoint, if any, lets `--resume` continue.
    #[error("interrupted")]
    Interrupted,
}

impl Failure {
    /// The process exit code of this failure: 2, 1 or 130.
    pub fn exit_code(&self) -> i32 {
        match self {
            Failure::Case(_) => 2,
            Failure::Run(_) => 1,
            Failure::Interrupted => 130,
        }
    }
}
