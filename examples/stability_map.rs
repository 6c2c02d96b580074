//! A stability map (issue 15 item 1): short cases over the parameters users set, one parameter
//! at a time from a base case, each classed as *ran*, *stopped* with a clear error (which one),
//! or *failed silently* (NaN, inf or a blow-up in an output, or a panic). Writes the table to
//! `docs/stability.md` (or the path given).
//!
//! `cargo run --release --example stability_map -- [OUT.md]`
//!
//! The base case: a 60 mm box of grains (d 8–12 mm, porosity 0.3), settled for at most 10,000 steps
//! and compressed to a strain of 0.002 in at most 8,000 steps, the automatic step at safety 0.9.

use fdem::error::Failure;
use std::fmt::Write as _;
use std::time::Instant;

/// One cell's settings.
#[derive(Clone)]
struct Cell {
    penalty_ratio: f64,
    element_size: f64,
    ellipticity: f64,
    grading: f64,
    speed: f64,
    damping_factor: f64,
    fracture: bool,
    safety: f64,
}

const BASE: Cell = Cell {
    penalty_ratio: 1.0,
    element_size: 0.3,
    ellipticity: 0.5,
    grading: 1.5,
    speed: 0.2,
    damping_factor: 1.0,
    fracture: false,
    safety: 0.9,
};

const E: f64 = 20e9;

fn case_text(c: &Cell, out: &str) -> String {
    let dmax = 0.012;
    // a grading ratio r: coarse grains d/dmax in [2/3, 1]; fines at dmax/r make 5 % of the mass
    let grading = if c.grading <= 1.5 {
        format!(
            "[{{ d = [{:e}, {dmax:e}], fraction = 1.0 }}]",
            dmax / c.grading
        )
    } else {
        let fine = dmax / c.grading;
        format!(
            "[{{ d = [0.008, {dmax:e}], fraction = 0.95 }}, {{ d = [{fine:e}, {:e}], fraction = 0.05 }}]",
            1.5 * fine
        )
    };
    let fracture = if c.fracture { "[fracture]\n" } else { "" };
    format!(
        "[run]\nname = \"map\"\nseed = 3\noutput = \"{out}\"\n\
         [materials.rock]\ndensity = 2180.0\nyoung = {E:e}\npoisson = 0.2\ndamping = {:e}\n\
         [contact]\nnormal_penalty = {:e}\ntangential_penalty = {:e}\n\
         [sample]\nmaterial = \"rock\"\nbox = [0.06, 0.06]\nporosity = 0.3\nmin_ellipticity = {}\n\
         grading = {grading}\n\
         [mesh]\nelement_size = {}\n{fracture}\
         [solver]\nsafety = {}\n\
         [[stage]]\nname = \"settle\"\nkind = \"settle\"\ninflation_steps = 2000\nmax_steps = 10000\n\
         [[stage]]\nname = \"load\"\nkind = \"compress\"\nplaten_velocity = {}\nuntil_strain = 0.002\n\
         max_steps = 8000\nrecord_every = 100\n\
         [output]\nframe_every = 0\nenergy_every = 200\n",
        4078.0 * c.damping_factor,
        c.penalty_ratio * E,
        0.5 * c.penalty_ratio * E,
        c.ellipticity,
        c.element_size,
        c.safety,
        c.speed,
    )
}

/// Whether any output file holds NaN, inf or a stress beyond 1000 E (a blow-up).
fn silent_failure(dir: &std::path::Path) -> Option<String> {
    for e in std::fs::read_dir(dir).ok()? {
        let p = e.ok()?.path();
        let name = p.file_name()?.to_string_lossy().into_owned();
        if !(name.ends_with(".csv") || name == "summary.json") {
            continue;
        }
        let text = std::fs::read_to_string(&p).ok()?;
        let lower = text.to_ascii_lowercase();
        if lower.contains("nan") || lower.contains("inf,") || lower.contains("inf\n") {
            return Some(format!("NaN or inf in {name}"));
        }
        if name.ends_with(".csv") {
            for line in text.lines().skip(1) {
                for v in line.split(',').filter_map(|s| s.parse::<f64>().ok()) {
                    if v.abs() > 1e3 * E {
                        return Some(format!("{v:e} in {name}"));
                    }
                }
            }
        }
    }
    None
}

/// Runs a cell: ("ran" | "stopped" | "FAILED SILENTLY", detail, seconds).
fn run_cell(c: &Cell) -> (&'static str, String, f64) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let out = dir.path().join("out");
    let text = case_text(c, &out.display().to_string());
    let t0 = Instant::now();
    let case = match fdem::case::from_text("map.toml", &text) {
        Ok(c) => c,
        Err(e) => return ("stopped", format!("case: {e}"), 0.0),
    };
    let opts = fdem::protocol::RunOptions {
        quiet: true,
        resume: false,
        interrupt_at: None,
    };
    let r = std::panic::catch_unwind(|| {
        fdem::solver::build::thread_pool(1).install(|| fdem::protocol::run_case(&case, &opts))
    });
    let secs = t0.elapsed().as_secs_f64();
    let first_line = |s: String| s.lines().next().unwrap_or("").to_string();
    match r {
        Err(_) => ("FAILED SILENTLY", "panic".into(), secs),
        Ok(Err(Failure::Interrupted)) => ("stopped", "interrupted".into(), secs),
        Ok(Err(e)) => ("stopped", first_line(e.to_string()), secs),
        Ok(Ok(())) => match silent_failure(&out) {
            Some(why) => ("FAILED SILENTLY", why, secs),
            None => ("ran", String::new(), secs),
        },
    }
}

fn cells() -> Vec<(String, Cell)> {
    let mut v = vec![("base".to_string(), BASE)];
    let mut add = |label: String, f: &dyn Fn(&mut Cell)| {
        let mut c = BASE;
        f(&mut c);
        v.push((label, c));
    };
    for r in [10.0, 100.0, 1000.0] {
        add(format!("p_n/E = {r}"), &|c| c.penalty_ratio = r);
    }
    for h in [0.1, 0.5] {
        add(format!("element size {h} d"), &|c| c.element_size = h);
    }
    add("ellipticity 0.2".into(), &|c| c.ellipticity = 0.2);
    for g in [5.0, 20.0] {
        add(format!("grading 1:{g}"), &|c| c.grading = g);
    }
    for s in [0.01, 5.0] {
        add(format!("platen {s} m/s"), &|c| c.speed = s);
    }
    for f in [0.0, 10.0] {
        add(format!("damping {f} x paper"), &|c| c.damping_factor = f);
    }
    add("fracture on".into(), &|c| c.fracture = true);
    for s in [0.5, 1.0] {
        add(format!("safety {s}"), &|c| c.safety = s);
    }
    add("safety 1.0, p_n/E = 100".into(), &|c| {
        c.safety = 1.0;
        c.penalty_ratio = 100.0;
    });
    add("safety 1.0, damping 10 x".into(), &|c| {
        c.safety = 1.0;
        c.damping_factor = 10.0;
    });
    v
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "docs/stability.md".into());
    let mut rows = String::new();
    let (mut ran, mut stopped, mut silent) = (0, 0, 0);
    let all = cells();
    for (label, c) in &all {
        let (class, detail, secs) = run_cell(c);
        match class {
            "ran" => ran += 1,
            "stopped" => stopped += 1,
            _ => silent += 1,
        }
        println!("{label:<28} {class:<16} {secs:6.1} s  {detail}");
        let _ = writeln!(
            rows,
            "| {label} | {class} | {} | {secs:.1} |",
            detail.replace('|', "\\|")
        );
    }
    let mut md = String::from(
        "# Stability map\n\n\
         Written by `cargo run --release --example stability_map` (issue 15 item 1). Each cell is \
         a short case (grains of 8–12 mm in a 60 mm box at porosity 0.3, settled for at most 10,000 steps \
         and compressed to a strain of 0.002 in at most 8,000), changed from the base case in one \
         parameter (or two, last rows). Base: p_n = E = 20 GPa (p_t = p_n / 2), element size 0.3 d, \
         ellipticity ≥ 0.5, grading 1:1.5, platen 0.2 m/s, the paper's damping (4078 Pa·s), no \
         fracture, automatic step at safety 0.9. A cell *ran* (no NaN, inf or value beyond 1000 E \
         in any csv or summary.json), *stopped* with a clear error (shown), or *failed silently* \
         (NaN, inf or a blow-up in an output without an error, or a panic). A grain leaving the \
         box is caught by the run checks (an error) and so shows as *stopped*.\n\n",
    );
    let _ = writeln!(
        md,
        "{} cells: {ran} ran, {stopped} stopped with an error, {silent} failed silently.\n",
        all.len()
    );
    md.push_str("| cell | outcome | error | wall s |\n|---|---|---|---|\n");
    md.push_str(&rows);
    std::fs::write(&path, md).expect("the map is written");
    println!(
        "{} cells: {ran} ran, {stopped} stopped, {silent} failed silently; wrote {path}",
        all.len()
    );
}
