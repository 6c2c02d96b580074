//! The validated case: SI units, radians, resolved paths and defaults filled in.
//!
//! [`load`] is the only way in: it reads the file (`load::load_raw`), applies `--set`, and
//! validates (`validate::validate`); everything after it may trust the values. Every default
//! is in [`defaults`] (and in the key table of `docs/case-format.md`, checked against it).

pub mod advice;
pub mod defaults;
pub(crate) mod load;
pub(crate) mod raw;
pub(crate) mod validate;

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
    from_text_with(name, text, &[])
}

/// [`from_text`] with `--set KEY=VALUE` overrides applied before validation, as [`load`] applies
/// them to a file.
pub fn from_text_with(
    name: &str,
    text: &str,
    sets: &[String],
) -> Result<Case, crate::error::CaseError> {
    let (src, raw) = load::parse_raw(Path::new(name), text, sets)?;
    validate::validate(src, raw)
}

/// A validated case: every table of the file, in SI units with the defaults filled in
/// (`docs/case-format.md`).
#[derive(Debug, Clone)]
pub struct Case {
    /// The file's text and where its keys are (for messages).
    pub source: Source,
    /// `[run]`.
    pub run: RunSpec,
    /// Materials in name order.
    pub materials: Vec<Material>,
    /// `[contact]`.
    pub contact: ContactSpec,
    /// `[sample]` (`None`: no generated sample).
    pub sample: Option<SampleSpec>,
    /// `[mesh]`.
    pub mesh: MeshSpec,
    /// `[[body]]`, in file order.
    pub bodies: Vec<BodySpec>,
    /// `[fracture]` (`None`: no joints).
    pub fracture: Option<FractureSpec>,
    /// `[solver]`.
    pub solver: SolverSpec,
    /// `[[stage]]`, in run order.
    pub stages: Vec<Stage>,
    /// `[output]`.
    pub output: OutputSpec,
}

/// `[run]`: name, seed, output folder and threads.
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

/// `[materials.NAME]`: an elastic, viscous solid (`docs/theory.md §1.2`).
#[derive(Debug, Clone)]
pub struct Material {
    /// The table's `NAME`.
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
    /// ε_zz = 0.
    #[default]
    Strain,
    /// σ_zz = 0.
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

/// `[contact]`: friction and penalties of the potential contact (`docs/theory.md §2`).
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
    /// Diameter bounds `[d_min, d_max]` (m).
    pub d: [f64; 2],
    /// Area fraction of the solids (–).
    pub fraction: f64,
}

/// `[sample]`: the generated packing of polygons in a box (`docs/theory.md §7`).
#[derive(Debug, Clone)]
pub struct SampleSpec {
    /// Material of the particles and walls (index into [`Case::materials`]).
    pub material: usize,
    /// Box width (m); the lower-left corner is at (0, 0).
    pub width: f64,
    /// Box height (m).
    pub height: f64,
    /// Target porosity n (–).
    pub porosity: f64,
    /// Polygon side counts, inclusive.
    pub sides: (u32, u32),
    /// Least ellipticity e: the ellipses' semi-axes have b/a ≥ e (eq. 6).
    pub min_ellipticity: f64,
    /// δ of eq. 7: the jitter of the vertex angles.
    pub angle_jitter: f64,
    /// ω of eq. 13: the circles are placed shrunk by it.
    pub shrink: f64,
    /// Placement trials per particle before the case is refused.
    pub max_trials: u64,
    /// As given (classes, or a curve turned into classes), before `d_min_cut`.
    pub grading: Vec<GradingClass>,
    /// Fines below this diameter are removed and their area given to the other classes.
    pub d_min_cut: f64,
    /// Thickness of the container walls (m).
    pub wall_thickness: f64,
    /// Generate the container walls.
    pub walls: bool,
    /// Which container the walls form: the box of four walls or the split shear box.
    pub container: Container,
    /// The shear box's gap between its halves, m (`sample.shear_gap`; centred on mid-height).
    pub shear_gap: f64,
}

/// The container a generated sample is placed in (`sample.container`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Container {
    /// Four walls `bottom`, `left`, `right`, `top` (the default).
    #[default]
    Box,
    /// The split box of the direct shear test: `lower` (bottom and both sides up to the gap),
    /// `upper` (both sides above the gap) and the platen `top` (`docs/theory.md` §10).
    ShearBox,
}

impl SampleSpec {
    /// The names of the walls the sample generates (none with `walls = false`).
    pub fn wall_names(&self) -> &'static [&'static str] {
        match (self.walls, self.container) {
            (false, _) => &[],
            (true, Container::Box) => &WALLS,
            (true, Container::ShearBox) => &SHEAR_BOX,
        }
    }
}

/// `[mesh]`: the triangle size and quality of every body.
#[derive(Debug, Clone)]
pub struct MeshSpec {
    /// Target triangle edge as a fraction of a particle's diameter.
    pub element_size: f64,
    /// Degrees.
    pub min_angle: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
/// How a body moves: by Newton's law, not at all, at a prescribed velocity, or as a servo wall.
pub enum Motion {
    /// Integrated under its forces.
    Free,
    /// Held in place.
    Fixed,
    /// All nodes move with this velocity.
    Velocity(Vec2),
    /// A kinematic wall moving normal to itself to hold `stress` (Pa, compression positive) on
    /// the bodies it touches, at most `max_velocity` (m/s) fast (`docs/theory.md` §9).
    Servo {
        /// Target stress (Pa, compression positive).
        stress: f64,
        /// Speed limit (m/s).
        max_velocity: f64,
    },
}

/// `[[body]]`: an explicit polygon body.
#[derive(Debug, Clone)]
pub struct BodySpec {
    /// Unique name (default `body<i>`).
    pub name: String,
    /// Index into [`Case::materials`].
    pub material: usize,
    /// Counter-clockwise, simple.
    pub polygon: Vec<Vec2>,
    /// Initial velocity (m/s).
    pub velocity: Vec2,
    /// The body's own motion (a stage may override it).
    pub motion: Motion,
    /// Absolute target edge (m); `None`: `mesh.element_size` × the body's diameter.
    pub element_size: Option<f64>,
}

/// `[fracture]`: joints on every interior edge of the breakable bodies (`docs/theory.md §4`).
#[derive(Debug, Clone)]
pub struct FractureSpec {
    /// Tensile strength f_t (Pa).
    pub tensile_strength: f64,
    /// Cohesion c (Pa).
    pub cohesion: f64,
    /// radians
    pub internal_friction_angle: f64,
    /// Mode I fracture energy G_I (J/m²).
    pub fracture_energy_i: f64,
    /// Mode II fracture energy G_II (J/m²).
    pub fracture_energy_ii: f64,
    /// Pa.
    pub joint_penalty: f64,
}

/// `solver.time_step`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    /// Safety × the critical step of each stage (`docs/theory.md §5.2`).
    Auto,
    /// This step (s).
    Fixed(f64),
}

/// `[solver]`.
#[derive(Debug, Clone)]
pub struct SolverSpec {
    /// The time step.
    pub time_step: TimeStep,
    /// Auto step = safety × critical step (–).
    pub safety: f64,
    /// Steps between stability checks.
    pub check_every: u64,
}

/// What a stage does, with the keys of its kind.
#[derive(Debug, Clone, PartialEq)]
pub enum StageKind {
    /// Grow the particles to full size and let them settle.
    Settle {
        /// Stop when the deepest overlap / diameter is below this (–).
        until_max_overlap: f64,
    },
    /// Let the packing come to rest.
    Relax {
        /// Stop when the kinetic energy / its peak is below this (–).
        until_kinetic_ratio: f64,
        /// Also require the unbalanced-force ratio below this (`docs/theory.md` §8); `None`: the
        /// kinetic-energy criterion alone.
        until_force_ratio: Option<f64>,
        /// Seat the top platen and drive it by servo towards this stress (Pa) while the sample
        /// relaxes, instead of lifting it clear (`docs/theory.md` §9); `None`: lifted clear.
        seating_stress: Option<f64>,
    },
    /// Confined compression: the top platen moves down at a constant speed.
    Compress {
        /// Top platen speed, downward (m/s).
        platen_velocity: f64,
        /// Stop at this platen displacement / sample height at the stage start (–).
        until_strain: f64,
        /// The strain window of the modulus fit (`docs/theory.md` §8).
        modulus_window: ModulusWindow,
        /// The wall whose stress the modulus is read from.
        modulus_from: ModulusFrom,
    },
    /// Free dynamics under the stage's motions.
    Dynamic {
        /// Simulated time (s); `None`: until `max_steps`.
        duration: Option<f64>,
    },
    /// The biaxial test: isotropic servo consolidation to `confining_stress`, then the top
    /// platen at `platen_velocity` down while the side walls hold it, until `until_strain`.
    Biaxial {
        /// The stress the servo walls hold (Pa).
        confining_stress: f64,
        /// Top platen speed after consolidation, downward (m/s).
        platen_velocity: f64,
        /// Stop at this axial strain after consolidation (–).
        until_strain: f64,
    },
    /// The direct shear test in the shear box: servo consolidation of the platen `top` to
    /// `normal_stress`, then the lower half at `shear_velocity` until its displacement reaches
    /// `until_displacement` while the platen holds the normal stress (`docs/theory.md` §10).
    Shear {
        /// The normal stress the platen holds on the shear plane (Pa).
        normal_stress: f64,
        /// Speed of the lower half along +x after consolidation (m/s).
        shear_velocity: f64,
        /// Stop when the lower half has moved this far (m).
        until_displacement: f64,
    },
}

impl StageKind {
    /// The kind's name in the case file (`settle`, `relax`, ...).
    pub fn word(&self) -> &'static str {
        match self {
            StageKind::Settle { .. } => "settle",
            StageKind::Relax { .. } => "relax",
            StageKind::Compress { .. } => "compress",
            StageKind::Dynamic { .. } => "dynamic",
            StageKind::Biaxial { .. } => "biaxial",
            StageKind::Shear { .. } => "shear",
        }
    }
}

/// `[[stage]]`: one stage of the run.
#[derive(Debug, Clone)]
pub struct Stage {
    /// Unique name (default: the kind).
    pub name: String,
    /// The kind and its own keys.
    pub kind: StageKind,
    /// Body force per unit mass (m/s²).
    pub gravity: Vec2,
    /// Zero all velocities every this many steps (0 = never).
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
    /// The stage ends after at most this many steps.
    pub max_steps: u64,
    /// Steps between rows of the stage's CSV records.
    pub record_every: u64,
    /// Settle stages: steps over which the particles grow from shrunken to inflated size (the
    /// fastest growth: it pauses while overlaps are deep; 0 = inflate at once, as the paper
    /// does). `None` for other kinds.
    pub inflation_steps: Option<u64>,
    /// Per-body motion overrides (body name, motion), in name order.
    pub motion: Vec<(String, Motion)>,
}

/// `[output]`: what is written besides `summary.json`.
#[derive(Debug, Clone)]
pub struct OutputSpec {
    /// Simulated time between VTU frames (s); 0 = the first and last only.
    pub frame_every: f64,
    /// The VTU cell fields (of [`FIELDS`]).
    pub fields: Vec<String>,
    /// Bodies whose history goes into bodies.csv.
    pub body_history: Vec<String>,
    /// Steps between rows of energy.csv (0 = none).
    pub energy_every: u64,
    /// Steps between checkpoints (0 = none).
    pub checkpoint_every: u64,
}

/// The most worker threads a run takes (`run.threads`, `--threads`).
pub const MAX_THREADS: usize = 1024;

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
/// Names of the shear box's bodies (`sample.container = "shear_box"`); the shear stage needs
/// all three.
pub const SHEAR_BOX: [&str; 3] = ["lower", "upper", "top"];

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
