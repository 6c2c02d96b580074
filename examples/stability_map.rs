//! A stability map (issue 15 item 1): short cases over the parameters users set, classed as
//! *ran*, *stopped* (the step budget of this short map, or another error: which one) or *failed
//! silently* (NaN, inf or a blow-up in an output, or a panic). Part 1 takes every value of every
//! parameter alone from a base case, at safety 0.5, 0.9 and 1.0 (budget-stopped cells at 0.9
//! again with 5 × the budgets); part 2 draws cells from the full product of the ranges (all
//! parameters at once, a seeded stream). Writes the tables and the hand-written reading
//! (`examples/stability_reading.md`) to `docs/stability.md` (or the path given).
//!
//! `cargo run --release --example stability_map -- [OUT.md [PRODUCT_CELLS]]` (default 30)
//!
//! The base case: a 60 mm box of grains (d 8–12 mm, porosity 0.3), grown at settle's default
//! rate, settled for at most 20,000 steps and compressed to a strain of 0.002 in at most 8,000
//! steps, the automatic step at safety 0.9.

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
    /// Multiplies the stages' step budgets (settle 20,000, compress 8,000).
    budget: u64,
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
    budget: 1,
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
         [[stage]]\nname = \"settle\"\nkind = \"settle\"\nmax_steps = {}\n\
         [[stage]]\nname = \"load\"\nkind = \"compress\"\nplaten_velocity = {}\nuntil_strain = 0.002\n\
         max_steps = {}\nrecord_every = 100\n\
         [output]\nframe_every = 0\nenergy_every = 200\n",
        4078.0 * c.damping_factor,
        c.penalty_ratio * E,
        0.5 * c.penalty_ratio * E,
        c.ellipticity,
        c.element_size,
        c.safety,
        20_000 * c.budget,
        c.speed,
        8_000 * c.budget,
    )
}

const RAN: &str = "ran";
const BUDGET: &str = "stopped: budget";
const ERROR: &str = "stopped: error";
const SILENT: &str = "FAILED SILENTLY";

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

/// Runs a cell: (outcome, detail, seconds). The outcomes: [`RAN`], [`BUDGET`] (stopped with the
/// error that settle's step budget ran out before the grains reached their size: a limit of this
/// short map, not an instability), [`ERROR`] (stopped with any other error) or [`SILENT`].
fn run_cell(c: &Cell) -> (&'static str, String, f64) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let out = dir.path().join("out");
    let text = case_text(c, &out.display().to_string());
    let t0 = Instant::now();
    let case = match fdem::case::from_text("map.toml", &text) {
        Ok(c) => c,
        Err(e) => return (ERROR, format!("case: {e}"), 0.0),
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
        Err(_) => (SILENT, "panic".into(), secs),
        Ok(Err(Failure::Interrupted)) => (ERROR, "interrupted".into(), secs),
        Ok(Err(e)) => {
            let msg = first_line(e.to_string());
            let budget = msg.contains("in max_steps =");
            (if budget { BUDGET } else { ERROR }, msg, secs)
        }
        Ok(Ok(())) => match silent_failure(&out) {
            Some(why) => (SILENT, why, secs),
            None => (RAN, String::new(), secs),
        },
    }
}

/// The values the map takes per parameter (the base value first): the ranges.
struct Ranges;

impl Ranges {
    const PENALTY: [f64; 4] = [1.0, 10.0, 100.0, 1000.0];
    const ELEMENT: [f64; 4] = [0.3, 0.1, 0.2, 0.5];
    const ELLIPTICITY: [f64; 3] = [0.5, 0.35, 0.2];
    const GRADING: [f64; 4] = [1.5, 5.0, 10.0, 20.0];
    const SPEED: [f64; 5] = [0.2, 0.01, 0.1, 1.0, 5.0];
    const DAMPING: [f64; 4] = [1.0, 0.0, 3.0, 10.0];
    const SAFETY: [f64; 3] = [0.9, 0.5, 1.0];
}

/// A label of the parameters in which `c` differs from the base.
fn label(c: &Cell) -> String {
    let b = BASE;
    let parts: Vec<String> = [
        (
            c.penalty_ratio != b.penalty_ratio,
            format!("p_n/E = {}", c.penalty_ratio),
        ),
        (
            c.element_size != b.element_size,
            format!("element {} d", c.element_size),
        ),
        (
            c.ellipticity != b.ellipticity,
            format!("ellipticity {}", c.ellipticity),
        ),
        (c.grading != b.grading, format!("grading 1:{}", c.grading)),
        (c.speed != b.speed, format!("platen {} m/s", c.speed)),
        (
            c.damping_factor != b.damping_factor,
            format!("damping {} x", c.damping_factor),
        ),
        (c.fracture, "fracture".to_string()),
    ]
    .into_iter()
    .filter_map(|(differs, text)| differs.then_some(text))
    .collect();
    if parts.is_empty() {
        "base".into()
    } else {
        parts.join(", ")
    }
}

/// Part 1: every value of every parameter alone, from the base, at each of the three safeties
/// (19 cells per safety).
fn one_at_a_time() -> Vec<Cell> {
    let mut v = Vec::new();
    for &safety in &Ranges::SAFETY {
        let base = Cell { safety, ..BASE };
        v.push(base.clone());
        let mut add = |f: &dyn Fn(&mut Cell)| {
            let mut c = base.clone();
            f(&mut c);
            v.push(c);
        };
        for &r in &Ranges::PENALTY[1..] {
            add(&|c| c.penalty_ratio = r);
        }
        for &h in &Ranges::ELEMENT[1..] {
            add(&|c| c.element_size = h);
        }
        for &e in &Ranges::ELLIPTICITY[1..] {
            add(&|c| c.ellipticity = e);
        }
        for &g in &Ranges::GRADING[1..] {
            add(&|c| c.grading = g);
        }
        for &s in &Ranges::SPEED[1..] {
            add(&|c| c.speed = s);
        }
        for &d in &Ranges::DAMPING[1..] {
            add(&|c| c.damping_factor = d);
        }
        add(&|c| c.fracture = true);
    }
    v
}

/// Part 2: `n` cells drawn from the full product of the ranges (every parameter at once,
/// uniformly from its values, safety included), from a seeded stream so that the map is the
/// same on every run.
fn from_the_product(n: usize) -> Vec<Cell> {
    use rand::RngExt;
    use rand::SeedableRng;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(15);
    let mut pick = |vals: &[f64]| vals[rng.random_range(0..vals.len())];
    (0..n)
        .map(|_| Cell {
            penalty_ratio: pick(&Ranges::PENALTY),
            element_size: pick(&Ranges::ELEMENT),
            ellipticity: pick(&Ranges::ELLIPTICITY),
            grading: pick(&Ranges::GRADING),
            speed: pick(&Ranges::SPEED),
            damping_factor: pick(&Ranges::DAMPING),
            fracture: pick(&[0.0, 1.0]) == 1.0,
            safety: pick(&Ranges::SAFETY),
            budget: 1,
        })
        .collect()
}

/// The cells run, with their outcomes, and the counts by outcome.
#[derive(Default)]
struct Table {
    rows: String,
    counts: std::collections::BTreeMap<&'static str, usize>,
    seconds: f64,
}

impl Table {
    fn run(&mut self, c: &Cell) -> &'static str {
        let (class, detail, secs) = run_cell(c);
        *self.counts.entry(class).or_default() += 1;
        self.seconds += secs;
        let label = label(c);
        let budget = if c.budget > 1 {
            format!(" ({}x budget)", c.budget)
        } else {
            String::new()
        };
        println!(
            "{:<4} {label:<52} {class:<16} {secs:6.1} s  {detail}",
            c.safety
        );
        let _ = writeln!(
            self.rows,
            "| {} | {label}{budget} | {class} | {} | {secs:.1} |",
            c.safety,
            detail.replace('|', "\\|")
        );
        class
    }

    fn markdown(&self, title: &str) -> String {
        let n: usize = self.counts.values().sum();
        let counts: Vec<String> = [RAN, BUDGET, ERROR, SILENT]
            .iter()
            .map(|k| format!("{} {k}", self.counts.get(k).copied().unwrap_or(0)))
            .collect();
        format!(
            "## {title}\n\n{n} cells: {}; {:.0} s of one core in all.\n\n\
             | safety | cell | outcome | error | wall s |\n|---|---|---|---|---|\n{}\n",
            counts.join(", "),
            self.seconds,
            self.rows
        )
    }
}

const INTRO: &str = "# Stability map\n\n\
Written by `cargo run --release --example stability_map` (issue 15 item 1). Each cell is a short \
case (grains of 8–12 mm in a 60 mm box at porosity 0.3, grown at settle's default rate (10,000 \
steps from the shrunken to the full size) and settled for at most 20,000 steps, then compressed to a strain of 0.002 in at most 8,000), one thread. Base: p_n = \
E = 20 GPa (p_t = p_n / 2), element size 0.3 d, ellipticity ≥ 0.5, grading 1:1.5, platen 0.2 m/s, \
the paper's damping (4078 Pa·s), no fracture, the automatic step at safety 0.9. Outcomes: *ran* \
(no NaN, inf or value beyond 1000 E in any csv or summary.json); *stopped: budget* (settle's \
error that the grains had not reached their size in `max_steps`: a limit of this short map, the \
steps that ran were stable); *stopped: error* (any other error, shown); *failed silently* (NaN, \
inf or a blow-up in an output without an error, or a panic). A grain leaving the box is caught by \
the run checks (an error), so it shows as *stopped: error*.\n\n\
Ranges: p_n/E 1, 10, 100, 1000; element size 0.1, 0.2, 0.3, 0.5 d; ellipticity ≥ 0.5, 0.35, \
0.2; grading 1:1.5, 1:5, 1:10, 1:20 (5 % of the mass in fines at d_max/r); platen 0.01, 0.1, \
0.2, 1, 5 m/s; damping 0, 1, 3, 10 × the paper's; fracture off and on; safety 0.5, 0.9, 1.0.\n\n";

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| "docs/stability.md".into());
    let product: usize = args
        .next()
        .map_or(30, |n| n.parse().expect("a number of product cells"));
    let mut alone = Table::default();
    let mut retried = Table::default();
    for c in one_at_a_time() {
        if alone.run(&c) == BUDGET && c.safety == BASE.safety {
            retried.run(&Cell { budget: 5, ..c });
        }
    }
    let mut sampled = Table::default();
    for c in from_the_product(product) {
        sampled.run(&c);
    }
    let mut md = String::from(INTRO);
    md.push_str(&alone.markdown("Each parameter alone, at each safety"));
    md.push_str(
        &retried
            .markdown("The budget-stopped cells at safety 0.9 again, with 5 × the step budgets"),
    );
    md.push_str(&sampled.markdown(&format!(
        "{product} cells drawn from the full product (all parameters at once, seeded)"
    )));
    md.push_str(READING);
    std::fs::write(&path, md).expect("the map is written");
    println!("wrote {path}");
}

/// The reading of the map, kept by hand below the generated tables.
const READING: &str = include_str!("stability_reading.md");
