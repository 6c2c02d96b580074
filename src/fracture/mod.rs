//! Fracture: the 4-node joint (cohesive) element of the combined single and smeared crack model
//! (docs/theory.md §4). Pure, allocation-free kernels; the caller owns the joint list and its states.
//!
//! * [`joint::joint_forces`] — tractions, damage update, failure and nodal forces of one joint;
//! * `joint::joint_critical_dt` — the joint's contribution to the explicit time-step limit;
//! * `joint::softening_z`, `joint::softening_integral` — the softening curve z(D) and ∫₀ᴰ z.

pub(crate) mod joint;
pub(crate) mod network;

pub(crate) use joint::{joint_critical_dt, joint_energy};
pub use joint::{joint_forces, FailureMode, JointLaw, JointOutcome, JointState};
pub use network::Fracture;
