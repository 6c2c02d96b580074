//! `summary.json`: the head every command writes, and the atomic write of the whole.

use super::atomic;
use crate::case::Case;
use crate::error::RunError;
use crate::scene::Scene;
use serde_json::{json, Value};

/// The summary fields every command writes: version, case, counts and the sample section.
pub fn head(case: &Case, scene: &Scene) -> Value {
    let sample = scene.sample.as_ref().map(|s| {
        json!({
            "porosity_target": s.porosity_target,
            "porosity_achieved": s.porosity_achieved,
            "n0": s.n0,
            "lambda": s.lambda,
            "omega": s.omega,
            "grading": s.classes.iter().map(|c| json!({
                "d": c.d, "fraction_target": c.fraction_target,
                "fraction_achieved": c.fraction_achieved, "particles": c.count,
            })).collect::<Vec<_>>(),
        })
    });
    json!({
        "fdem_version": env!("CARGO_PKG_VERSION"),
        "case": case.source.file.display().to_string(),
        "name": case.run.name,
        "seed": case.run.seed,
        "threads": case.run.threads,
        "particles": scene.sample.as_ref().map_or(0, |s| s.particles),
        "bodies": scene.bodies.len(),
        "triangles": scene.triangles(),
        "nodes": scene.nodes(),
        "joints": 0,
        "sample": sample,
        "stages": [],
    })
}

pub fn write(case: &Case, summary: &Value) -> Result<(), RunError> {
    let mut text =
        serde_json::to_string_pretty(summary).map_err(|e| RunError::Other(e.to_string()))?;
    text.push('\n');
    atomic::write(&case.run.output.join("summary.json"), text.as_bytes())
}
