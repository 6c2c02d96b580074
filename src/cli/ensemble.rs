//! `fdem ensemble OUT`: collect the replica folders under `OUT` ([`crate::ensemble::collect`])
//! into `OUT/ensemble.json` and `OUT/ensemble.csv`, and print each quantity's mean ± SE.

use crate::ensemble::{self, Ensemble};
use crate::error::{Failure, RunError};
use crate::io::atomic;
use std::path::Path;

/// The file names written into the ensemble folder.
pub const JSON: &str = "ensemble.json";
pub const CSV: &str = "ensemble.csv";

/// Collects, writes and (unless `quiet`) prints the ensemble of folder `dir`.
pub fn ensemble(dir: &Path, quiet: bool) -> Result<(), Failure> {
    let e = ensemble::collect(dir)?;
    write(dir, &e)?;
    if !quiet {
        print(dir, &e);
    }
    Ok(())
}

/// Writes `ensemble.json` and `ensemble.csv` into `dir`, each atomically.
pub(super) fn write(dir: &Path, e: &Ensemble) -> Result<(), RunError> {
    let mut json = serde_json::to_string_pretty(&e.to_json())
        .map_err(|err| RunError::Other(format!("cannot encode {JSON}: {err}")))?;
    json.push('\n');
    atomic::write(&dir.join(JSON), json.as_bytes())?;
    atomic::write(&dir.join(CSV), e.to_csv().as_bytes())
}

/// The replicas found and one line per quantity: mean, sd, se and n.
pub(super) fn print(dir: &Path, e: &Ensemble) {
    let seeds: Vec<String> = e.replicas.iter().map(|r| r.seed.to_string()).collect();
    println!(
        "{} replicas in {} (seeds {})",
        e.replicas.len(),
        dir.display(),
        seeds.join(", ")
    );
    for s in &e.skipped {
        println!("skipped {}: {}", s.folder, s.reason);
    }
    let num = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |x| format!("{x:.4e}"));
    println!(
        "{:<20} {:>12} {:>12} {:>12} {:>3}",
        "quantity", "mean", "sd", "se", "n"
    );
    for (q, s) in &e.stats {
        println!(
            "{:<20} {:>12} {:>12} {:>12} {:>3}",
            q,
            num(s.mean),
            num(s.sd),
            num(s.se),
            s.n
        );
    }
    println!(
        "wrote {} and {}",
        dir.join(JSON).display(),
        dir.join(CSV).display()
    );
}
