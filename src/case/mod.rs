//! The validated case: SI units, radians, resolved paths and defaults filled in.
//!
//! [`load`] is the only way in: it reads the file ([`load::load_raw`]), applies `--set`, and
//! validates ([`validate::validate`]); everything after it may trust the values. Every default
//! is in [`defaults`] (and in the key table of `docs/case-format.md`, checked against it).

pub mod defaults;
pub mod load;
pub mod raw;
pub mod validate;

use crate::geom::Vec2;
use std::path::{Path, PathBuf};

pub use load::Source;

/// Reads, overrides and validates a case file.
pub fn load(path: &Path, sets: &[String]) -> Result<Case, crate::error::CaseError> {
    let (src, raw) = load::load_raw(path, sets)?;
    validate::validate(src, raw)
}

/// Parses and validates a case held in memory (verification problems, tests); `name` stands in
/// for the file name in messages and relative paths.
pub fn from_text(name: &str, text: &str) -> Result<Case, crate::error::CaseError> {
    let (src, raw) = load::parse_raw(Path::new(name), text, &[])?;
    validate::validate(src, raw)
}

#[derive(Debug, Clone)]
pub struct Case {
    pub source: Source,
    pub run: RunSpec,
    /// Materials in name order.
    pub materials: Vec<Material>,
    pub contact: ContactSpec,
    pub sample: Option<SampleSpec>,
    pub mesh: MeshSpec,
    pub bodies: Vec<BodySpec>,
    pub fracture: Option<FractureSpec>,
    pub solver: SolverSpec,
    pub stages: Vec<Stage>,
    pub output: OutputSpec,
}

#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Used in output file names.
    pub name: String,
    /// Every random draw derives from it.
    pub seed: u64,
    /// Resolved against the case file's folder.
    pub output: PathBuf,
    /// 0 = all cores.
    pub threads: usize,
}

#[derive(Debug, Clone)]
pub struct Material {
    pub name: String,
    /// kg/m³
    pub density: f64,
    /// Young's modulus, Pa
    pub young: f64,
    /// Poisson's ratio
    pub poisson: f64,
    /// viscous coefficient η of σ = ηD, Pa·s
    pub damping: f64,
    /// The 2-D idealisation of the triangles (`docs/theory.md` §1.2).
    pub plane: Plane,
}

/// Plane strain (ε_zz = 0, the default) or plane stress (σ_zz = 0, as in Y2D's triangle).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Plane {
    #[default]
    Strain,
    Stress,
}

impl Material {
    /// Plane-strain Lamé constants (λ, μ).
    pub fn lame(&self) -> (f64, f64) {
        let (e, nu) = (self.young, self.poisson);
        (
            e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            e / (2.0 * (1.0 + nu)),
        )
    }
}

#[derive(Debug, Clone)]
pub struct ContactSpec {
    /// radians (file: degrees)
    pub friction_angle: f64,
    /// radians: pairs with a wall or any kinematic body (default: `friction_angle`)
    pub wall_friction_angle: f64,
    /// Pa
    pub normal_penalty: f64,
    /// Pa (Pa/m² for the y2d model)
    pub tangential_penalty: f64,
    /// how `tangential_penalty` becomes a spring (docs/theory.md §2.4; default fdem's)
    pub tangential_model: crate::contact::TangentialModel,
}

/// A size class: diameters in m, area fraction.
#[derive(Debug, Clone, PartialEq)]
pub struct GradingClass {
    pub d: [f64; 2],
    pub fraction: f64,
}

#[derive(Debug, Clone)]
pub struct SampleSpec {
    pub material: usize,
    pub width: f64,
    pub height: f64,
    pub porosity: f64,
    pub sides: (u32, u32),
    pub min_ellipticity: f64,
    pub angle_jitter: f64,
    pub shrink: f64,
    pub max_trials: u64,
    /// As given (classes, or a curve turned into classes), before `d_min_cut`.
    pub grading: Vec<GradingClass>,
    /// Fines below this diameter are removed and their area given to the other classes.
    pub d_min_cut: f64,
    pub wall_thickness: f64,
    /// Generate the container walls.
    pub walls: bool,
}

#[derive(Debug, Clone)]
pub struct MeshSpec {
    /// Target triangle edge as a fraction of a particle's diameter.
    pub element_size: f64,
    /// Degrees.
    pub min_angle: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Motion {
    Free,
    Fixed,
    /// All nodes move with this velocity.
    Velocity(Vec2),
    /// A kinematic wall moving normal to itself to hold `stress` (Pa, compression positive) on
    /// the bodies it touches, at most `max_velocity` (m/s) fast (`docs/theory.md` §9).
    Servo {
        stress: f64,
        max_velocity: f64,
    },
}

#[derive(Debug, Clone)]
pub struct BodySpec {
    pub name: String,
    pub material: usize,
    /// Counter-clockwise, simple.
    pub polygon: Vec<Vec2>,
    pub velocity: Vec2,
    pub motion: Motion,
    /// Absolute target edge (m); `None`: `mesh.element_size` × the body's diameter.
    pub element_size: Option<f64>,
}

#[derive(Debug, Clone)]
pub struct FractureSpec {
    pub tensile_strength: f64,
    pub cohesion: f64,
    /// radians
    pub internal_friction_angle: f64,
    pub fracture_energy_i: f64,
    pub fracture_energy_ii: f64,
    /// Pa.
    pub joint_penalty: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    Auto,
    Fixed(f64),
}

#[derive(Debug, Clone)]
pub struct SolverSpec {
    pub time_step: TimeStep,
    pub safety: f64,
    pub check_every: u64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum StageKind {
    Settle {
        until_max_overlap: f64,
    },
    Relax {
        until_kinetic_ratio: f64,
        /// Also require the unbalanced-force ratio below this (`docs/theory.md` §8); `None`: the
        /// kinetic-energy criterion alone.
        until_force_ratio: Option<f64>,
        /// Seat the top platen and drive it by servo towards this stress (Pa) while the sample
        /// relaxes, instead of lifting it clear (`docs/theory.md` §9); `None`: lifted clear.
        seating_stress: Option<f64>,
    },
    Compress {
        platen_velocity: f64,
        until_strain: f64,
        /// The strain window of the modulus fit (`docs/theory.md` §8).
        modulus_window: ModulusWindow,
        /// The wall whose stress the modulus is read from.
        modulus_from: ModulusFrom,
    },
    Dynamic {
        duration: Option<f64>,
    },
    /// The biaxial test: isotropic servo consolidation to `confining_stress`, then the top
    /// platen at `platen_velocity` down while the side walls hold it, until `until_strain`.
    Biaxial {
        confining_stress: f64,
        platen_velocity: f64,
        until_strain: f64,
    },
}

impl StageKind {
    pub fn word(&self) -> &'static str {
        match self {
            StageKind::Settle { .. } => "settle",
            StageKind::Relax { .. } => "relax",
            StageKind::Compress { .. } => "compress",
            StageKind::Dynamic { .. } => "dynamic",
            StageKind::Biaxial { .. } => "biaxial",
        }
    }
}

#[derive(Debug, Clone)]
pub struct Stage {
    pub name: String,
    pub kind: StageKind,
    pub gravity: Vec2,
    pub velocity_reset_every: u64,
    /// Kinetic damping (dynamic relaxation, docs/theory.md §5.4): all velocities are zeroed whenever
    /// the total kinetic energy passes a peak. Settle and relax stages only.
    pub kinetic_damping: bool,
    /// Local non-viscous damping α in [0, 1) (Cundall's, as in PFC) for quasi-static stages.
    pub local_damping: f64,
    /// Inertial mass scaling κ ≥ 1: masses × κ and viscosity × √κ (damping ratios
    /// kept), gravity keeps the true weight, the time step grows by √κ: the true-mass stage at a
    /// √κ faster loading. For quasi-static stages only; check its effect (`docs/validation/quasi_static.md`).
    pub mass_scaling: f64,
    /// Selective mass scaling q in [0, 0.5] (0 = none): the time step is set by the triangle at quantile q of the triangles' limits,
    /// and those below it get just the extra density that makes them stable at it (weights stay
    /// true). Quasi-static stages only.
    pub selective_mass_scaling: f64,
    /// The stage's own safety factor on the critical time step (key `safety`, an fdem
    /// extension of the contract), replacing `solver.safety` for this stage; `None`: the
    /// solver's. Only with `time_step = "auto"`.
    pub safety: Option<f64>,
    /// Coulomb friction between bodies in this stage.
    pub friction: bool,
    pub max_steps: u64,
    pub record_every: u64,
    /// Settle stages: steps over which the particles grow from shrunken to inflated size (the
    /// fastest growth: it pauses while overlaps are deep; 0 = inflate at once, as the paper
    /// does). `None` for other kinds.
    pub inflation_steps: Option<u64>,
    /// Per-body motion overrides (body name, motion), in name order.
    pub motion: Vec<(String, Motion)>,
}

#[derive(Debug, Clone)]
pub struct OutputSpec {
    pub frame_every: f64,
    pub fields: Vec<String>,
    pub body_history: Vec<String>,
    pub energy_every: u64,
    pub checkpoint_every: u64,
}

/// The output fields a user may ask for.
pub const FIELDS: [&str; 6] = [
    "stress",
    "principal",
    "velocity",
    "displacement",
    "particle",
    "broken",
];
/// Names of the container walls; the compress stage needs all four.
pub const WALLS: [&str; 4] = ["bottom", "left", "right", "top"];

/// The strain window a compress stage fits its modulus over (`modulus_window`).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModulusWindow {
    /// The points whose stress is at least 30 % of the peak (the default).
    #[default]
    Auto,
    /// Absolute strains `[e1, e2]`.
    Strain([f64; 2]),
}

/// Which wall's stress a compress stage fits its modulus to (`modulus_from`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModulusFrom {
    /// The top platen (the default; the paper's convention).
    #[default]
    Top,
    /// The bottom wall.
    Bottom,
    /// The mean of the top and bottom walls.
    Mean,
}
