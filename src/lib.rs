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
//! Module dependencies only point upwards in this list: `geom, rng` → `case` → `sample`, `mesh`
//! → `model` → `fem`, `contact` → `solver` → `output` → `cli`.
#![forbid(unsafe_code)]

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
