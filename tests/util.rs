//! Test harness: a temporary folder, a case file in it, and the real binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub struct Dir {
    pub tmp: tempfile::TempDir,
}

impl Dir {
    pub fn new() -> Dir {
        Dir {
            tmp: tempfile::tempdir().unwrap(),
        }
    }
    pub fn path(&self) -> &Path {
        self.tmp.path()
    }
    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
    /// Runs `fdem ARGS` in this folder.
    pub fn fdem(&self, args: &[&str]) -> Output {
        Command::new(env!("CARGO_BIN_EXE_fdem"))
            .args(args)
            .current_dir(self.path())
            .env("RUST_BACKTRACE", "1")
            .output()
            .unwrap()
    }
    /// Runs the case file `case` of this folder in-process into its folder `output`, as `fdem run
    /// CASE --quiet --output OUTPUT` would, but acting as if Ctrl-C came at global step `at`
    /// (the library's interrupt hook). Returns whether it ended interrupted.
    pub fn run_interrupted(&self, case: &str, output: &str, at: u64) -> bool {
        let args = fdem::cli::CaseArgs {
            case: self.path().join(case),
            set: Vec::new(),
            output: Some(self.path().join(output)),
            threads: None,
            quiet: true,
            resume: false,
        };
        let case = fdem::cli::load_case(&args).expect("a valid case");
        let opts = fdem::protocol::RunOptions {
            quiet: true,
            resume: false,
            interrupt_at: Some(at),
        };
        let r = fdem::solver::build::thread_pool(case.run.threads)
            .install(|| fdem::protocol::run_case(&case, &opts));
        matches!(r, Err(fdem::error::Failure::Interrupted))
    }
    /// `fdem run CASE --quiet --output OUTPUT` with `--set` for each of `sets`, which must
    /// succeed; its summary.json.
    pub fn run_summary(&self, case: &str, output: &str, sets: &[&str]) -> serde_json::Value {
        let mut args = vec!["run", case, "--quiet", "--output", output];
        for s in sets {
            args.extend(["--set", s]);
        }
        let o = self.fdem(&args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        serde_json::from_slice(&self.read(output, "summary.json")).unwrap()
    }
    /// The bytes of `output/file` in this folder.
    pub fn read(&self, output: &str, file: &str) -> Vec<u8> {
        std::fs::read(self.path().join(output).join(file))
            .unwrap_or_else(|e| panic!("{output}/{file}: {e}"))
    }
    /// `fdem run CASE --quiet --threads THREADS --output OUTPUT`, which must succeed.
    pub fn run_ok(&self, case: &str, output: &str, threads: &str) {
        let o = self.fdem(&[
            "run",
            case,
            "--quiet",
            "--threads",
            threads,
            "--output",
            output,
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    /// Cuts `case` at each global step of `cuts` (as Ctrl-C would), resumes it with `--resume`
    /// and asserts that every file of `files` is byte-identical to the uninterrupted run in
    /// `full`.
    pub fn assert_resumes_identically(&self, case: &str, full: &str, cuts: &[u64], files: &[&str]) {
        for &at in cuts {
            let cut = format!("cut{at}");
            assert!(self.run_interrupted(case, &cut, at), "ends interrupted");
            let o = self.fdem(&["run", case, "--quiet", "--output", &cut, "--resume"]);
            assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
            for f in files {
                assert!(
                    self.read(full, f) == self.read(&cut, f),
                    "{f} differs after a cut at {at}"
                );
            }
        }
    }
    /// Every file under the folder except the named case files, relative.
    pub fn files(&self) -> Vec<String> {
        let mut out = Vec::new();
        fn walk(base: &Path, d: &Path, out: &mut Vec<String>) {
            for e in std::fs::read_dir(d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    walk(base, &p, out);
                } else {
                    out.push(p.strip_prefix(base).unwrap().display().to_string());
                }
            }
        }
        walk(self.path(), self.path(), &mut out);
        out.sort();
        out
    }
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A small valid case with a generated sample (about 40 particles).
pub const SMALL_SAMPLE: &str = r#"
[run]
name = "small"
seed = 7
output = "out"

[materials.rock]
density = 2180.0
young = 20e9
poisson = 0.2

[sample]
material = "rock"
box = [0.12, 0.12]
porosity = 0.2
grading = [
  { d = [0.015, 0.025], fraction = 0.5 },
  { d = [0.008, 0.015], fraction = 0.5 },
]

[mesh]
element_size = 0.3
"#;

/// Removes the timing fields of a summary.json value, at every level, and the keys `extra`.
pub fn strip_timings(v: &mut serde_json::Value, extra: &[&str]) {
    if let Some(o) = v.as_object_mut() {
        for k in [
            "wall_seconds",
            "phase_seconds",
            "element_steps_per_second",
            "total_wall_seconds",
        ]
        .iter()
        .chain(extra)
        {
            o.remove(*k);
        }
        o.values_mut().for_each(|x| strip_timings(x, extra));
    } else if let Some(a) = v.as_array_mut() {
        a.iter_mut().for_each(|x| strip_timings(x, extra));
    }
}

/// `fdem check` on the case `text` exits 2 with a message holding every `expect`, no panic.
pub fn refused(text: &str, expect: &[&str]) {
    let d = Dir::new();
    d.write("case.toml", text);
    let o = d.fdem(&["check", "case.toml"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{expect:?}: {err}");
    for e in expect {
        assert!(err.contains(e), "message {err:?} lacks {e:?}");
    }
    assert!(!err.contains("panicked"), "{err}");
}
