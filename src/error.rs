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
    File { line: usize, col: usize },
    /// A `--set KEY=VALUE` argument (the whole argument).
    Set(String),
    /// The file as a whole (no position).
    Whole,
}

/// An invalid case: exit code 2.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseError {
    pub file: Option<PathBuf>,
    pub origin: Origin,
    /// Key path such as `sample.porosity` or `stage.load.until_strain`.
    pub key: Option<String>,
    /// The offending value as written.
    pub value: Option<String>,
    pub message: String,
}

impl CaseError {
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
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
    /// An instability found by the solver's checks.
    #[error("stage '{stage}', step {step}, t = {time:.6e} s: {what} ({location})")]
    Unstable {
        stage: String,
        step: u64,
        time: f64,
        what: String,
        location: String,
    },
    #[error("{0}")]
    Other(String),
}

impl RunError {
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
    #[error("{0}")]
    Case(#[from] CaseError),
    #[error("{0}")]
    Run(#[from] RunError),
    #[error("interrupted")]
    Interrupted,
}

impl Failure {
    pub fn exit_code(&self) -> i32 {
        match self {
            Failure::Case(_) => 2,
            Failure::Run(_) => 1,
            Failure::Interrupted => 130,
        }
    }
}
