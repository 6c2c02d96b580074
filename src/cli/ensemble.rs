//! `fdem ensemble OUT`: collect the replica folders under `OUT` ([`crate::ensemble::collect`])
//! into `OUT/ensemble.json` and `OUT/ensemble.csv` (or `--name`), and print each quantity's
//! mean ± SE; `--modulus-window` and `--modulus-from` refit the modulus under another protocol.

use crate::case::ModulusFrom;
use crate::ensemble::paired::{self, Paired};
use crate::ensemble::{self, refit, Ensemble, Protocol};
use crate::error::{CaseError, Failure, RunError};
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
    /// Pair these replicas by seed with those of BASELINE (another ensemble folder, read under
    /// the same protocol): write NAME_paired.csv with the differences (this minus baseline) and
    /// their mean ± SE, and add them to NAME.json
    #[arg(long, value_name = "BASELINE")]
    pub paired_with: Option<PathBuf>,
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
    let paired = match &args.paired_with {
        Some(base) => {
            let b = ensemble::collect(base, refit)?;
            let p = paired::pair(&e, &b).map_err(|m| CaseError {
                file: Some(base.clone()),
                ..CaseError::new(m)
            })?;
            Some((base.as_path(), p))
        }
        None => None,
    };
    let pairs = paired.as_ref().map(|(b, p)| (*b, p));
    write(&args.dir, &args.name, &e, pairs)?;
    if !args.quiet {
        print(&args.dir, &args.name, &e);
        if let Some((base, p)) = pairs {
            print_paired(&args.dir, &args.name, base, p);
        }
    }
    Ok(())
}

/// Writes `NAME.json`, `NAME.csv`, `NAME_curve.csv` (the mean curve and its band) and
/// `NAME.png` (the curves, the mean and the band) into `dir`, each atomically; with `paired`
/// (the baseline folder and the differences) also `NAME_paired.csv`, and `"paired"` in the JSON.
pub(super) fn write(
    dir: &Path,
    name: &str,
    e: &Ensemble,
    paired: Option<(&Path, &Paired)>,
) -> Result<(), RunError> {
    let mut value = e.to_json();
    if let Some((base, p)) = paired {
        value["paired"] = p.to_json(base);
        atomic::write(
            &dir.join(format!("{name}_paired.csv")),
            p.to_csv().as_bytes(),
        )?;
    }
    let mut json = serde_json::to_string_pretty(&value)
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
    let wall = match e.refit.map(|p| p.from).unwrap_or_default() {
        ModulusFrom::Top => "top platen",
        ModulusFrom::Bottom => "bottom wall",
        ModulusFrom::Mean => "mean of top and bottom",
    };
    let png = dir.join(format!("{name}.png"));
    crate::io::plot::band_png(&png, &title, wall, &curves, &drawn)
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
    print_stats(&e.stats);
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

/// The paired differences: one line per quantity with its mean, sd, se and n over the seeds.
fn print_paired(dir: &Path, name: &str, base: &Path, p: &Paired) {
    let seeds: Vec<String> = p.rows.iter().map(|r| r.0.to_string()).collect();
    println!(
        "paired with {} by seed ({}): this minus the baseline",
        base.display(),
        seeds.join(", ")
    );
    for (label, s) in [("here", &p.unpaired.0), ("in the baseline", &p.unpaired.1)] {
        if !s.is_empty() {
            let v: Vec<String> = s.iter().map(u64::to_string).collect();
            println!("unpaired, only {label}: {}", v.join(", "));
        }
    }
    print_stats(&p.stats);
    println!("wrote {}", dir.join(format!("{name}_paired.csv")).display());
}

/// One line per quantity: mean, sd, se and n.
fn print_stats(stats: &[(&str, ensemble::Stat)]) {
    let num = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |x| format!("{x:.4e}"));
    println!(
        "{:<20} {:>12} {:>12} {:>12} {:>3}",
        "quantity", "mean", "sd", "se", "n"
    );
    for (q, s) in stats {
        println!(
            "{:<20} {:>12} {:>12} {:>12} {:>3}",
            q,
            num(s.mean),
            num(s.sd),
            num(s.se),
            s.n
        );
    }
}
