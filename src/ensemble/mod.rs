//! Ensembles of replicas: the same case run with several seeds, each into its own folder
//! (`fdem run CASE --replicas N` writes `OUT/seed_NNNN/`; a cluster array job may write any
//! names). [`collect`] reads every subfolder of `OUT` that holds a `summary.json` and gathers, per
//! replica, the quantities of [`quantities`]; [`Ensemble::to_json`] and [`Ensemble::to_csv`]
//! give the texts of `ensemble.json` and `ensemble.csv` with each quantity's [`Stat`].
//! Nothing here writes a file. See `docs/replicas.md`.

pub mod band;
pub mod curve;
pub mod paired;
pub mod refit;
pub mod stats;

pub use refit::Protocol;

pub use stats::Stat;

use crate::error::{CaseError, Origin};
use serde_json::{json, Map, Value};
use std::path::Path;

/// The quantities read from the compress stage's summary (the last compress stage), by their
/// `summary.json` names. Any of them may be absent (an older summary, no compress stage, an
/// undefined fit): the replica then has no value for it.
pub const COMPRESS_KEYS: [&str; 4] = [
    "constrained_modulus",
    "secant_modulus",
    "k0",
    "k0_incremental",
];

/// Every per-replica quantity, in the column order of `ensemble.csv`: `porosity` (the settled
/// porosity `porosity_settled` of the last settle stage, else `sample.porosity_achieved`), the
/// [`COMPRESS_KEYS`], then the stress at each of [`curve::STRAINS`].
pub fn quantities() -> Vec<&'static str> {
    let mut q = vec!["porosity"];
    q.extend(COMPRESS_KEYS);
    q.extend(curve::STRAINS.iter().map(|s| s.1));
    q
}

/// One finished replica.
#[derive(Debug, Clone, PartialEq)]
pub struct Replica {
    pub seed: u64,
    /// The subfolder's name (relative to the ensemble folder).
    pub folder: String,
    /// One value per entry of [`quantities`]; `None` where the replica lacks it.
    pub values: Vec<Option<f64>>,
    /// The (strain, top platen stress) rows of its `stress_strain.csv`; empty without one.
    pub curve: Vec<(f64, f64)>,
}

/// A subfolder with a `summary.json` that is not a finished replica, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Skipped {
    pub folder: String,
    pub reason: String,
}

/// The collected replicas (sorted by seed), the skipped folders (sorted by name) and each
/// quantity's statistics (in [`quantities`] order).
#[derive(Debug, Clone, PartialEq)]
pub struct Ensemble {
    pub replicas: Vec<Replica>,
    pub skipped: Vec<Skipped>,
    pub stats: Vec<(&'static str, Stat)>,
    /// The protocol the compress quantities were refitted under, if any ([`refit`]).
    pub refit: Option<Protocol>,
}

/// Reads every direct subfolder of `dir` that holds a `summary.json`. A summary with an `error`
/// (a failed or interrupted run) or without a seed is skipped, with the reason. Fails (exit 2) when
/// `dir` is not a folder, when no finished replica is found, when two folders hold the same seed,
/// or when a `stress_strain.csv` is malformed (the error names its file and line). With `refit`,
/// each replica's `constrained_modulus`, `secant_modulus` and `k0_incremental` are fitted again
/// from its `stress_strain.csv` under that protocol ([`refit`]); a replica with more than one
/// compress stage (whose rows share the file) is then refused.
pub fn collect(dir: &Path, refit: Option<Protocol>) -> Result<Ensemble, CaseError> {
    let fail = |file: &Path, message: String| CaseError {
        file: Some(file.to_path_buf()),
        ..CaseError::new(message)
    };
    let entries = std::fs::read_dir(dir)
        .map_err(|e| fail(dir, format!("cannot read the ensemble folder: {e}")))?;
    let mut folders: Vec<(String, std::path::PathBuf)> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.join("summary.json").is_file())
        .map(|p| {
            (
                p.file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned(),
                p,
            )
        })
        .collect();
    folders.sort();
    let (mut replicas, mut skipped) = (Vec::new(), Vec::new());
    for (name, path) in &folders {
        match read_replica(name, path, refit)? {
            Ok(r) => replicas.push(r),
            Err(reason) => skipped.push(Skipped {
                folder: name.clone(),
                reason,
            }),
        }
    }
    replicas.sort_by(|a: &Replica, b| a.seed.cmp(&b.seed).then(a.folder.cmp(&b.folder)));
    if let Some(w) = replicas.windows(2).find(|w| w[0].seed == w[1].seed) {
        let msg = format!(
            "seed {} is in two folders, {} and {}: each seed may be counted once",
            w[0].seed, w[0].folder, w[1].folder
        );
        return Err(fail(dir, msg));
    }
    if replicas.is_empty() {
        let msg = if skipped.is_empty() {
            "the folder holds no replica: no subfolder has a summary.json (write one with `fdem run CASE \
             --replicas N --output FOLDER`, or one `fdem run CASE --set run.seed=S --output \
             FOLDER/seed_NNNN` per seed)"
                .to_string()
        } else {
            let list: Vec<String> = skipped
                .iter()
                .map(|s| format!("{} ({})", s.folder, s.reason))
                .collect();
            format!("the folder holds no finished replica: {}", list.join("; "))
        };
        return Err(fail(dir, msg));
    }
    let stats = quantities()
        .into_iter()
        .enumerate()
        .map(|(i, q)| (q, Stat::of(replicas.iter().map(|r| r.values[i]))))
        .collect();
    Ok(Ensemble {
        replicas,
        skipped,
        stats,
        refit,
    })
}

/// One subfolder: `Ok(Ok(replica))`, `Ok(Err(why it is skipped))`, or an error that stops the
/// collection (a malformed `stress_strain.csv`).
fn read_replica(
    name: &str,
    path: &Path,
    refit: Option<Protocol>,
) -> Result<Result<Replica, String>, CaseError> {
    let file = path.join("summary.json");
    let text = match std::fs::read_to_string(&file) {
        Ok(t) => t,
        Err(e) => return Ok(Err(format!("cannot read summary.json: {e}"))),
    };
    let s: Value = match serde_json::from_str(&text) {
        Ok(v) => v,
        Err(e) => return Ok(Err(format!("summary.json is not valid JSON: {e}"))),
    };
    if let Some(e) = s.get("error").filter(|e| !e.is_null()) {
        let e = e.as_str().map_or_else(|| e.to_string(), str::to_string);
        return Ok(Err(format!("the run did not finish: {e}")));
    }
    let Some(seed) = s["seed"].as_u64() else {
        return Ok(Err("summary.json has no seed".to_string()));
    };
    let stages = s["stages"].as_array().map(Vec::as_slice).unwrap_or(&[]);
    let last = |kind: &str| stages.iter().rev().find(|st| st["kind"] == kind);
    let porosity = last("settle")
        .and_then(|st| st["porosity_settled"].as_f64())
        .or_else(|| s["sample"]["porosity_achieved"].as_f64());
    let compress = last("compress");
    let mut values = vec![porosity];
    for k in COMPRESS_KEYS {
        let v = compress.and_then(|st| st.get(k)).or_else(|| s.get(k));
        values.push(v.and_then(Value::as_f64));
    }
    let csv = path.join("stress_strain.csv");
    let at_line = |(line, message): (usize, String)| CaseError {
        file: Some(csv.clone()),
        origin: Origin::File { line, col: 1 },
        ..CaseError::new(message)
    };
    let text = std::fs::read_to_string(&csv).ok();
    let compress = stages.iter().filter(|st| st["kind"] == "compress").count();
    if refit.is_some() && compress > 1 {
        return Err(CaseError {
            file: Some(csv.clone()),
            ..CaseError::new(format!(
                "cannot refit the modulus of {name}: it has {compress} compress stages, whose rows share stress_strain.csv"
            ))
        });
    }
    // one parse serves the refit and the curve of the refitted wall
    let rows = match (&text, refit) {
        (Some(t), Some(_)) if compress == 1 => Some(refit::rows(t).map_err(at_line)?),
        _ => None,
    };
    let points = match (&rows, refit, &text) {
        (Some(rows), Some(p), _) => refit::wall_curve(rows, p),
        (_, _, Some(t)) => curve::parse(t).map_err(at_line)?,
        _ => Vec::new(),
    };
    if let Some(p) = refit {
        let fitted = rows.as_deref().map_or([None; 3], |r| refit::refit(r, p));
        let names = quantities();
        for (key, v) in refit::REFITTED.into_iter().zip(fitted) {
            let i = names.iter().position(|q| *q == key);
            values[i.expect("every refitted quantity is a compress quantity")] = v;
        }
    }
    values.extend(
        curve::STRAINS
            .iter()
            .map(|&(e, _)| curve::stress_at(&points, e)),
    );
    Ok(Ok(Replica {
        seed,
        folder: name.to_string(),
        values,
        curve: points,
    }))
}

impl Ensemble {
    /// The statistics of one quantity by its name.
    #[cfg(test)]
    pub fn stat(&self, quantity: &str) -> Option<&Stat> {
        self.stats.iter().find(|s| s.0 == quantity).map(|s| &s.1)
    }

    /// `ensemble.json`: the strains of the stress columns, the replicas (by seed) with their
    /// quantities (`null` where absent), `statistics` keyed by quantity, and the skipped folders.
    pub fn to_json(&self) -> Value {
        let names = quantities();
        let replicas: Vec<Value> = self
            .replicas
            .iter()
            .map(|r| {
                let mut o = Map::new();
                o.insert("seed".into(), json!(r.seed));
                o.insert("folder".into(), json!(r.folder));
                insert_values(&mut o, &r.values);
                Value::Object(o)
            })
            .collect();
        let statistics = stats_json(&self.stats);
        let skipped: Vec<Value> = self
            .skipped
            .iter()
            .map(|s| json!({ "folder": s.folder, "reason": s.reason }))
            .collect();
        json!({
            "fdem_version": env!("CARGO_PKG_VERSION"),
            "count": self.replicas.len(),
            "quantities": names,
            "strains": curve::STRAINS.iter().map(|s| s.0).collect::<Vec<_>>(),
            "replicas": replicas,
            "statistics": statistics,
            "skipped": skipped,
            "refit": self.refit.map(|p| json!({
                "modulus_window": p.window,
                "modulus_from": p.from,
            })),
        })
    }

    /// `ensemble.csv`: a header `seed,folder,QUANTITY…`, one row per replica (by seed), then four
    /// rows whose `seed` field is `mean`, `sd`, `se` and `n`. Missing values are empty; numbers
    /// are shortest round-trip decimals (as in `stress_strain.csv`).
    pub fn to_csv(&self) -> String {
        let mut out = String::from("seed,folder");
        for q in quantities() {
            out.push(',');
            out.push_str(q);
        }
        out.push('\n');
        for r in &self.replicas {
            out.push_str(&format!("{},{}", r.seed, csv_field(&r.folder)));
            for v in &r.values {
                out.push(',');
                out.push_str(&num_opt(*v));
            }
            out.push('\n');
        }
        push_stat_rows(&mut out, &self.stats, ",");
        out
    }
}

/// Inserts one value per entry of [`quantities`] into `o`, keyed by the quantity (`null` where
/// absent).
pub(crate) fn insert_values(o: &mut Map<String, Value>, values: &[Option<f64>]) {
    for (q, v) in quantities().iter().zip(values) {
        o.insert(q.to_string(), json!(v));
    }
}

/// The statistics keyed by quantity, as the JSON files hold them.
pub(crate) fn stats_json(stats: &[(&str, Stat)]) -> Map<String, Value> {
    stats
        .iter()
        .map(|(q, s)| (q.to_string(), json!(s)))
        .collect()
}

/// The rows `mean`, `sd`, `se` and `n` of a CSV table, one field per quantity after `pad` (the
/// empty fields of the columns before the quantities').
pub(crate) fn push_stat_rows(out: &mut String, stats: &[(&str, Stat)], pad: &str) {
    type Pick = fn(&Stat) -> String;
    let rows: [(&str, Pick); 4] = [
        ("mean", |s| num_opt(s.mean)),
        ("sd", |s| num_opt(s.sd)),
        ("se", |s| num_opt(s.se)),
        ("n", |s| s.n.to_string()),
    ];
    for (label, pick) in rows {
        out.push_str(label);
        out.push_str(pad);
        for (_, s) in stats {
            out.push(',');
            out.push_str(&pick(s));
        }
        out.push('\n');
    }
}

fn num_opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x:e}"))
}

/// A CSV field, quoted where it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests;
