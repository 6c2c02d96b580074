//! `summary.json`, typed: the head every command writes ([`Summary::head`]), one
//! [`StageSummary`] per stage, and the run's results. The keys are the contract's (see
//! `docs/case-format.md`, outputs). The file is written with its keys in alphabetical order at
//! every level (the order `serde_json` gives a map), atomically.

use super::atomic;
use crate::case::Case;
use crate::error::RunError;
use crate::scene::Scene;
use crate::solver::inertia::Selective;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The whole summary.json.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub fdem_version: String,
    /// The case file as given.
    pub case: String,
    pub name: String,
    pub seed: u64,
    pub threads: usize,
    pub particles: usize,
    pub bodies: usize,
    pub triangles: usize,
    pub nodes: usize,
    pub joints: usize,
    pub sample: Option<SampleSummary>,
    pub stages: Vec<StageSummary>,
    /// `fdem generate`: wall seconds of the generation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub generate_wall_seconds: Option<f64>,
    /// `fdem run`: wall seconds of the whole run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub total_wall_seconds: Option<f64>,
    /// The failure that ended the run, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Breakage measures (only with `[fracture]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fracture: Option<Value>,
    /// The last compress stage's modulus (present, possibly null, when there is one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub constrained_modulus: Option<Option<f64>>,
    /// The last compress stage's K0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k0: Option<f64>,
}

/// The generated sample.
#[derive(Debug, Clone, Serialize)]
pub struct SampleSummary {
    pub porosity_target: f64,
    pub porosity_achieved: f64,
    pub n0: f64,
    pub lambda: f64,
    pub omega: f64,
    pub grading: Vec<ClassSummary>,
}

/// One grading class of the generated sample.
#[derive(Debug, Clone, Serialize)]
pub struct ClassSummary {
    pub d: [f64; 2],
    pub fraction_target: f64,
    pub fraction_achieved: f64,
    pub particles: usize,
}

/// Wall seconds by phase of the step.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct PhaseSeconds {
    pub element: f64,
    pub detection: f64,
    pub contact: f64,
    pub integration: f64,
    /// Only with `[fracture]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint: Option<f64>,
}

/// One entry of `stages`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StageSummary {
    pub name: String,
    pub kind: String,
    pub steps: u64,
    pub time_step: f64,
    pub sim_time: f64,
    pub wall_seconds: f64,
    pub element_steps_per_second: f64,
    pub ended_by: String,
    pub mass_scaling: f64,
    pub selective_mass_scaling: Option<Selective>,
    pub phase_seconds: PhaseSeconds,
    pub contact_pairs: usize,
    pub detections: u64,
    /// Under kinetic damping: the number of velocity resets.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kinetic_damping_resets: Option<u64>,
    /// With `[fracture]`: joints broken so far.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joints_broken: Option<usize>,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub settle: Option<SettleSummary>,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub compress: Option<CompressSummary>,
}

/// A settle stage's packing.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SettleSummary {
    pub max_relative_overlap: f64,
    pub overlap_area_fraction: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub porosity_settled: Option<f64>,
}

/// A compress stage's results.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CompressSummary {
    pub constrained_modulus: Option<f64>,
    pub modulus_strain_range: Option<[f64; 2]>,
    pub k0: f64,
    pub final_stress: f64,
    pub final_lateral_stress: f64,
    pub final_strain: f64,
}

impl Summary {
    /// The fields every command writes: version, case, counts and the sample section.
    pub fn head(case: &Case, scene: &Scene) -> Summary {
        let sample = scene.sample.as_ref().map(|s| SampleSummary {
            porosity_target: s.porosity_target,
            porosity_achieved: s.porosity_achieved,
            n0: s.n0,
            lambda: s.lambda,
            omega: s.omega,
            grading: s
                .classes
                .iter()
                .map(|c| ClassSummary {
                    d: c.d,
                    fraction_target: c.fraction_target,
                    fraction_achieved: c.fraction_achieved,
                    particles: c.count,
                })
                .collect(),
        });
        Summary {
            fdem_version: env!("CARGO_PKG_VERSION").to_string(),
            case: case.source.file.display().to_string(),
            name: case.run.name.clone(),
            seed: case.run.seed,
            threads: case.run.threads,
            particles: scene.sample.as_ref().map_or(0, |s| s.particles),
            bodies: scene.bodies.len(),
            triangles: scene.triangles(),
            nodes: scene.nodes(),
            joints: 0,
            sample,
            stages: Vec::new(),
            generate_wall_seconds: None,
            total_wall_seconds: None,
            error: None,
            fracture: None,
            constrained_modulus: None,
            k0: None,
        }
    }

    /// Writes `summary.json` into the case's output folder (keys sorted at every level).
    pub fn write(&self, case: &Case) -> Result<(), RunError> {
        let value = serde_json::to_value(self).map_err(|e| RunError::Other(e.to_string()))?;
        let mut text =
            serde_json::to_string_pretty(&value).map_err(|e| RunError::Other(e.to_string()))?;
        text.push('\n');
        atomic::write(&case.run.output.join("summary.json"), text.as_bytes())
    }
}
