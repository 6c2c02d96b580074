//! Every default of the case file, in one place.
//!
//! The validator (`super::validate`) reads its defaults from the constants here, and
//! [`KEYS`] lists every key of the case file with its unit, its default (built from the same
//! constants) and its meaning. The key table of `docs/case-format.md` is checked against
//! [`KEYS`] by a test (`case::defaults::tests`): a default changed here and not there fails it.
//!
//! Also here: the limits that keep `fdem check` and `fdem generate` bounded in time and memory
//! ([`MAX_PARTICLES`], [`MAX_TRIANGLES`], [`MAX_LENGTH`], [`MIN_SHRUNK_EDGE_RATIO`],
//! [`MAX_TRIALS_LIMIT`]); they are documented in the same file.

use super::StageKind;

/// A value per stage kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerKind<T> {
    /// Settle stages.
    pub settle: T,
    /// Relax stages.
    pub relax: T,
    /// Compress and biaxial stages.
    pub compress: T,
    /// Dynamic stages.
    pub dynamic: T,
}

impl<T: Copy> PerKind<T> {
    /// The value for `kind`.
    pub fn of(&self, kind: &StageKind) -> T {
        match kind {
            StageKind::Settle { .. } => self.settle,
            StageKind::Relax { .. } => self.relax,
            StageKind::Compress { .. } | StageKind::Biaxial { .. } | StageKind::Shear { .. } => {
                self.compress
            }
            StageKind::Dynamic { .. } => self.dynamic,
        }
    }
}

impl<T: Copy> PerKind<T> {
    /// `settle A, relax B, compress C, dynamic D`, each value written by `f`.
    fn render(&self, f: impl Fn(T) -> String) -> String {
        format!(
            "settle {}, relax {}, compress, biaxial and shear {}, dynamic {}",
            f(self.settle),
            f(self.relax),
            f(self.compress),
            f(self.dynamic)
        )
    }
}

// [run]
/// `run.seed`.
pub const SEED: u64 = 1;
/// `run.threads` (0 = all cores).
pub const THREADS: u32 = 0;

// [materials.NAME]
/// `materials.NAME.density`, kg/m³.
pub const DENSITY: f64 = 2180.0;
/// `materials.NAME.young`, Pa.
pub const YOUNG: f64 = 20e9;
/// `materials.NAME.poisson`.
pub const POISSON: f64 = 0.2;
/// `materials.NAME.damping`, Pa·s.
pub const DAMPING: f64 = 4078.0;

// [contact]
/// `contact.friction_angle`, degrees.
pub const FRICTION_ANGLE: f64 = 45.0;
/// `contact.normal_penalty`, Pa.
pub const NORMAL_PENALTY: f64 = 20e9;
/// `contact.tangential_penalty`, Pa.
pub const TANGENTIAL_PENALTY: f64 = 10e9;

// [sample]
/// `sample.material` and `body.material`.
pub const MATERIAL: &str = "rock";
/// `sample.sides`, inclusive.
pub const SIDES: [i64; 2] = [5, 10];
/// `sample.min_ellipticity`.
pub const MIN_ELLIPTICITY: f64 = 0.5;
/// `sample.angle_jitter`.
pub const ANGLE_JITTER: f64 = 0.5;
/// `sample.shrink`.
pub const SHRINK: f64 = 0.2;
/// `sample.max_trials`.
pub const MAX_TRIALS: u64 = 100_000;
/// `sample.d_min_cut`, m.
pub const D_MIN_CUT: f64 = 0.0;
/// `sample.wall_thickness`, m.
pub const WALL_THICKNESS: f64 = 0.02;
/// `sample.walls`.
pub const WALLS: bool = true;
/// `sample.container`.
pub const CONTAINER: &str = "box";
/// `sample.shear_gap` of a shear box: this share of the smallest particle diameter (below 1, so
/// that no particle fits through the gap).
pub const SHEAR_GAP_FRACTION: f64 = 0.25;

// [mesh]
/// `mesh.element_size`, fraction of a particle's diameter.
pub const ELEMENT_SIZE: f64 = 0.25;
/// `mesh.min_angle`, degrees.
pub const MIN_ANGLE: f64 = 25.0;

// [[body]]
/// `body.velocity`, m/s.
pub const BODY_VELOCITY: [f64; 2] = [0.0, 0.0];

// [fracture]
/// `fracture.tensile_strength`, Pa.
pub const TENSILE_STRENGTH: f64 = 5e6;
/// `fracture.cohesion`, Pa.
pub const COHESION: f64 = 20e6;
/// `fracture.internal_friction_angle`, degrees.
pub const INTERNAL_FRICTION_ANGLE: f64 = 30.0;
/// `fracture.fracture_energy_i`, J/m².
pub const FRACTURE_ENERGY_I: f64 = 10.0;
/// `fracture.fracture_energy_ii`, J/m².
pub const FRACTURE_ENERGY_II: f64 = 50.0;
/// `fracture.joint_penalty` = this × the largest Young's modulus.
pub const JOINT_PENALTY_FACTOR: f64 = 10.0;

// [solver]
/// `solver.safety`.
pub const SAFETY: f64 = 0.2;
/// `solver.check_every`, steps.
pub const CHECK_EVERY: u64 = 1000;

// [[stage]]
/// `stage.gravity`, m/s².
pub const GRAVITY: [f64; 2] = [0.0, -9.81];
/// `stage.velocity_reset_every`, steps (0 = never).
pub const VELOCITY_RESET_EVERY: u64 = 0;
/// `stage.kinetic_damping`.
pub const KINETIC_DAMPING: PerKind<bool> = PerKind {
    settle: false,
    relax: true,
    compress: false,
    dynamic: false,
};
/// `stage.local_damping`: packing needs light damping to let the particles rearrange; kinetic
/// damping works best undamped (local damping overdamps the slow modes and stretches its cycles).
pub const LOCAL_DAMPING: PerKind<f64> = PerKind {
    settle: 0.1,
    relax: 0.0,
    compress: 0.0,
    dynamic: 0.0,
};
/// `stage.local_damping` of a relax stage with `kinetic_damping = false`.
pub const LOCAL_DAMPING_RELAX_UNDAMPED: f64 = 0.7;
/// `stage.friction`: off while settling, so that the growing particles slide into a dense
/// packing instead of jamming in frictional arches.
pub const FRICTION: PerKind<bool> = PerKind {
    settle: false,
    relax: true,
    compress: true,
    dynamic: true,
};
/// `stage.mass_scaling`.
pub const MASS_SCALING: f64 = 1.0;
/// `stage.selective_mass_scaling`: packing stages end in an equilibrium that inertia does not
/// shape, so light selective scaling by default.
pub const SELECTIVE_MASS_SCALING: PerKind<f64> = PerKind {
    settle: 0.05,
    relax: 0.05,
    compress: 0.0,
    dynamic: 0.0,
};
/// `stage.max_steps` (`None`: unbounded).
pub const MAX_STEPS: PerKind<Option<u64>> = PerKind {
    settle: Some(400_000),
    relax: Some(200_000),
    compress: None,
    dynamic: None,
};
/// `stage.inflation_steps` of a settle stage.
pub const INFLATION_STEPS: u64 = 10_000;
/// `stage.until_max_overlap` of a settle stage.
pub const UNTIL_MAX_OVERLAP: f64 = 0.005;
/// `stage.until_kinetic_ratio` of a relax stage.
pub const UNTIL_KINETIC_RATIO: f64 = 1e-4;
/// `stage.until_force_ratio` of a relax stage: PFC's convention, 0.01 (with the kinetic
/// criterion alone, 3 of 5 packings of `configs/held_out_148.toml` ended above it,
/// `docs/validation/equilibrium.md`).
pub const UNTIL_FORCE_RATIO: Option<f64> = Some(0.01);
/// `stage.seating_stress` of a relax stage, Pa: none, the top platen is lifted clear.
pub const SEATING_STRESS: Option<f64> = None;
/// `stage.platen_velocity` of a compress stage, m/s.
pub const PLATEN_VELOCITY: f64 = 0.2;
/// `stage.until_strain` of a compress stage.
pub const UNTIL_STRAIN: f64 = 0.025;
/// `stage.confining_stress` of a biaxial stage, Pa.
pub const CONFINING_STRESS: f64 = 1e6;
/// `stage.normal_stress` of a shear stage, Pa.
pub const NORMAL_STRESS: f64 = 1e6;
/// `stage.shear_velocity` of a shear stage: the lower half's speed, m/s.
pub const SHEAR_VELOCITY: f64 = 0.05;
/// `stage.until_displacement` of a shear stage: this share of the box's inner width.
pub const UNTIL_DISPLACEMENT_FRACTION: f64 = 0.1;
/// A shear stage's `until_displacement` is at most this share of the box's inner width (the
/// shear box's upper side pieces reach this far beyond the box, so that it stays closed).
pub const MAX_SHEAR_DISPLACEMENT_FRACTION: f64 = 0.2;
/// A shear stage's residual τ/σ_n: the mean over the rows of the last share of the shear
/// displacement (`docs/theory.md` §10).
pub const SHEAR_RESIDUAL_SHARE: f64 = 0.2;
/// `motion.servo_max_velocity`: the speed cap of a servo wall, m/s.
pub const SERVO_MAX_VELOCITY: f64 = 0.2;
/// A biaxial stage's consolidation ends once every wall's stress is within this share of the
/// confining stress for [`SERVO_HOLD_STEPS`] steps in a row.
pub const SERVO_TOLERANCE: f64 = 0.005;
/// See [`SERVO_TOLERANCE`].
pub const SERVO_HOLD_STEPS: u64 = 200;
/// The servo's relaxation factor α < 1 (`docs/theory.md` §9.1).
pub const SERVO_RELAXATION: f64 = 0.5;
/// `stage.record_every`, steps.
pub const RECORD_EVERY: PerKind<u64> = PerKind {
    settle: 100,
    relax: 100,
    compress: 200,
    dynamic: 100,
};

// [output]
/// `output.frame_every`, s (0 = first and last frame only).
pub const FRAME_EVERY: f64 = 0.002;
/// `output.energy_every`, steps (0 = none).
pub const ENERGY_EVERY: u64 = 1000;
/// `output.checkpoint_every`, steps (0 = none).
pub const CHECKPOINT_EVERY: u64 = 0;

// Limits: `fdem check`, `fdem generate` and `fdem run` refuse a case beyond them before any
// work (docs/case-format.md, "Limits").
/// Most particles a sample may have (estimated from the grading and the box before drawing).
pub const MAX_PARTICLES: f64 = 1e6;
/// Most triangles a case may have (estimated before meshing: particles, walls and bodies).
pub const MAX_TRIANGLES: f64 = 5e6;
/// Largest coordinate magnitude or length in the case (m): the box, the wall thickness, the
/// grading's diameters, body polygons and element sizes.
pub const MAX_LENGTH: f64 = 1e6;
/// Smallest shrunken element edge (`sample.shrink × mesh.element_size ×` the smallest
/// diameter) as a fraction of the box's larger side: below it the shrunken meshes lose their
/// shape to the rounding of the node coordinates.
pub const MIN_SHRUNK_EDGE_RATIO: f64 = 1e-9;
/// Most placement trials per particle (`sample.max_trials`): a particle that finds no place
/// costs at most this many trials (about a second).
pub const MAX_TRIALS_LIMIT: u64 = 10_000_000;

/// A key's default, as the key table shows it.
#[derive(Clone, Copy)]
pub enum Default {
    /// The key must be given.
    Required,
    /// A number.
    Num(f64),
    /// Text shown as is (a word, a path, a rule).
    Text(&'static str),
    /// Text built from the constants above.
    Rule(fn() -> String),
}

impl Default {
    /// The default as the key table of `docs/case-format.md` writes it.
    pub fn render(&self) -> String {
        match self {
            Default::Required => "required".into(),
            Default::Num(v) => num(*v),
            Default::Text(t) => t.to_string(),
            Default::Rule(f) => f(),
        }
    }
}

/// A number as the key table writes it: integers below 10⁶ in full, very large or small numbers
/// in exponent form (`2e10`, `1e-4`), the rest as Rust prints them.
pub fn num(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e6 {
        format!("{}", v as i64)
    } else if v.abs() >= 1e6 || v.abs() < 1e-3 {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// One key of the case file.
pub struct Key {
    /// Dotted path; `NAME` stands for a material's name.
    pub path: &'static str,
    /// An fdem extension of the contract (not in the shared case format).
    pub extension: bool,
    /// SI unit, `°` for degrees, `–` for none.
    pub unit: &'static str,
    /// The value taken when the key is absent.
    pub default: Default,
    /// What the key sets, in a few words.
    pub meaning: &'static str,
}

const fn key(
    path: &'static str,
    unit: &'static str,
    default: Default,
    meaning: &'static str,
) -> Key {
    Key {
        path,
        extension: false,
        unit,
        default,
        meaning,
    }
}

const fn ext(
    path: &'static str,
    unit: &'static str,
    default: Default,
    meaning: &'static str,
) -> Key {
    Key {
        path,
        extension: true,
        unit,
        default,
        meaning,
    }
}

fn pair(p: [f64; 2]) -> String {
    format!("[{}, {}]", num(p[0]), num(p[1]))
}

fn on_off(b: bool) -> String {
    if b { "on" } else { "off" }.into()
}

mod keys;
pub use keys::KEYS;

#[cfg(test)]
mod tests;
