//! The Brazilian disc of `fdem verify` at one element size, with timings and the broken joints.
//! `cargo run --release --example brazilian_disc -- [D/h] [speed m/s] [safety] [aligned|delaunay]`
use fdem::verify::brazilian::{run_disc, D};
use std::time::Instant;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.first().map(String::as_str) == Some("toml") {
        // the case of configs/brazilian_disc.toml (its stages and outputs are added by hand)
        let div: f64 = a.get(1).map_or(16.0, |s| s.parse().unwrap());
        print!("{}", fdem::verify::brazilian::case_text(D / div, 0.05));
        return;
    }
    let div: f64 = a.first().map_or(12.0, |s| s.parse().unwrap());
    let v: f64 = a.get(1).map_or(0.05, |s| s.parse().unwrap());
    let safety: f64 = a.get(2).map_or(0.5, |s| s.parse().unwrap());
    let aligned = a.get(3).is_none_or(|s| s != "delaunay");
    let t0 = Instant::now();
    let d = run_disc(D / div, v, safety, aligned);
    let secs = t0.elapsed().as_secs_f64();
    let sigma = 2.0 * d.peak / (std::f64::consts::PI * D);
    println!(
        "h = D/{div}: {} tri, {} joints, {} steps, peak P = {:.4e} N/m (unaveraged {:.4e}) at travel {:.3e} m, 2P/(pi D) = {:.4e} Pa ({:+.1} %), broken {} ({:.0} % within D/8 of the axis), {:.2} s",
        d.triangles, d.joints, d.steps, d.peak, d.raw_peak, d.travel_at_peak, sigma, 100.0 * (sigma / 5e6 - 1.0), d.broken, 100.0 * d.near_axis, secs
    );
    let t = d.solver.timers;
    println!(
        "timers: element {:.3} s, joint {:.3} s, detection {:.3} s, contact {:.3} s, integration {:.3} s; joint-steps {}, {:.1} ns per joint-step",
        t.element.as_secs_f64(), t.joint.as_secs_f64(), t.detection.as_secs_f64(), t.contact.as_secs_f64(), t.integration.as_secs_f64(),
        d.joints as u64 * d.steps, 1e9 * t.joint.as_secs_f64() / (d.joints as f64 * d.steps as f64)
    );
}
