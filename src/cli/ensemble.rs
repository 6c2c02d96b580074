//! `fdem ensemble OUT`: collect the replica folders under `OUT` ([`crate::ensemble::collect`])
//! into `OUT/ensemble.json` and `OUT/ensemble.csv` (or `--name`), and print each quantity's
//! mean ± SE; `--modulus-window` and `--modulus-from` refit the modulus under another protocol.

use crate::ensemble::{self, refit, Ensemble, Protocol};
use crate::error::{Failure, RunError};
use crate::io::atomic;
use clap::Args;
use std::path::{Path, PathBuf};

/// The stem of the files written into the ensemble folder: `ensemble.json`, `ensemble.csv`.
pub const NAME: &str = "ensemble";

/// `fdem ensemble`'s arguments.
#[derive(Args, Debug)]
pub(crate) struct EnsembleArgs {
    /// The folder whose subfolders hold the replicas' summary.json
    pub dir: PathBuf,
    /// Refit each replica's modulus over this window of its stress_strain.csv: `auto` or
    /// `E1,E2` (absolute strains, e.g. 0.01,0.025), instead of reading it from summary.json
    #[arg(long, value_name = "WINDOW", value_parser = refit::parse_window)]
    pub modulus_window: Option<crate::case::ModulusWindow>,
    /// Refit each replica's modulus to this wall's stress: `top`, `bottom` or `mean`
    #[arg(long, value_name = "WALL", value_parser = refit::parse_from)]
    pub modulus_from: Option<crate::case::ModulusFrom>,
    /// Write DIR/NAME.json and DIR/NAME.csv (default: ensemble)
    #[arg(long, value_name = "NAME", default_value = NAME, value_parser = file_stem)]
    pub name: String,
    /// Print nothing but errors
    #[arg(long)]
    pub quiet: bool,
}

/// `--name`: a plain file stem (no folder, no extension needed).
fn file_stem(text: &str) -> Result<String, String> {
    let ok = !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
        && !text.starts_with('.');
    ok.then(|| text.to_string()).ok_or_else(|| {
        format!("--name \"{text}\": give a file stem of letters, digits, `_`, `-` and `.` (e.g. ensemble_paper)")
    })
}

/// Collects, writes and (unless `quiet`) prints the ensemble of folder `dir`; with either
/// protocol flag the modulus is refitted (the other flag at its default).
pub fn ensemble(args: &EnsembleArgs) -> Result<(), Failure> {
    let refit = (args.modulus_window.is_some() || args.modulus_from.is_some()).then(|| Protocol {
        window: args.modulus_window.unwrap_or_default(),
        from: args.modulus_from.unwrap_or_default(),
    });
    let e = ensemble::collect(&args.dir, refit)?;
    write(&args.dir, &args.name, &e)?;
    if !args.quiet {
        print(&args.dir, &args.name, &e);
    }
    Ok(())
}

/// Writes `NAME.json`, `NAME.csv`, `NAME_curve.csv` (the mean curve and its band) and
/// `NAME.png` (the curves, the mean and the band) into `dir`, each atomically.
pub(super) fn write(dir: &Path, name: &str, e: &Ensemble) -> Result<(), RunError> {
    let mut json = serde_json::to_string_pretty(&e.to_json())
        .map_err(|err| RunError::Other(format!("cannot encode {name}.json: {err}")))?;
    json.push('\n');
    atomic::write(&dir.join(format!("{name}.json")), json.as_bytes())?;
    atomic::write(&dir.join(format!("{name}.csv")), e.to_csv().as_bytes())?;
    let band = ensemble::band::band(&e.replicas);
    atomic::write(
        &dir.join(format!("{name}_curve.csv")),
        ensemble::band::to_csv(&band).as_bytes(),
    )?;
    let curves: Vec<&[(f64, f64)]> = e.replicas.iter().map(|r| &r.curve[..]).collect();
    let drawn: Vec<(f64, f64, f64)> = band
        .iter()
        .filter_map(|(x, s)| Some((*x, s.mean?, s.se.unwrap_or(0.0))))
        .collect();
    let title = format!("{} replicas: mean ± SE of the stress", e.replicas.len());
    crate::io::plot::band_png(&dir.join(format!("{name}.png")), &title, &curves, &drawn)
}

/// The replicas found and one line per quantity: mean, sd, se and n.
pub(super) fn print(dir: &Path, name: &str, e: &Ensemble) {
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
    if let Some(p) = e.refit {
        println!(
            "modulus refitted from stress_strain.csv: window {:?}, from {:?}",
            p.window, p.from
        );
    }
    println!(
        "wrote {}, {}, {} and {}",
        dir.join(format!("{name}.json")).display(),
        dir.join(format!("{name}.csv")).display(),
        dir.join(format!("{name}_curve.csv")).display(),
        dir.join(format!("{name}.png")).display()
    );
}
