//! Everything written to the output folder. Each file is written whole or not at all
//! ([`atomic::write`]): to a temporary name in the same folder, then renamed.

pub mod atomic;
pub mod plot;
pub mod vtu;
