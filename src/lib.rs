//! # fdem — 2-D combined finite–discrete element analysis of coarse granular materials
//!
//! One pipeline, data flowing forward:
//!
//! ```text
//! case (TOML) → sample: grading → polygons on ellipses → shrunken Monte-Carlo placement
//!             → mesh (constrained Delaunay, spade) → inflation by λ
//!             → model (flat arrays) → solver stages (CST elements, potential contact, friction)
//!             → output (VTU frames, CSV, summary.json)
//! ```
//!
//! The module graph and its one direction are in `docs/architecture.md` §2
//! (`tests/architecture.rs` fails on a cycle).
//!
//! # Library use
//!
//! The binary is a thin shell over [`cli`]; the public API is what it, the examples, the
//! benchmarks and the integration tests need, and nothing else:
//!
//! * running a case: [`case::load`] / [`case::from_text`] → [`protocol::run_case`] (in a pool of
//!   [`solver::build::thread_pool`]), failures as [`error::Failure`] with their exit codes;
//! * building and stepping a model by hand (benchmarks): [`scene::build`] →
//!   [`solver::build::for_scene`] → [`solver::Solver::step`], with the stage helpers re-exported
//!   by [`protocol`];
//! * the kernels alone: [`contact::pair_forces`], [`fem::internal_forces`],
//!   [`fracture::joint_forces`], [`mesh::mesh_polygon`].
//!
//! Everything else is crate-private (`docs/architecture.md`, library use).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod case;
pub mod cli;
pub(crate) mod compare;
pub mod contact;
pub(crate) mod ensemble;
pub mod error;
pub mod fem;
pub mod fracture;
pub mod geom;
pub(crate) mod io;
pub mod mesh;
pub mod model;
pub mod protocol;
pub(crate) mod rng;
pub mod sample;
pub mod scene;
pub mod solver;
pub mod verify;
