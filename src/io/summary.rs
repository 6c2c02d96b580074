//! `summary.json`, typed: the head every command writes ([`Summary::head`]), one
//! [`StageSummary`] per stage, and the run's results. The keys are the contract's (see
//! `docs/case-format.md`, outputs). The file is written with its keys in alphabetical order at
//! every level (the order `serde_json` gives a map), atomically.

use super::atomic;
use crate::case::{Case, ModulusFrom, ModulusWindow};
use crate::error::RunError;
use crate::scene::Scene;
use crate::solver::inertia::Selective;
use serde::{Deserialize, Serialize};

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
    pub fracture: Option<FractureSummary>,
    /// The last compress stage's modulus (present, possibly null, when there is one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub constrained_modulus: Option<Option<f64>>,
    /// The last compress stage's K0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k0: Option<f64>,
    /// The last compress stage's secant modulus and incremental K0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub secant_modulus: Option<Option<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k0_incremental: Option<Option<f64>>,
    /// The case's time-step warnings (`crate::case::advice`), then every stage's warnings, in
    /// stage order.
    pub warnings: Vec<String>,
    /// `fdem run`: the fingerprint of every setting that shapes the results (the checkpoint's,
    /// seed included); `fdem run --replicas --resume` keeps a finished replica only when its
    /// fingerprint is the case's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub case_fingerprint: Option<String>,
}

/// The breakage measures of a run with `[fracture]` (`fracture` in summary.json; see
/// [`crate::protocol::breakage`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FractureSummary {
    /// Joints of the model.
    pub joints: usize,
    pub broken_joints: usize,
    pub broken_by_mode: BrokenByMode,
    /// Bodies with joints.
    pub breakable_bodies: usize,
    /// Fragments of the breakable bodies after the run.
    pub fragments: usize,
    pub gradation: Gradation,
    /// Hardin's relative breakage $B_r$ on the sieves of `gradation`.
    pub relative_breakage: f64,
}

/// Broken joints by failure mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BrokenByMode {
    #[serde(rename = "I")]
    pub i: usize,
    #[serde(rename = "II")]
    pub ii: usize,
    pub mixed: usize,
}

/// The gradation of the breakable bodies before and of their fragments after the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gradation {
    /// The sieves (m), ascending.
    pub d: Vec<f64>,
    /// Area percentage finer than or equal to each sieve.
    pub passing_before: Vec<f64>,
    pub passing_after: Vec<f64>,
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
    pub relax: Option<RelaxSummary>,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub compress: Option<CompressSummary>,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub biaxial: Option<BiaxialSummary>,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub shear: Option<ShearSummary>,
    /// The servo walls at the stage's end: target and held stress (`docs/theory.md` §9).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo: Option<Vec<ServoHeld>>,
    /// Where the stage created more energy than `protocol::balance::CREATED_LIMIT` of its
    /// budget (`docs/theory.md` §5.7): the warning (also in the top-level `warnings`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_warning: Option<String>,
}

/// One servo wall at the end of a stage.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ServoHeld {
    pub body: String,
    /// Pa, compression positive.
    pub target_stress: f64,
    pub held_stress: f64,
}

/// A biaxial stage's results (`docs/theory.md` §9): stresses in Pa and strains compression
/// positive, angles in degrees; `None` where the shearing phase has no rows to read them from.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BiaxialSummary {
    pub confining_stress: f64,
    /// Steps of the isotropic consolidation (`None`: it did not reach the tolerance).
    pub consolidation_steps: Option<u64>,
    pub peak_q: Option<f64>,
    pub axial_strain_at_peak: Option<f64>,
    /// asin((σ1 − σ3)/(σ1 + σ3)) at the peak of q.
    pub phi_peak: Option<f64>,
    /// The same at the last row.
    pub phi_residual: Option<f64>,
    /// asin(−dε_v/dγ) at the peak, γ = ε1 − ε3 (positive: dilation).
    pub dilatancy_angle: Option<f64>,
    /// Secant modulus at half the peak deviator (Pa).
    pub e50: Option<f64>,
    /// Least-squares dq/dε_a up to the peak: the plane-strain modulus E/(1 − ν²) (Pa).
    pub plane_strain_modulus: Option<f64>,
    /// Least-squares −dε_3/dε_a up to the peak: ν/(1 − ν) in plane strain.
    pub lateral_strain_ratio: Option<f64>,
    /// Young's modulus and Poisson's ratio of plane-strain Hooke's law fitted to the increments
    /// of σ1, σ3, ε_a and ε_3 from the first row to the peak (exact for an elastic sample even
    /// where the servo lets σ3 drift; `docs/theory.md` §9).
    pub young: Option<f64>,
    pub poisson: Option<f64>,
    /// Largest |σ_side − σ3|/σ3 of the side walls over the shearing rows.
    pub max_servo_error: Option<f64>,
}

/// A shear stage's results (`docs/theory.md` §10): stresses in Pa on the current length of the
/// shear plane, displacements in m, angles in degrees; `None` where the shearing phase has no
/// rows to read them from.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ShearSummary {
    /// The target σ_n the platen holds.
    pub normal_stress: f64,
    /// Steps of the consolidation (`None`: it did not reach the tolerance).
    pub consolidation_steps: Option<u64>,
    /// The largest τ/σ_n of the rows, and the shear displacement at it.
    pub peak_stress_ratio: Option<f64>,
    pub shear_displacement_at_peak: Option<f64>,
    /// The mean τ/σ_n of the rows in the last `SHEAR_RESIDUAL_SHARE` of the displacement.
    pub residual_stress_ratio: Option<f64>,
    /// atan of the peak and the residual τ/σ_n.
    pub phi_peak: Option<f64>,
    pub phi_residual: Option<f64>,
    /// The platen's rise at the last row (positive: dilation).
    pub normal_displacement: Option<f64>,
    /// Largest |σ_n − target|/target over the shearing rows.
    pub max_servo_error: Option<f64>,
}

/// A relax stage's end state: how close to equilibrium (`docs/theory.md` §8).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RelaxSummary {
    /// Mean unbalanced nodal force / mean contact force (None with nothing touching).
    pub force_ratio: Option<f64>,
    /// |Σ walls' forces on the sample + its weight| / max(Σ |walls' forces|, |weight|) (None
    /// with neither).
    pub wall_imbalance: Option<f64>,
    /// The container walls' stresses at the end (None without the four walls).
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub walls: Option<WallStresses>,
}

/// The four container walls' stresses (Pa, compression positive): `top_stress` and
/// `bottom_stress` are each wall's vertical force / inner width, `lateral_stress` the side walls'
/// mean normal force / inner height (`docs/theory.md` §8).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct WallStresses {
    pub top_stress: f64,
    pub bottom_stress: f64,
    pub lateral_stress: f64,
}

/// A settle stage's packing.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SettleSummary {
    pub max_relative_overlap: f64,
    pub overlap_area_fraction: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub porosity_settled: Option<f64>,
}

/// A compress stage's results (`docs/theory.md` §8).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CompressSummary {
    /// Least-squares tangent of `modulus_from`'s stress over the window (Pa).
    pub constrained_modulus: Option<f64>,
    /// The strains of the first and last point of the window.
    pub modulus_strain_range: Option<[f64; 2]>,
    /// Lateral / vertical stress at the last row (total, with what packing locked in).
    pub k0: f64,
    pub final_stress: f64,
    pub final_lateral_stress: f64,
    pub final_strain: f64,
    /// Δσ/Δε between the window's first and last point (Pa).
    pub secant_modulus: Option<f64>,
    /// Least-squares slope of lateral against vertical stress over the window: Δσ_h/Δσ_v.
    pub k0_incremental: Option<f64>,
    /// The protocol: which wall, which strain window.
    pub modulus_from: ModulusFrom,
    pub modulus_window: ModulusWindow,
    /// First strain at which the platen stress reaches 1 % of its peak.
    pub seating_strain: Option<f64>,
    /// Largest and median `imbalance` over the window.
    pub max_imbalance: Option<f64>,
    pub median_imbalance: Option<f64>,
    /// The free bodies' weight (N/m, downward positive): static balance reads
    /// `stress + sample_weight / width = bottom_stress + wall_shear`.
    pub sample_weight: f64,
    /// The inner width of the box and the sample height at the stage's start (m).
    pub box_width: f64,
    pub initial_height: f64,
    /// The state the stage started from.
    pub start: CompressStart,
    /// Why these numbers may not be a quasi-static measurement (empty when none).
    pub warnings: Vec<String>,
}

/// The state a compress stage started from (its first row and energies).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CompressStart {
    pub stress: f64,
    pub bottom_stress: f64,
    pub lateral_stress: f64,
    pub imbalance: f64,
    /// Kinetic / (strain + contact) energy.
    pub kinetic_ratio: f64,
    /// The unbalanced-force ratio at the start.
    pub force_ratio: Option<f64>,
    /// |Σ walls' forces on the sample + its weight| / max(Σ |walls' forces|, |weight|).
    pub wall_imbalance: Option<f64>,
    /// How the stage before it ended (`ended_by`), if there was one.
    pub previous_ended_by: Option<String>,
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
            secant_modulus: None,
            k0_incremental: None,
            warnings: Vec::new(),
            case_fingerprint: None,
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
