//! `fdem` binary: parses the command line, calls the library, maps failures to exit codes
//! (2 invalid case, 1 run failure, 130 interrupted) and prints errors itself — never a backtrace.

use clap::Parser;

fn main() {
    // An internal error must still read as an error, not as a backtrace dump.
    std::panic::set_hook(Box::new(|info| {
        eprintln!("fdem: internal error: {info}. Please report this with the case file.");
    }));
    let cli = fdem::cli::Cli::parse();
    match fdem::cli::execute(cli) {
        Ok(()) => {}
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(e.exit_code());
        }
    }
}
