//! The parts of a [`super::Solver`], split by how long they live:
//!
//! * [`State`]: what the steps evolve besides the model's arrays (pairs and their slips, the
//!   detection buffer and travel, time, step count, energy ledger, inflation progress, the
//!   motions and the inertia in force, joints broken). With [`crate::model::Model`] it is the
//!   whole evolving state of a run; both derive `serde`, and a checkpoint is the two serialized
//!   as they are.
//! * [`Config`]: fixed for a run (the contact law, the wall μ, the body diameters).
//! * [`Derived`]: rebuilt from the state and the model whenever the motions change or a state
//!   is restored (kinematic flags, active triangles, free nodes, the element gather lists).
//! * [`Scratch`]: the step's work buffers, contents meaningless between steps.
//!
//! [`Modes`] are not state: the driver hands them to every step in
//! [`super::StepSettings::modes`], so a stage that ends, fails or is interrupted leaves none
//! behind.

use crate::case::Motion;
use crate::contact::ContactLaw;
use crate::geom::Vec2;
use serde::{Deserialize, Serialize};

/// A candidate contact pair and its friction history (slip per ordering and contactor edge).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Pair {
    /// The two triangles, `a < b`.
    pub a: u32,
    /// The second triangle.
    pub b: u32,
    /// Tangential slip per ordering and contactor edge.
    pub slip: [f64; 6],
    /// Whether the contact kernel runs on the pair: false when the detection found the two
    /// triangles more than the buffer apart along an edge normal
    /// (`contact::broad::separated`, `docs/theory.md §3.2`), so that they cannot touch
    /// before the next detection; such a pair keeps the kernel's result for separated triangles
    /// (no force, slips 0) without calling it. Not checkpointed: a restored pair is near, so the
    /// kernel decides for it until the next detection (the same result either way).
    #[serde(skip, default = "near_by_default")]
    pub near: bool,
}

/// Two pairs are equal when their triangles and slips are: `near` is a cache of the last
/// detection that changes no result.
impl PartialEq for Pair {
    fn eq(&self, other: &Pair) -> bool {
        (self.a, self.b, self.slip) == (other.a, other.b, other.slip)
    }
}

/// A pair read back from a checkpoint goes through the kernel.
fn near_by_default() -> bool {
    true
}

/// The generated particles, for gradual inflation in a settle stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Inflation {
    /// The inflation factor λ of the placement.
    pub lambda: f64,
    /// Body indices of the particles.
    pub bodies: Vec<u32>,
    /// The circle centres of the placement (m), one per particle.
    pub centres: Vec<Vec2>,
    /// The next scaling is the first (about the circle centres).
    pub first: bool,
    /// Largest current distance of a particle node from its centre (m), for the detection travel.
    pub max_radius: f64,
}

/// Accumulated energy terms (J per m of thickness).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger {
    /// Work of gravity and of the kinematic bodies on the rest.
    pub work: f64,
    /// Viscous damping, friction, and kinetic energy removed by velocity resets.
    pub dissipated: f64,
}

/// The solver modes a stage runs in, handed to every step in [`super::StepSettings`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Modes {
    /// The surface-aware contact potential (zero on body outlines only, no force valleys at
    /// inner edges: robust for the deep overlaps of packing) instead of Munjiza's per-triangle
    /// one.
    pub surface_potential: bool,
    /// Coulomb friction on (the contact law's μ) or off (μ = 0, as while packing).
    pub friction: bool,
    /// Joints soften and break (true), or hold elastically with the initial stiffness p/h and
    /// no damage (false: the packing stages).
    pub joint_breakage: bool,
}

impl Modes {
    /// The modes outside any stage: Munjiza's potential, friction on, joints break.
    pub const DEFAULT: Modes = Modes {
        surface_potential: false,
        friction: true,
        joint_breakage: true,
    };
}

impl Default for Modes {
    fn default() -> Self {
        Modes::DEFAULT
    }
}

/// What the steps evolve besides the model's arrays. Serialized as it is into checkpoints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Current motion of each body (the stage's overrides applied).
    pub motion: Vec<Motion>,
    /// The candidate pairs, sorted by (a, b), with their friction histories.
    pub pairs: Vec<Pair>,
    /// Detection buffer (m) and the travel accumulated since the last detection (+∞ forces
    /// the next step to detect; written as `null`, since JSON has no infinity).
    pub buffer: f64,
    /// Travel (m) of the fastest node since the last detection.
    #[serde(with = "infinite_as_null")]
    pub travel: f64,
    /// Contact detections run so far.
    pub detections: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken so far.
    pub step_count: u64,
    /// Accumulated work and dissipation (J/m).
    pub ledger: EnergyLedger,
    /// The generated particles' inflation (none without a generated sample).
    pub inflation: Option<Inflation>,
    /// Inertial mass scaling κ in force: nodal masses are κ × the true ones, gravity is applied
    /// as g/κ so that weights stay true (see [`super::Solver::set_mass_scale`]).
    pub mass_scale: f64,
    /// Selective mass scaling in force ([`super::inertia`]): each triangle's density factor
    /// (empty: none) and the nodal masses that gravity acts on (κ × the true ones; `None` while
    /// they equal `model.mass`).
    pub tri_mass_factor: Vec<f64>,
    /// The nodal masses gravity acts on while selective scaling is in force (kg/m).
    pub weight_mass: Option<Vec<f64>>,
    /// Joints broken so far by the solver (for the progress of a run; the joint states hold the
    /// truth).
    pub joints_broken: u64,
}

/// What is fixed for a run besides the model's topology.
#[derive(Debug, Clone)]
pub struct Config {
    /// The contact law (penalties, μ, tangential model).
    pub law: ContactLaw,
    /// Coulomb μ of pairs with a kinematic body (a wall): `contact.wall_friction_angle`; equal
    /// to `law.mu` unless the case asks otherwise.
    pub wall_mu: f64,
    /// Each body's diameter (largest extent of its initial mesh), for relative overlaps.
    pub body_diameter: Vec<f64>,
}

/// Lists rebuilt from the motions and the model ([`super::Solver::rebuild`]).
#[derive(Debug, Clone, Default)]
pub struct Derived {
    /// `kinematic[body]`: motion prescribed (fixed or velocity): no internal forces, no
    /// integration.
    pub kinematic: Vec<bool>,
    /// Triangles whose internal forces are computed (those of free bodies), ascending.
    pub active_tris: Vec<u32>,
    /// Nodes integrated by Newton's law (of free bodies), ascending.
    pub free_nodes: Vec<u32>,
    /// Node → (active element × 3 + local node) lists (CSR), for the deterministic parallel
    /// gather of element forces.
    pub(crate) gather_ptr: Vec<u32>,
    pub(crate) gather: Vec<u32>,
}

/// The step's work buffers.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scratch {
    pub(crate) elem_f: Vec<[Vec2; 3]>,
    pub(crate) elem_p: Vec<f64>,
    pub(crate) pair_chunks: Vec<super::pairs::PairChunk>,
    pub(crate) joint_f: Vec<[Vec2; 4]>,
    /// Node → contact-force slots of the near candidate pairs (CSR, item `6r + 3b + k`: node
    /// `k` of the `r`-th near pair's triangle a (`b` = 0) or b (`b` = 1), an index into the
    /// flattened `Solver::pair_forces`), in pair order; rebuilt by the first step after a
    /// detection (`contact_fresh` false).
    pub(crate) contact_ptr: Vec<u32>,
    pub(crate) contact_items: Vec<u32>,
    /// The near pairs of each pair chunk (`pairs::contact_lists`).
    pub(crate) near: super::pairs::NearPairs,
    pub(crate) contact_fresh: bool,
}

/// `f64` with +∞ written as JSON `null` and read back as +∞ (JSON has no infinity; serde_json
/// would write `null` and then refuse to read it).
mod infinite_as_null {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        (*x != f64::INFINITY).then_some(*x).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(travel: f64) -> State {
        State {
            motion: vec![Motion::Free, Motion::Fixed, Motion::Velocity([0.0, -0.1])],
            pairs: vec![Pair {
                a: 1,
                b: 7,
                slip: [0.1, -2.5e-9, 0.0, 1.0 / 3.0, 0.0, 0.0],
                near: true,
            }],
            buffer: 1e-4,
            travel,
            detections: 3,
            time: 0.1 + 0.2,
            step_count: 12,
            ledger: EnergyLedger {
                work: 1.0 / 7.0,
                dissipated: 2.0f64.sqrt(),
            },
            inflation: None,
            mass_scale: 4.0,
            tri_mass_factor: vec![1.0, 2.25],
            weight_mass: Some(vec![0.5, 1e-300]),
            joints_broken: 2,
        }
    }

    /// The state round-trips through JSON exactly, an infinite travel (a detection pending)
    /// included, which JSON cannot write as a number.
    #[test]
    fn state_round_trips_through_json_with_an_infinite_travel() {
        for travel in [f64::INFINITY, 0.0, 3.5e-5, f64::MAX] {
            let s = state(travel);
            let text = serde_json::to_string(&s).unwrap();
            let back: State = serde_json::from_str(&text).unwrap();
            assert_eq!(back, s, "{text}");
            assert_eq!(back.travel.to_bits(), travel.to_bits());
        }
        let text = serde_json::to_string(&state(f64::INFINITY)).unwrap();
        assert!(text.contains("\"travel\":null"), "{text}");
    }
}
