//! Benchmark of sample generation (grading → polygons → placement → mesh → inflation):
//! the paper's sample and a 20,000-particle sample, one thread and all threads.
//!
//! `cargo run --release --example bench_generate`
//!
//! Prints wall time per phase-free run (best of 3) and the peak resident memory.

use fdem::case;
use std::path::Path;
use std::time::Instant;

fn peak_rss_mib() -> f64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|k| k.parse::<f64>().ok())
        .map_or(f64::NAN, |k| k / 1024.0)
}

fn bench(label: &str, sets: &[String], threads: usize) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper_confined_compression.toml");
    let case = case::load(&path, sets).expect("case");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut best = f64::INFINITY;
    let mut counts = (0, 0);
    for _ in 0..3 {
        let t0 = Instant::now();
        let scene = pool.install(|| fdem::scene::build(&case)).expect("scene");
        best = best.min(t0.elapsed().as_secs_f64());
        counts = (scene.sample.as_ref().unwrap().particles, scene.triangles());
    }
    println!(
        "{label:<28} threads {threads}: {:>6} particles {:>8} triangles  {:>8.3} s  (peak RSS so far {:.0} MiB)",
        counts.0,
        counts.1,
        best,
        peak_rss_mib()
    );
}

fn main() {
    let big = vec!["sample.box=[1.4, 2.8]".to_string()];
    for threads in [1, 2] {
        bench("paper sample (0.3 x 0.6 m)", &[], threads);
    }
    for threads in [1, 2] {
        bench("large sample (1.4 x 2.8 m)", &big, threads);
    }
}
