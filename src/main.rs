//! `fdem` binary: parses the command line, calls the library, maps failures to exit codes
//! (2 invalid case, 1 run failure, 130 interrupted) and prints errors itself — never a backtrace.

use clap::Parser;

fn main() {
    processor_check();
    run();
}

/// A build for x86-64-v3 (`.cargo/config.toml`) stops on a processor without AVX2 / FMA with a
/// message instead of an illegal instruction. Kept out of line, before anything else runs.
#[inline(never)]
fn processor_check() {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    if !(std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"))
    {
        eprintln!(
            "error: this fdem was built for x86-64-v3 (AVX2 and FMA), which this processor lacks; \
             rebuild it with RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release \
             (the same results, a slower contact kernel)"
        );
        std::process::exit(1);
    }
}

#[inline(never)]
fn run() {
    // An internal error must still read as an error, not as a backtrace dump.
    std::panic::set_hook(Box::new(|info| {
        if reader_gone(info) {
            // `fdem check case.toml | head` (or `2>&1 | head`): the reader closed the pipe.
            // Stop quietly, with the status a process stopped by SIGPIPE has in a shell
            // (128 + 13), as other tools do.
            std::process::exit(141);
        }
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

/// Whether a panic is `println!` or `eprintln!` failing because stdout or stderr is a pipe whose
/// reader has gone (Rust ignores SIGPIPE, so the write fails with EPIPE and the macro panics with
/// this message; for stderr the hook must not print either, or the panic would abort).
fn reader_gone(info: &std::panic::PanicHookInfo) -> bool {
    let payload = info.payload();
    let text = payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())
        .unwrap_or("");
    let stream = text.starts_with("failed printing to stdout")
        || text.starts_with("failed printing to stderr");
    stream && text.contains("Broken pipe")
}
