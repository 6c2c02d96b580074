//! Thread independence (`docs/architecture.md` §4): a stage run on one thread and on two writes
//! the same bytes. The biaxial and direct-shear rows run their case twice, once in a one-thread
//! pool and once in a two-thread pool, and count the output files that differ.

use super::elastic::row;
use super::Row;
use crate::compare::json::{ignored_field, leaves};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// What one run of a verification case left in its output folder.
pub(super) struct Outputs {
    /// The first stage's entry of `summary.json`.
    pub stage: Value,
    /// Every file's relative path and bytes, in path order; `summary.json` as its leaves with
    /// the timing and thread fields left out (those `fdem compare` ignores).
    files: Vec<(String, Vec<u8>)>,
}

/// Every regular file under `dir`, recursively, with its path relative to `root`.
fn read_tree(root: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) -> Option<()> {
    let mut entries: Vec<_> = std::fs::read_dir(dir).ok()?.flatten().collect();
    entries.sort_by_key(|e| e.path());
    for e in entries {
        let p = e.path();
        if p.is_dir() {
            read_tree(root, &p, out)?;
        } else {
            let name = p.strip_prefix(root).ok()?.display().to_string();
            out.push((name, std::fs::read(&p).ok()?));
        }
    }
    Some(())
}

/// `summary.json` without the fields that may differ between thread counts.
fn comparable_summary(v: &Value) -> Vec<u8> {
    let mut all = Vec::new();
    leaves(String::new(), v, &mut all);
    let mut text = String::new();
    for (path, x) in all.iter().filter(|(p, _)| !ignored_field(p)) {
        text.push_str(&format!("{path}={x}\n"));
    }
    text.into_bytes()
}

/// Runs a case in a fresh temporary folder on `threads` threads; `None` when it fails.
pub(super) fn run(text: &str, tag: &str, threads: usize) -> Option<Outputs> {
    let mut case = crate::case::from_text("verify.toml", text).expect("verification case");
    let dir = std::env::temp_dir().join(format!(
        "fdem-verify-{tag}-{threads}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    case.run.output = dir.clone();
    let opts = crate::protocol::RunOptions {
        quiet: true,
        ..Default::default()
    };
    let ok = crate::solver::build::thread_pool(threads)
        .install(|| crate::protocol::run_case(&case, &opts))
        .is_ok();
    let mut files = Vec::new();
    let read = read_tree(&dir, &dir, &mut files);
    let _ = std::fs::remove_dir_all(&dir);
    read?;
    let summary = files.iter().position(|(n, _)| n == "summary.json")?;
    let v: Value = serde_json::from_slice(&files[summary].1).ok()?;
    files[summary].1 = comparable_summary(&v);
    ok.then(|| Outputs {
        stage: v["stages"][0].clone(),
        files,
    })
}

/// The number of files that differ between two runs' folders (a file in one only counts).
fn differing(a: &Outputs, b: &Outputs) -> usize {
    let map = |o: &Outputs| o.files.iter().cloned().collect::<BTreeMap<_, _>>();
    let (a, b) = (map(a), map(b));
    let names: BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    names.into_iter().filter(|n| a.get(*n) != b.get(*n)).count()
}

/// Runs `text` on one thread and on two: the two-thread run's outputs (for the problem's own
/// rows) and the row "files differing between 1 and 2 threads", expected 0 with tolerance 0
/// (a failed run counts as one differing file).
pub(super) fn on_one_and_two(problem: &str, text: &str, tag: &str) -> (Option<Outputs>, Row) {
    let one = run(text, tag, 1);
    let two = run(text, tag, 2);
    let n = match (&one, &two) {
        (Some(a), Some(b)) => differing(a, b),
        _ => 1,
    };
    let r = row(
        problem,
        "files differing, 1 vs 2 threads",
        0.0,
        n as f64,
        0.0,
    );
    (two, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outputs(files: &[(&str, &str)]) -> Outputs {
        Outputs {
            stage: Value::Null,
            files: files
                .iter()
                .map(|(n, x)| (n.to_string(), x.as_bytes().to_vec()))
                .collect(),
        }
    }

    #[test]
    fn a_changed_or_missing_file_counts() {
        let a = outputs(&[("a.csv", "1"), ("b.csv", "2")]);
        assert_eq!(differing(&a, &a), 0);
        assert_eq!(
            differing(&a, &outputs(&[("a.csv", "1"), ("b.csv", "3")])),
            1
        );
        assert_eq!(differing(&a, &outputs(&[("a.csv", "1")])), 1);
        assert_eq!(differing(&a, &outputs(&[("b.csv", "3"), ("c.csv", "")])), 3);
    }

    #[test]
    fn timings_and_threads_are_left_out_of_the_summary() {
        let v: Value = serde_json::from_str(
            r#"{"threads": 2, "total_wall_seconds": 1.5, "stages": [{"young": 2.0, "wall_seconds": 3.0, "phase_seconds": {"contact": 1.0}}]}"#,
        )
        .unwrap();
        assert_eq!(
            String::from_utf8(comparable_summary(&v)).unwrap(),
            "stages[0].young=2.0\n"
        );
    }
}
