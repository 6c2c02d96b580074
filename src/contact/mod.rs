//! Potential-based contact between triangles (Munjiza & Andrews 2000; docs/theory.md §2).
//!
//! * `potential`: the triangle potential $\varphi = 3\min_k\lambda_k$, the exact boundary
//!   integral of the normal contact force, and the contact energy `pair_energy`.
//! * `friction`: Coulomb friction with a tangential penalty and a slip history per contactor
//!   edge (docs/theory.md §2.4), and the full per-pair kernel [`pair_forces`].
//! * `masked`: the surface-aware potential $\varphi = 3\min_{k\in\text{boundary}}\lambda_k$ that
//!   vanishes only on a triangle's boundary edges (no force valley at inner edges), with
//!   `pair_forces_masked`, `normal_forces_masked`, `pair_energy_masked`.
//!
//! Every kernel is a pure function over fixed arrays (no allocation, no panics) that **adds** its
//! forces to the caller's accumulators. Units are per unit thickness: forces N/m, energies J/m.

pub(crate) mod batch;
pub(crate) mod broad;
pub(crate) mod friction;
pub(crate) mod masked;
pub(crate) mod potential;

#[cfg(test)]
mod batch_tests;
#[cfg(test)]
mod masked_tests;
#[cfg(test)]
mod tests;

pub use friction::pair_forces;
pub(crate) use masked::{pair_energy_masked, pair_forces_masked};
pub(crate) use potential::pair_energy;
#[cfg(test)]
pub(crate) use {masked::normal_forces_masked, potential::normal_forces};

/// How the tangential penalty `pt` becomes a spring (docs/theory.md §2.4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TangentialModel {
    /// fdem: $k_t = 3p_t\ell/h_t$, `pt` in Pa (the default).
    #[default]
    Fdem,
    /// Y2D / Y-Geo: $k_t = p_tL^2$, $L$ the contactor edge's length, `pt` in Pa/m².
    Y2d,
}

/// Contact law of one pair: normal penalty `pn` (Pa), tangential penalty `pt` (Pa, or Pa/m² for
/// [`TangentialModel::Y2d`]), Coulomb friction coefficient `mu` (–) and the tangential spring's
/// `model`.
#[derive(Clone, Copy, Debug)]
pub struct ContactLaw {
    /// Normal penalty (Pa).
    pub pn: f64,
    /// Tangential penalty (Pa, or Pa/m² for [`TangentialModel::Y2d`]).
    pub pt: f64,
    /// Coulomb friction coefficient μ (–).
    pub mu: f64,
    /// How `pt` becomes a spring.
    pub model: TangentialModel,
}

/// What one call of [`pair_forces`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PairOutcome {
    /// Any normal force this step (some contactor edge has $F_n > 0$).
    pub touching: bool,
    /// Friction work dissipated in this call (J per m): $\mu F_n|\Delta s_\text{plastic}|$ summed.
    pub dissipated: f64,
    /// Stored tangential energy $\tfrac12 k_t s^2$ summed over the six slip histories (J per m).
    pub tangential_energy: f64,
    /// Deepest penetration (m): the largest, over the vertices of one triangle inside the other,
    /// of the distance $\min_k \lambda_k h_k$ to the other's nearest edge; 0 when no vertex is
    /// inside (pure edge crossings).
    pub depth: f64,
    /// Normal contact potential $E = p_n\int_\Omega(\varphi_a + \varphi_b)\,dA$ of the pair
    /// (J per m), a by-product of the force computation; equals `pair_energy`.
    pub potential: f64,
}
