//! Integration tests: one binary (`autotests = false`) that runs the real `fdem` executable.

mod util;

mod bad_input;
mod compare;
mod compress;
mod fracture;
mod generate;
mod relax;
mod solver;
