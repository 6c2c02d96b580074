//! `fdem compare`: regression checks of one output folder against a reference folder of the same
//! case (`docs/compare.md`). Every CSV file by column and row, the numeric fields of
//! `summary.json` with timings ignored, and optionally the VTU frames' point and cell arrays,
//! each value within `|result − reference| ≤ atol + rtol·max(|reference|, |result|)`
//! ([`tolerance`]); missing or extra files, columns and fields are named ([`report`]);
//! `--update` re-mints the reference ([`update`]).

pub mod csv;
pub mod json;
pub mod report;
pub mod tolerance;
pub mod update;
pub mod vtu;

pub use report::{Problem, Report};
pub use tolerance::Tolerances;

use crate::error::CaseError;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The name of the optional tolerance file in the reference folder.
pub const CONFIG_FILE: &str = "compare.toml";

/// Which VTU files are compared.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Frames {
    /// The last frame of each series in `frames/`, and the VTU files beside summary.json
    /// (`sample.vtu`, `sample_inflated.vtu`).
    #[default]
    Last,
    /// Every VTU file.
    All,
    /// No VTU file.
    None,
}

/// What to compare and how closely.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// The base relative and absolute tolerances (else `compare.toml`'s, else the defaults).
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    /// Only these files (paths relative to the folders); empty: every file compare reads.
    pub only: Vec<String>,
    pub frames: Frames,
    /// Columns, fields and arrays that only the result has (a key added to an object of
    /// summary.json, not a further array entry) are listed but do not fail.
    pub allow_new: bool,
}

/// Every file under `dir` (relative paths with `/`, sorted), hidden names skipped.
fn walk(dir: &Path) -> Result<Vec<String>, CaseError> {
    fn go(base: &Path, d: &Path, depth: usize, out: &mut Vec<String>) -> std::io::Result<()> {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(d)?
            .map(|e| e.map(|e| e.path()))
            .collect::<Result<_, _>>()?;
        entries.sort();
        for p in entries {
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if name.starts_with('.') {
                continue;
            }
            if p.is_dir() {
                if depth < 8 {
                    go(base, &p, depth + 1, out)?;
                }
            } else if let Ok(rel) = p.strip_prefix(base) {
                let parts: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                out.push(parts.join("/"));
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    go(dir, dir, 0, &mut out)
        .map_err(|e| CaseError::new(format!("cannot read the folder {}: {e}", dir.display())))?;
    Ok(out)
}

/// Whether compare reads files like `path` at all: CSV, `summary.json`, and VTU unless
/// `--frames none`.
pub fn covered(path: &str, frames: Frames) -> bool {
    path.ends_with(".csv")
        || path == "summary.json"
        || (path.ends_with(".vtu") && frames != Frames::None)
}

/// A frame's series: `frames/NAME_000012.vtu` → `frames/NAME`; `None` for other files.
fn series(path: &str) -> Option<&str> {
    let stem = path.strip_prefix("frames/")?.strip_suffix(".vtu")?;
    let (name, idx) = stem.rsplit_once('_')?;
    (!idx.is_empty() && idx.bytes().all(|b| b.is_ascii_digit()))
        .then(|| &path[..("frames/".len() + name.len())])
}

/// The files of a folder listing that a comparison with `opts` reads.
pub fn selected(files: &[String], opts: &Options) -> Vec<String> {
    let mut out: Vec<String> = files
        .iter()
        .filter(|f| covered(f, opts.frames))
        .filter(|f| opts.only.is_empty() || opts.only.contains(f))
        .cloned()
        .collect();
    if opts.frames == Frames::Last {
        // keep the greatest name of each series (names are zero-padded, so the last frame)
        let last: BTreeSet<&String> = out
            .iter()
            .filter_map(|f| series(f).map(|s| (s, f)))
            .fold(std::collections::BTreeMap::new(), |mut m, (s, f)| {
                m.insert(s, f);
                m
            })
            .into_values()
            .collect();
        let keep: Vec<bool> = out
            .iter()
            .map(|f| series(f).is_none() || last.contains(f))
            .collect();
        let mut k = keep.iter();
        out.retain(|_| *k.next().unwrap_or(&true));
    }
    out
}

/// Lists a folder that must exist.
fn listing(dir: &Path, what: &str) -> Result<Vec<String>, CaseError> {
    if !dir.is_dir() {
        return Err(CaseError::new(format!(
            "{what} folder {}: not found",
            dir.display()
        )));
    }
    walk(dir)
}

fn read_text(path: &Path) -> Result<String, CaseError> {
    std::fs::read_to_string(path)
        .map_err(|e| CaseError::new(format!("cannot read {}: {e}", path.display())))
}

/// Compares the output folder `result` with the reference folder `reference` (whose
/// `compare.toml`, when present, sets tolerances). Errors are bad arguments or unreadable files
/// (exit 2); the report says whether the results are within tolerance (exit 0 or 1).
pub fn compare(reference: &Path, result: &Path, opts: &Options) -> Result<Report, CaseError> {
    let (ref_files, res_files) = (listing(reference, "reference")?, listing(result, "result")?);
    for o in &opts.only {
        if !ref_files.contains(o) && !res_files.contains(o) {
            return Err(CaseError::new(format!(
                "--only {o}: in neither {} nor {}",
                reference.display(),
                result.display()
            )));
        }
        if !covered(o, opts.frames) {
            return Err(CaseError::new(format!(
                "--only {o}: compare reads CSV files, summary.json and VTU files only"
            )));
        }
    }
    let tol = Tolerances::load(&reference.join(CONFIG_FILE), opts.rtol, opts.atol)?;
    let (a, b) = (selected(&ref_files, opts), selected(&res_files, opts));
    let mut report = Report::allowing_new(opts.allow_new);
    for f in &a {
        if !b.contains(f) {
            report.problems.push(Problem::MissingFile(f.clone()));
            continue;
        }
        report.files.push(f.clone());
        let (pa, pb) = (reference.join(f), result.join(f));
        if f.ends_with(".vtu") {
            vtu::compare(f, &pa, &pb, &tol, &mut report)?;
            continue;
        }
        let (ta, tb) = (read_text(&pa)?, read_text(&pb)?);
        let (sa, sb) = (pa.display().to_string(), pb.display().to_string());
        let args = ((sa.as_str(), ta.as_str()), (sb.as_str(), tb.as_str()));
        if f.ends_with(".csv") {
            csv::compare(f, args.0, args.1, &tol, &mut report)?;
        } else {
            json::compare(f, args.0, args.1, &tol, &mut report)?;
        }
    }
    for f in b.iter().filter(|f| !a.contains(f)) {
        report.problems.push(Problem::ExtraFile(f.clone()));
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn last_frame_of_each_series_and_the_other_files() {
        let files: Vec<String> = [
            "a.pvd",
            "energy.csv",
            "frames/a_000000.vtu",
            "frames/a_000002.vtu",
            "frames/a_joints_000000.vtu",
            "frames/a_joints_000002.vtu",
            "sample.vtu",
            "stress_strain.png",
            "summary.json",
            "checkpoint.json",
        ]
        .map(String::from)
        .to_vec();
        let sel = |frames, only: &[&str]| {
            let o = Options {
                frames,
                only: only.iter().map(|s| s.to_string()).collect(),
                ..Options::default()
            };
            selected(&files, &o)
        };
        assert_eq!(
            sel(Frames::Last, &[]),
            [
                "energy.csv",
                "frames/a_000002.vtu",
                "frames/a_joints_000002.vtu",
                "sample.vtu",
                "summary.json"
            ]
        );
        assert_eq!(sel(Frames::All, &[]).len(), 7);
        assert_eq!(sel(Frames::None, &[]), ["energy.csv", "summary.json"]);
        assert_eq!(sel(Frames::Last, &["summary.json"]), ["summary.json"]);
    }
}
