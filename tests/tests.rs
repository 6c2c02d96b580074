//! Integration tests: one binary (`autotests = false`) that runs the real `fdem` executable.

mod util;

mod bad_input;
mod compress;
mod ensemble;
mod fracture;
mod fuzz;
mod generate;
mod relax;
mod servo;
mod solver;
