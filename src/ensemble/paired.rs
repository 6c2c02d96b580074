//! Paired differences between two ensembles of the same seeds (`fdem ensemble DIR --paired-with
//! BASELINE`): a factor's effect measured packing by packing, as `docs/replicas.md` §3.2 asks
//! for whenever two settings are compared.
//!
//! For each seed that both ensembles hold, the difference $d_s = x_s - b_s$ of every quantity
//! ($x$ this ensemble's value, $b$ the baseline's); the effect is the [`Stat`] of the $d_s$:
//! mean, sd and standard error $\mathrm{sd}/\sqrt n$ over the $n$ paired seeds. A packing's own
//! stiffness is common to both values and cancels, so the paired SE is usually far below the SE
//! of either ensemble. Seeds in only one ensemble are listed and left out.

use super::{insert_values, num_opt, push_stat_rows, quantities, stats_json, Ensemble, Stat};
use serde_json::{json, Map, Value};
use std::path::Path;

/// The paired differences of two ensembles.
#[derive(Debug, Clone, PartialEq)]
pub struct Paired {
    /// Per paired seed (ascending), one difference per entry of [`quantities`] (`None` where
    /// either value is absent).
    pub rows: Vec<(u64, Vec<Option<f64>>)>,
    /// Seeds only this ensemble holds, and seeds only the baseline holds.
    pub unpaired: (Vec<u64>, Vec<u64>),
    /// Each quantity's statistics over the paired differences (in [`quantities`] order).
    pub stats: Vec<(&'static str, Stat)>,
}

/// Pairs `this` with `baseline` by seed; `Err` (a message) when no seed is in both.
pub fn pair(this: &Ensemble, baseline: &Ensemble) -> Result<Paired, String> {
    let mut rows: Vec<(u64, Vec<Option<f64>>)> = Vec::new();
    let mut only_this = Vec::new();
    for r in &this.replicas {
        match baseline.replicas.iter().find(|b| b.seed == r.seed) {
            Some(b) => {
                let d = r.values.iter().zip(&b.values);
                rows.push((r.seed, d.map(|(x, y)| Some((*x)? - (*y)?)).collect()));
            }
            None => only_this.push(r.seed),
        }
    }
    let only_base: Vec<u64> = baseline
        .replicas
        .iter()
        .map(|b| b.seed)
        .filter(|s| !this.replicas.iter().any(|r| r.seed == *s))
        .collect();
    if rows.is_empty() {
        return Err(format!(
            "no seed is in both ensembles (this one: {}; the baseline: {}): a paired difference \
             needs the same seeds run with both settings",
            seeds_text(&only_this),
            seeds_text(&only_base)
        ));
    }
    let stats = quantities()
        .into_iter()
        .enumerate()
        .map(|(i, q)| (q, Stat::of(rows.iter().map(|r| r.1[i]))))
        .collect();
    Ok(Paired {
        rows,
        unpaired: (only_this, only_base),
        stats,
    })
}

fn seeds_text(s: &[u64]) -> String {
    if s.is_empty() {
        return "none".into();
    }
    let v: Vec<String> = s.iter().map(u64::to_string).collect();
    v.join(", ")
}

impl Paired {
    /// The `"paired"` object of `NAME.json`: the baseline folder, the paired and unpaired seeds,
    /// the differences per seed and their statistics, keyed by quantity.
    pub fn to_json(&self, baseline: &Path) -> Value {
        let rows: Vec<Value> = self
            .rows
            .iter()
            .map(|(seed, d)| {
                let mut o = Map::new();
                o.insert("seed".into(), json!(seed));
                insert_values(&mut o, d);
                Value::Object(o)
            })
            .collect();
        let stats = stats_json(&self.stats);
        json!({
            "baseline": baseline.display().to_string(),
            "difference": "this ensemble minus the baseline, seed by seed",
            "seeds": self.rows.iter().map(|r| r.0).collect::<Vec<_>>(),
            "only_here": self.unpaired.0,
            "only_in_baseline": self.unpaired.1,
            "differences": rows,
            "statistics": stats,
        })
    }

    /// `NAME_paired.csv`: a header `seed,QUANTITY…`, one row of differences per paired seed, then
    /// the rows `mean`, `sd`, `se` and `n` (as `ensemble.csv`).
    pub fn to_csv(&self) -> String {
        let mut out = String::from("seed");
        for q in quantities() {
            out.push(',');
            out.push_str(q);
        }
        out.push('\n');
        for (seed, d) in &self.rows {
            out.push_str(&seed.to_string());
            for v in d {
                out.push(',');
                out.push_str(&num_opt(*v));
            }
            out.push('\n');
        }
        push_stat_rows(&mut out, &self.stats, "");
        out
    }
}
