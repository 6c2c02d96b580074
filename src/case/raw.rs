//! Serde mirror of the case file, one struct per section, `deny_unknown_fields` everywhere so a
//! typo is an error. Every field is optional here; defaults live in `defaults.rs`, ranges in
//! `validate/`.
//! Values whose type depends on their content (`motion`, `time_step`) stay as [`toml::Value`].

use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct RawCase {
    pub run: Option<RawRun>,
    pub materials: Option<BTreeMap<String, RawMaterial>>,
    pub contact: Option<RawContact>,
    pub sample: Option<RawSample>,
    pub mesh: Option<RawMesh>,
    pub body: Option<Vec<RawBody>>,
    pub fracture: Option<RawFracture>,
    pub solver: Option<RawSolver>,
    pub stage: Option<Vec<RawStage>>,
    pub output: Option<RawOutput>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct RawRun {
    pub name: Option<String>,
    pub seed: Option<u64>,
    pub output: Option<String>,
    pub threads: Option<u32>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct RawMaterial {
    pub density: Option<f64>,
    pub young: Option<f64>,
    pub poisson: Option<f64>,
    pub damping: Option<f64>,
    pub plane: Option<String>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct RawContact {
    pub friction_angle: Option<f64>,
    pub wall_friction_angle: Option<f64>,
    pub normal_penalty: Option<f64>,
    pub tangential_penalty: Option<f64>,
    pub tangential_model: Option<String>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct RawSample {
    pub material: Option<String>,
    #[serde(rename = "box")]
    pub box_: Option<Vec<f64>>,
    pub porosity: Option<f64>,
    pub sides: Option<Vec<i64>>,
    pub min_ellipticity: Option<f64>,
    pub angle_jitter: Option<f64>,
    pub shrink: Option<f64>,
    pub max_trials: Option<u64>,
    pub grading: Option<Vec<RawClass>>,
    pub grading_curve: Option<RawCurve>,
    pub d_min_cut: Option<f64>,
    pub wall_thickness: Option<f64>,
    pub walls: Option<bool>,
    pub container: Option<String>,
    pub shear_gap: Option<f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct RawClass {
    pub d: Vec<f64>,
    pub fraction: f64,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct RawCurve {
    pub d: Vec<f64>,
    pub passing: Vec<f64>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct RawMesh {
    pub element_size: Option<f64>,
    pub min_angle: Option<f64>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct RawBody {
    pub name: Option<String>,
    pub material: Option<String>,
    pub polygon: Option<Vec<Vec<f64>>>,
    pub velocity: Option<Vec<f64>>,
    pub motion: Option<toml::Value>,
    pub element_size: Option<f64>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct RawFracture {
    pub tensile_strength: Option<f64>,
    pub cohesion: Option<f64>,
    pub internal_friction_angle: Option<f64>,
    pub fracture_energy_i: Option<f64>,
    pub fracture_energy_ii: Option<f64>,
    pub joint_penalty: Option<f64>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct RawSolver {
    pub time_step: Option<toml::Value>,
    pub safety: Option<f64>,
    pub check_every: Option<u64>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct RawStage {
    pub name: Option<String>,
    pub kind: Option<String>,
    pub gravity: Option<Vec<f64>>,
    pub velocity_reset_every: Option<u64>,
    pub kinetic_damping: Option<bool>,
    pub max_steps: Option<u64>,
    pub until_max_overlap: Option<f64>,
    pub inflation_steps: Option<u64>,
    pub local_damping: Option<f64>,
    pub mass_scaling: Option<f64>,
    pub selective_mass_scaling: Option<f64>,
    pub safety: Option<f64>,
    pub friction: Option<bool>,
    pub until_kinetic_ratio: Option<f64>,
    pub until_force_ratio: Option<toml::Value>,
    pub seating_stress: Option<f64>,
    pub platen_velocity: Option<f64>,
    pub until_strain: Option<f64>,
    pub confining_stress: Option<f64>,
    pub normal_stress: Option<f64>,
    pub shear_velocity: Option<f64>,
    pub until_displacement: Option<f64>,
    pub modulus_window: Option<toml::Value>,
    pub modulus_from: Option<String>,
    pub record_every: Option<u64>,
    pub duration: Option<f64>,
    pub motion: Option<BTreeMap<String, toml::Value>>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    pub frame_every: Option<f64>,
    pub fields: Option<Vec<String>>,
    pub body_history: Option<Vec<String>>,
    pub energy_every: Option<u64>,
    pub checkpoint_every: Option<u64>,
}
