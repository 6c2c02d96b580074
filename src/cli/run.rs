//! `fdem run`: generate the sample, then run the case's stages ([`crate::protocol::run_case`]).
//! With `--replicas N`, the same for the seeds `run.seed` … `run.seed + N − 1`, each into
//! `OUT/seed_NNNN/`, `--jobs J` at a time, then the ensemble of `OUT` (`docs/replicas.md`).

use super::{load_case, CaseArgs};
use crate::case::Case;
use crate::error::{Failure, RunError};
use crate::protocol::{self, checkpoint, RunOptions};
use crate::solver::build::thread_pool;
use clap::Args;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// `fdem run`'s arguments: the case's, and the replica options.
#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Run N replicas: seeds run.seed … run.seed+N-1, each into OUTPUT/seed_NNNN/, then collect
    /// them into OUTPUT/ensemble.json and ensemble.csv (with --resume: keep the finished ones)
    #[arg(long, value_name = "N", value_parser = replica_count)]
    pub replicas: Option<u64>,
    /// With --replicas: run J replicas at once, the threads split between them (default 1)
    #[arg(long, value_name = "J", value_parser = at_least_one, requires = "replicas")]
    pub jobs: Option<u64>,
}

/// The most replicas one `--replicas` runs (each is a folder and a run; a larger study is a
/// script of several ensembles).
const MAX_REPLICAS: u64 = 10_000;

/// A replica count: at least one, at most [`MAX_REPLICAS`].
fn replica_count(s: &str) -> Result<u64, String> {
    match at_least_one(s)? {
        n if n > MAX_REPLICAS => Err(format!("must be at most {MAX_REPLICAS}")),
        n => Ok(n),
    }
}

/// A count of at least one.
fn at_least_one(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(0) => Err("must be at least 1".to_string()),
        Ok(n) => Ok(n),
        Err(_) => Err("expected a whole number of at least 1".to_string()),
    }
}

pub fn run(args: &RunArgs) -> Result<(), Failure> {
    let case = load_case(&args.case)?;
    if let Some(n) = args.replicas {
        return replicas(&case, n, args.jobs.unwrap_or(1), &args.case);
    }
    if args.case.resume && finished(&case) == Some(Some(checkpoint::fingerprint(&case))) {
        // rerunning the tail from the last checkpoint would only rewrite the same files
        if !args.case.quiet {
            eprintln!(
                "seed {}: finished earlier under these settings ({}): nothing to resume",
                case.run.seed,
                case.run.output.join("summary.json").display()
            );
        }
        return Ok(());
    }
    let opts = RunOptions {
        quiet: args.case.quiet,
        resume: args.case.resume,
        interrupt_at: None,
    };
    thread_pool(case.run.threads).install(|| protocol::run_case(&case, &opts))
}

/// `Some(fingerprint)` when the output folder holds the summary.json of a finished run (no
/// `error`) of this case's seed, with the settings fingerprint it records (`None` from an
/// older fdem); `None` otherwise.
fn finished(case: &Case) -> Option<Option<String>> {
    let text = std::fs::read_to_string(case.run.output.join("summary.json")).ok()?;
    let s: serde_json::Value = serde_json::from_str(&text).ok()?;
    let done =
        s.get("error").is_none_or(|e| e.is_null()) && s["seed"].as_u64() == Some(case.run.seed);
    done.then(|| {
        s.get("case_fingerprint")
            .and_then(|f| f.as_str())
            .map(String::from)
    })
}

/// The folder of the replica with seed `seed`: `seed_NNNN` (zero-padded to 4 digits).
pub fn replica_folder(seed: u64) -> String {
    format!("seed_{seed:04}")
}

/// How a replica starts.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Start {
    /// Finished earlier (with `--resume`): kept as it is.
    Keep,
    /// Interrupted with a checkpoint (with `--resume`): continues from it.
    Resume,
    /// From the start.
    Fresh,
}

/// With `--resume`: a replica whose folder holds a summary.json of its seed without `error` is
/// kept, one with a checkpoint resumes, any other restarts. A finished replica whose summary
/// records other settings (its `case_fingerprint` is not this case's) is refused: keeping it
/// would mix two settings in one ensemble; one without a fingerprint (an older fdem) is kept
/// with a warning.
fn start_of(case: &Case, resume: bool, quiet: bool) -> Result<Start, Failure> {
    let dir = &case.run.output;
    if !resume {
        return Ok(Start::Fresh);
    }
    if let Some(recorded) = finished(case) {
        let seed = case.run.seed;
        let here = checkpoint::fingerprint(case);
        match recorded.as_deref() {
            Some(f) if f == here => {}
            Some(f) => {
                let msg = format!(
                    "--resume: seed {seed} in {} finished under other settings (fingerprint \
                     {f}, this case and its --set give {here}); keeping it would mix two \
                     settings in one ensemble: use another --output, or delete that folder \
                     to run it again",
                    dir.display()
                );
                return Err(case.source.error("run.output", msg).into());
            }
            None if !quiet => eprintln!(
                "warning: seed {seed}: {} records no settings fingerprint (an older fdem): \
                 kept without checking that it ran under these settings",
                dir.join("summary.json").display()
            ),
            None => {}
        }
        return Ok(Start::Keep);
    }
    Ok(if dir.join(checkpoint::FILE).is_file() {
        Start::Resume
    } else {
        Start::Fresh
    })
}

/// Threads for each of `jobs` replicas run at once out of `threads` (0 = all cores): an equal
/// share, at least one. One job keeps the setting as it is.
fn threads_per_replica(threads: usize, jobs: usize) -> usize {
    if jobs <= 1 {
        return threads;
    }
    let total = match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        t => t,
    };
    (total / jobs).max(1)
}

/// Runs one replica's case in a pool of its own; a panic becomes this replica's failure.
fn run_one(case: &Case, resume: bool, quiet: bool) -> Result<(), Failure> {
    let opts = RunOptions {
        quiet,
        resume,
        interrupt_at: None,
    };
    let pool = thread_pool(case.run.threads);
    let run = std::panic::AssertUnwindSafe(|| pool.install(|| protocol::run_case(case, &opts)));
    std::panic::catch_unwind(run).unwrap_or_else(|p| {
        let what = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        Err(RunError::Other(format!("internal error: {what}")).into())
    })
}

/// The seeds of `n` replicas from `run.seed`, or the error naming `run.seed` when they overflow.
fn seeds(base: &Case, n: u64) -> Result<Vec<u64>, Failure> {
    let last = base.run.seed.checked_add(n - 1).ok_or_else(|| {
        let msg = format!("run.seed + --replicas {n} - 1 is beyond the largest seed");
        base.source.error("run.seed", msg)
    })?;
    Ok((base.run.seed..=last).collect())
}

/// `fdem run --replicas N --jobs J`: runs the replicas, `jobs` at a time, each in its folder;
/// a failing replica does not stop the others, Ctrl-C stops them all (exit 130). Then collects
/// the ensemble of the output folder. Exit 1 names the failed seeds; exit 2 when every replica
/// failed on an invalid case.
fn replicas(base: &Case, n: u64, jobs: u64, args: &CaseArgs) -> Result<(), Failure> {
    let (quiet, out) = (args.quiet, base.run.output.clone());
    let seeds = seeds(base, n)?;
    // the ensemble folder stays locked while its replicas (each locking its own) run
    let _lock = crate::io::prepare_output(base)?;
    let jobs = jobs.min(n) as usize;
    let threads = threads_per_replica(base.run.threads, jobs);
    let mut todo = Vec::new();
    for &seed in &seeds {
        let mut case = base.clone();
        case.run.seed = seed;
        case.run.output = out.join(replica_folder(seed));
        case.run.threads = threads;
        match start_of(&case, args.resume, quiet)? {
            Start::Keep if !quiet => eprintln!("seed {seed}: finished earlier, kept"),
            Start::Keep => {}
            s => todo.push((case, s == Start::Resume)),
        }
    }
    if !quiet {
        let (first, last) = (seeds[0], seeds[seeds.len() - 1]);
        let what = match todo.len() {
            0 => "all finished".to_string(),
            k => format!("{k} to run, {} at a time", jobs.min(k)),
        };
        eprintln!(
            "{n} replicas (seeds {first} … {last}) into {}: {what}",
            out.display()
        );
    }
    let results = run_all(&todo, jobs, quiet);
    if results
        .iter()
        .any(|r| matches!(r.1, Err(Failure::Interrupted)))
    {
        if !quiet {
            eprintln!("interrupted: continue with the same command and --resume");
        }
        return Err(Failure::Interrupted);
    }
    let failed: Vec<u64> = results
        .iter()
        .filter(|r| r.1.is_err())
        .map(|r| r.0)
        .collect();
    let finished = seeds.len() - failed.len();
    let all_invalid = results.iter().all(|r| matches!(r.1, Err(Failure::Case(_))));
    if finished == 0 && all_invalid {
        if let Some((_, Err(e))) = results.into_iter().next() {
            return Err(e);
        }
    }
    if finished > 0 {
        let e = crate::ensemble::collect(&out, None)?;
        super::ensemble::write(&out, super::ensemble::NAME, &e, None)?;
        if !quiet {
            super::ensemble::print(&out, super::ensemble::NAME, &e);
        }
    }
    if failed.is_empty() {
        return Ok(());
    }
    let list: Vec<String> = failed.iter().map(u64::to_string).collect();
    let msg = format!(
        "{} of {n} replicas failed: seed {} (see above; the others are in {})",
        failed.len(),
        list.join(", "),
        out.display()
    );
    Err(RunError::Other(msg).into())
}

/// Runs the replicas of `todo` (case, whether it resumes) on `jobs` workers, each taking the
/// next replica when it is free; after an interruption none starts. Returns (seed, outcome)
/// sorted by seed.
fn run_all(todo: &[(Case, bool)], jobs: usize, quiet: bool) -> Vec<(u64, Result<(), Failure>)> {
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let results = Mutex::new(Vec::new());
    // one job shows the run's own progress; several would garble it: one line per replica then
    let inner_quiet = quiet || jobs > 1;
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= todo.len() || stop.load(Ordering::SeqCst) {
                    break;
                }
                let (case, resume) = &todo[i];
                let seed = case.run.seed;
                if !quiet {
                    let how = if *resume { "resuming" } else { "running" };
                    eprintln!("seed {seed}: {how} into {}", case.run.output.display());
                }
                let t0 = Instant::now();
                let r = run_one(case, *resume, inner_quiet);
                match &r {
                    Ok(()) if !quiet => {
                        eprintln!("seed {seed}: done in {:.1} s", t0.elapsed().as_secs_f64())
                    }
                    Ok(()) => {}
                    Err(Failure::Interrupted) => stop.store(true, Ordering::SeqCst),
                    Err(e) => eprintln!("seed {seed} failed: {e}"),
                }
                results
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .push((seed, r));
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    results.sort_by_key(|r| r.0);
    results
}
