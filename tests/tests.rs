//! Integration tests: one binary (`autotests = false`) that runs the real `fdem` executable.

mod util;

mod architecture;
mod bad_input;
mod compare;
mod compress;
mod ensemble;
mod faults;
mod fracture;
mod fuzz;
mod generate;
mod relax;
mod servo;
mod shear;
mod solver;
