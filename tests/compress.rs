//! The compress stage end to end on small cases: analytic values and golden files.

use crate::util::*;

/// Copies a config into `d` (as `name`) with its output folder redirected to `out`.
fn config_case(d: &Dir, config: &str, name: &str, output: &str) {
    let path = format!("{}/configs/{config}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    d.write(
        name,
        &text.replace(&format!("output = \"{output}\""), "output = \"out\""),
    );
}

fn block_case(d: &Dir) {
    config_case(
        d,
        "block_confined.toml",
        "block.toml",
        "../out/block_confined",
    );
}

fn tiny_case(d: &Dir) {
    config_case(d, "tiny_granular.toml", "tiny.toml", "../out/tiny-granular");
}

/// The run's summary.json in output folder `out` of `d`.
fn summary(d: &Dir, out: &str) -> serde_json::Value {
    let path = d.path().join(out).join("summary.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The files `names` are byte-identical in output folders `a` and `b` of `d`.
fn assert_same_files(d: &Dir, a: &str, b: &str, names: &[&str]) {
    for f in names {
        let x = std::fs::read(d.path().join(a).join(f)).unwrap();
        let y = std::fs::read(d.path().join(b).join(f)).unwrap();
        assert!(x == y, "{f} differs after resume");
    }
}

/// Runs tiny.toml into `cut`, interrupted at global step `at` (exit 130), resumes it, and checks
/// that its stress_strain.csv and energy.csv are byte-identical to the uninterrupted `full`.
fn cut_resume_and_compare(d: &Dir, at: u64) {
    assert!(
        d.run_interrupted("tiny.toml", "cut", at),
        "ends interrupted"
    );
    let resumed = d.fdem(&["run", "tiny.toml", "--quiet", "--output", "cut", "--resume"]);
    assert_eq!(resumed.status.code(), Some(0), "{}", stderr(&resumed));
    assert_same_files(d, "full", "cut", &["stress_strain.csv", "energy.csv"]);
}

/// Runs `case` in `d` on `threads` and compares its stress_strain.csv with the golden file
/// through `fdem compare` (the golden file copied byte for byte into a reference folder):
/// |result − golden| ≤ 1e-9·max(|result|, |golden|) + 1e-3, the same header, the same rows.
fn assert_matches_golden(d: &Dir, case: &str, threads: &str, golden: &str) {
    let o = d.fdem(&["run", case, "--quiet", "--threads", threads]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let path = format!("{}/tests/data/{golden}", env!("CARGO_MANIFEST_DIR"));
    std::fs::create_dir_all(d.path().join("golden")).unwrap();
    std::fs::copy(path, d.path().join("golden/stress_strain.csv")).unwrap();
    let o = d.fdem(&[
        "compare",
        "golden",
        "out",
        "--only",
        "stress_strain.csv",
        "--rtol",
        "1e-9",
        "--atol",
        "1e-3",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        stderr(&o)
    );
}

/// A solid block filling a frictionless box: constrained modulus λ + 2μ within 3 %, K0 = ν/(1−ν)
/// within 0.02 (plane strain), from the platen's displacement like a user's test.
#[test]
fn solid_block_in_a_box_gives_the_constrained_modulus_and_k0() {
    let d = Dir::new();
    block_case(&d);
    let o = d.fdem(&["run", "block.toml", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = summary(&d, "out");
    let (e, nu) = (20e9f64, 0.2f64);
    let m_exact = e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let m = s["constrained_modulus"].as_f64().unwrap();
    assert!(
        (m - m_exact).abs() / m_exact < 0.03,
        "modulus {m} vs {m_exact}"
    );
    let k0 = s["k0"].as_f64().unwrap();
    assert!((k0 - nu / (1.0 - nu)).abs() < 0.02, "K0 {k0}");
    assert_eq!(s["stages"][0]["ended_by"], "until_strain");
    let csv = std::fs::read_to_string(d.path().join("out/stress_strain.csv")).unwrap();
    // the contract's five columns come first, then fdem's wall and contact columns
    assert!(csv.starts_with(
        "step,time,strain,stress,lateral_stress,bottom_stress,left_stress,right_stress,wall_shear,imbalance,contacts,wall_contacts,coordination\n"
    ));
    // one block pressed by four walls: no contact between particles, four with walls
    let last: Vec<&str> = csv.lines().last().unwrap().split(',').collect();
    assert_eq!(last[10..], ["0", "4", "0e0"], "{last:?}");
}

/// Regression: the block's stress–strain curve against the committed golden file. Tolerance
/// 1e-9 relative (+1e-3 Pa): tight enough to catch any change of the physics, loose enough for a
/// change of the floating-point order. Re-mint deliberately (copy the new file) when the physics
/// is meant to change, saying why in the commit.
#[test]
fn block_stress_strain_matches_golden_file() {
    let d = Dir::new();
    block_case(&d);
    assert_matches_golden(&d, "block.toml", "1", "block_confined_stress_strain.csv");
}

/// Regression on a granular sample: the tiny case (52 particles, 448 triangles) settled,
/// relaxed and compressed, against its committed golden curve, at the same tolerance as the block
/// (1e-9 relative + 1e-3 Pa). Contact between grains amplifies any change of the arithmetic, so a
/// change of the floating-point order also shows here: re-mint deliberately, saying why.
#[test]
fn tiny_granular_stress_strain_matches_golden_file() {
    let d = Dir::new();
    tiny_case(&d);
    assert_matches_golden(&d, "tiny.toml", "2", "tiny_granular_stress_strain.csv");
    assert_static_balance(&d);
}

/// Static balance of the tiny case's walls (`docs/theory.md` eq. 8.1): top + weight/width =
/// bottom + wall shear. The walls carry a fifth of the load by friction here, so dropping the
/// shear (or a sign of any wall) breaks it by 20 % or more. The sample is granular and loaded
/// at a finite rate, so single rows scatter: over the second half of the curve the mean residual
/// stays within 5 % of the platen stress and the median within 10 %.
fn assert_static_balance(d: &Dir) {
    let s = summary(d, "out");
    let c = &s["stages"][2];
    let (weight, width) = (
        c["sample_weight"].as_f64().unwrap(),
        c["box_width"].as_f64().unwrap(),
    );
    assert!(weight > 0.0 && width > 0.0);
    assert_eq!(
        s["warnings"], c["warnings"],
        "the top level lists the stage's warnings"
    );
    let text = std::fs::read_to_string(d.path().join("out/stress_strain.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (e, top, bottom, shear) = (
        col("strain"),
        col("stress"),
        col("bottom_stress"),
        col("wall_shear"),
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let end = rows.last().unwrap()[e];
    let mut res: Vec<f64> = rows
        .iter()
        .filter(|r| r[e] >= 0.5 * end)
        .map(|r| (r[top] + weight / width - r[bottom] - r[shear]) / r[top])
        .collect();
    assert!(res.len() > 20, "{} rows", res.len());
    let mean = res.iter().sum::<f64>() / res.len() as f64;
    res.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    let median = res[res.len() / 2].abs();
    assert!(mean.abs() < 0.05, "mean residual {mean}");
    assert!(median < 0.1, "median residual {median}");
    let carried = rows.last().unwrap()[shear] / rows.last().unwrap()[top];
    assert!(
        carried > 0.1,
        "the walls carry {carried} of the load: the test is not sensitive"
    );
}

/// Ctrl-C (simulated after a fixed step through the library's interrupt hook) flushes the
/// outputs and exits 130 with a checkpoint; `--resume` then finishes the run with outputs
/// byte-identical to an uninterrupted one.
#[test]
fn interrupt_and_resume_give_identical_outputs() {
    let d = Dir::new();
    block_case(&d);
    let text = std::fs::read_to_string(d.path().join("block.toml")).unwrap();
    let text = text.replace(
        "frame_every = 0\n",
        "frame_every = 0.0005\ncheckpoint_every = 7000\nbody_history = [\"block\", \"top\"]\n",
    );
    d.write("block.toml", &text);
    let full = d.fdem(&["run", "block.toml", "--quiet", "--output", "full"]);
    assert_eq!(full.status.code(), Some(0), "{}", stderr(&full));
    // frames at t = 0, then at the first step at or past each multiple of frame_every (there
    // used to be an extra one at step 1), and at the end
    let pvd = std::fs::read_to_string(d.path().join("full/block-confined.pvd")).unwrap();
    let times: Vec<f64> = pvd
        .split("timestep=\"")
        .skip(1)
        .map(|t| t.split('"').next().unwrap().parse().unwrap())
        .collect();
    assert!(times.len() > 4 && times[0] == 0.0, "{times:?}");
    for (k, t) in times.iter().enumerate().take(times.len() - 1).skip(1) {
        let due = k as f64 * 0.0005;
        assert!(
            *t >= due && *t < due + 1e-6,
            "frame {k} at {t} s: {times:?}"
        );
    }
    assert!(
        d.run_interrupted("block.toml", "cut", 30000),
        "ends interrupted"
    );
    assert!(d.path().join("cut/checkpoint.json").exists());
    assert!(
        d.path().join("cut/stress_strain.csv").exists(),
        "outputs are flushed on interruption"
    );
    let resumed = d.fdem(&[
        "run",
        "block.toml",
        "--quiet",
        "--output",
        "cut",
        "--resume",
    ]);
    assert_eq!(resumed.status.code(), Some(0), "{}", stderr(&resumed));
    assert_same_files(
        &d,
        "full",
        "cut",
        &[
            "stress_strain.csv",
            "energy.csv",
            "bodies.csv",
            "block-confined.pvd",
            "frames/block-confined_000003.vtu",
            "frames/block-confined_000008.vtu",
        ],
    );
    // resuming another case is refused
    d.write(
        "other.toml",
        &text.replace("platen_velocity = 0.005", "platen_velocity = 0.004"),
    );
    let o = d.fdem(&[
        "run",
        "other.toml",
        "--quiet",
        "--output",
        "cut",
        "--resume",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// The packing potential vanishes at outline corners: the tiny granular case settles at 2.5× its
/// time step (safety 0.5) without a deep overlap (before the corner fix a particle touching a
/// fan apex of a coarse mesh was kicked at tens of m/s and the depth check failed at safety 0.4).
#[test]
fn settle_is_robust_at_a_long_time_step() {
    let d = Dir::new();
    tiny_case(&d);
    let o = d.fdem(&[
        "run",
        "tiny.toml",
        "--quiet",
        "--set",
        "solver.safety=0.5",
        "--set",
        "solver.check_every=100",
        "--set",
        "stage.load.until_strain=0.001",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = summary(&d, "out");
    let settle = &s["stages"][0];
    assert_eq!(settle["ended_by"], "criterion", "{settle}");
    assert!(
        settle["max_relative_overlap"].as_f64().unwrap() < 0.005,
        "{settle}"
    );
}

/// A stage's `safety` replaces `solver.safety` for that stage only: the tiny case's compress
/// step doubles exactly at 0.4 (solver 0.2), while settle and relax keep theirs.
#[test]
fn stage_safety_sets_that_stage_time_step() {
    let d = Dir::new();
    tiny_case(&d);
    let run = |out: &str, extra: &[&str]| {
        let mut args = vec!["run", "tiny.toml", "--quiet", "--output", out];
        args.extend_from_slice(&["--set", "stage.load.until_strain=0.0005"]);
        args.extend_from_slice(extra);
        let o = d.fdem(&args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        summary(&d, out)["stages"]
            .as_array()
            .unwrap()
            .iter()
            .map(|st| st["time_step"].as_f64().unwrap())
            .collect::<Vec<f64>>()
    };
    let base = run("base", &[]);
    let long = run("long", &["--set", "stage.load.safety=0.4"]);
    assert_eq!(base.len(), 3);
    assert_eq!((base[0], base[1]), (long[0], long[1]));
    assert!((long[2] / base[2] - 2.0).abs() < 1e-12, "{base:?} {long:?}");
}

/// Resuming in the middle of a compress stage with uniform and selective mass scaling (and
/// selective scaling in settle and relax before it) restores the scaled masses and the weights
/// exactly: byte-identical outputs.
#[test]
fn resume_with_mass_scaling_gives_identical_outputs() {
    let d = Dir::new();
    tiny_case(&d);
    let text = std::fs::read_to_string(d.path().join("tiny.toml")).unwrap();
    let text = text
        .replace(
            "max_steps = 40000\n",
            "max_steps = 40000\nselective_mass_scaling = 0.05\n",
        )
        .replace(
            "mass_scaling = 16.0\n",
            "mass_scaling = 16.0\nselective_mass_scaling = 0.05\n",
        )
        .replace(
            "energy_every = 0\n",
            "energy_every = 500\ncheckpoint_every = 5000\n",
        );
    assert_eq!(text.matches("selective_mass_scaling").count(), 3);
    d.write("tiny.toml", &text);
    let full = d.fdem(&["run", "tiny.toml", "--quiet", "--output", "full"]);
    assert_eq!(full.status.code(), Some(0), "{}", stderr(&full));
    let s = summary(&d, "full");
    let stages = s["stages"].as_array().unwrap();
    for st in stages {
        let sel = &st["selective_mass_scaling"];
        assert!(sel["triangles"].as_u64().unwrap() > 0, "{st}");
        assert!(sel["added_mass_fraction"].as_f64().unwrap() < 0.02, "{st}");
    }
    // interrupt a third of the way into the compress stage
    let start: u64 = stages[..2]
        .iter()
        .map(|st| st["steps"].as_u64().unwrap())
        .sum();
    let at = start + stages[2]["steps"].as_u64().unwrap() / 3;
    cut_resume_and_compare(&d, at);
}

/// Mass scaling is exactly a faster loading: the tiny case compressed under κ = 16 at v/4
/// (viscosity × 4, step × 4) retraces the true-mass test at v step for step. With √κ a power of
/// two every product is exact, so strain, stress and lateral stress agree byte for byte and only
/// the time runs 4× slower.
#[test]
fn mass_scaling_retraces_the_true_mass_test_at_a_faster_platen() {
    let d = Dir::new();
    tiny_case(&d);
    let text = std::fs::read_to_string(d.path().join("tiny.toml")).unwrap();
    assert!(text.contains("platen_velocity = 0.1\n") && text.contains("mass_scaling = 16.0\n"));
    let run = |out: &str, set: &str| {
        let o = d.fdem(&["run", "tiny.toml", "--quiet", "--output", out, "--set", set]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        std::fs::read_to_string(d.path().join(out).join("stress_strain.csv")).unwrap()
    };
    let scaled = run("scaled", "stage.load.platen_velocity=0.025");
    let true_mass = run("true", "stage.load.mass_scaling=1.0");
    let (a, b): (Vec<&str>, Vec<&str>) = (scaled.lines().collect(), true_mass.lines().collect());
    assert_eq!(a.len(), b.len());
    assert!(a.len() > 20, "{scaled}");
    let t0 = |row: &str| row.split(',').nth(1).unwrap().parse::<f64>().unwrap();
    let (start_a, start_b) = (t0(a[1]), t0(b[1]));
    for (ra, rb) in a.iter().zip(&b).skip(1) {
        let (fa, fb): (Vec<&str>, Vec<&str>) = (ra.split(',').collect(), rb.split(',').collect());
        assert_eq!((fa[0], fa[2], fa[3], fa[4]), (fb[0], fb[2], fb[3], fb[4]));
        let (ta, tb) = (t0(ra) - start_a, t0(rb) - start_b);
        // the clock sums different steps onto the same start time: equal to round-off only
        assert!(
            (ta - 4.0 * tb).abs() <= 1e-9 * ta.abs().max(1e-30),
            "{ra} / {rb}"
        );
    }
}

/// The tiny case with energy rows every 500 steps and checkpoints every `every` steps, run whole
/// into `full`.
fn tiny_run_with_checkpoints(every: u64) -> Dir {
    let d = Dir::new();
    tiny_case(&d);
    let text = std::fs::read_to_string(d.path().join("tiny.toml")).unwrap();
    d.write(
        "tiny.toml",
        &text.replace(
            "energy_every = 0\n",
            &format!("energy_every = 500\ncheckpoint_every = {every}\n"),
        ),
    );
    let full = d.fdem(&["run", "tiny.toml", "--quiet", "--output", "full"]);
    assert_eq!(full.status.code(), Some(0), "{}", stderr(&full));
    d
}

/// Resuming between two steps of the particles' growth where settle looks at the last step's
/// overlaps (every tenth step: it pauses the growth while one is too deep) gives byte-identical
/// outputs: the checkpoint carries the last step's pair results. Cut at step 2300 of the tiny
/// case, a resumed run without them grew on where the whole run paused.
#[test]
fn resume_at_a_growth_check_gives_identical_outputs() {
    let d = tiny_run_with_checkpoints(2000);
    let settle = &summary(&d, "full")["stages"][0];
    assert!(settle["steps"].as_u64().unwrap() > 3000, "{settle}");
    cut_resume_and_compare(&d, 2300);
    assert_same_files(&d, "full", "cut", &["frames/tiny-granular_000001.vtu"]);
}

/// Resuming in the middle of a relax stage under kinetic damping (the energy of the last step and
/// the cycle state are in the checkpoint) gives byte-identical outputs and the same resets.
#[test]
fn resume_in_kinetic_damping_relax_gives_identical_outputs() {
    let d = tiny_run_with_checkpoints(5000);
    let s = summary(&d, "full");
    let stages = s["stages"].as_array().unwrap();
    let resets = stages[1]["kinetic_damping_resets"].as_u64().unwrap();
    assert!(resets > 2, "{}", stages[1]);
    let at = stages[0]["steps"].as_u64().unwrap() + stages[1]["steps"].as_u64().unwrap() / 2;
    cut_resume_and_compare(&d, at);
    let again = summary(&d, "cut");
    assert_eq!(again["stages"][1]["kinetic_damping_resets"], resets);
    assert_eq!(again["stages"][1]["steps"], stages[1]["steps"]);
}

/// The whole pipeline on a small generated sample: files and columns of the contract, overlap
/// after settling under 1 % of the solid area, and stress_strain.csv identical for 1 and 2 threads.
#[test]
fn small_sample_pipeline_end_to_end() {
    let d = Dir::new();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/small_compression.toml"
    ))
    .unwrap();
    d.write(
        "small.toml",
        &text
            .replace("output = \"../out/small-compression\"", "output = \"out\"")
            .replace("until_strain = 0.01", "until_strain = 0.004")
            // the pipeline and the thread count are under test here, not inertia: 4x fewer steps
            .replace(
                "record_every = 200",
                "record_every = 200\nmass_scaling = 16.0",
            ),
    );
    for (out, t) in [("t1", "1"), ("t2", "2")] {
        let o = d.fdem(&[
            "run",
            "small.toml",
            "--quiet",
            "--output",
            out,
            "--threads",
            t,
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let a = std::fs::read(d.path().join("t1/stress_strain.csv")).unwrap();
    assert!(
        a == std::fs::read(d.path().join("t2/stress_strain.csv")).unwrap(),
        "stress_strain.csv depends on the thread count"
    );
    for f in [
        "summary.json",
        "energy.csv",
        "bodies.csv",
        "stress_strain.csv",
        "stress_strain.png",
        "sample.vtu",
        "sample_inflated.vtu",
        "small-compression.pvd",
        "frames/small-compression_000000.vtu",
    ] {
        assert!(d.path().join("t1").join(f).exists(), "{f} missing");
    }
    let s = summary(&d, "t1");
    for k in [
        "fdem_version",
        "case",
        "seed",
        "threads",
        "particles",
        "triangles",
        "nodes",
        "joints",
        "sample",
        "stages",
        "constrained_modulus",
        "k0",
    ] {
        assert!(s.get(k).is_some(), "summary.json lacks {k}");
    }
    let settle = &s["stages"][0];
    assert_eq!(settle["ended_by"], "criterion", "{settle}");
    assert!(
        settle["overlap_area_fraction"].as_f64().unwrap() < 0.01,
        "{settle}"
    );
    for st in s["stages"].as_array().unwrap() {
        for k in [
            "name",
            "steps",
            "time_step",
            "sim_time",
            "wall_seconds",
            "element_steps_per_second",
            "ended_by",
        ] {
            assert!(st.get(k).is_some(), "stage lacks {k}: {st}");
        }
    }
    let energy = std::fs::read_to_string(d.path().join("t1/energy.csv")).unwrap();
    assert!(energy.starts_with("step,time,kinetic,strain,contact,work,dissipated\n"));
}

/// Equilibrium before loading (issue 13): with the force criterion the tiny case's relax ends with
/// the unbalanced-force ratio below 1e-3; compress then starts in balance (no start warning: walls
/// within 2 % of their forces, force ratio below 1 %), and with true masses at 0.1 m/s the walls
/// stay within 10 % of static balance over the modulus window and the modulus is positive.
#[test]
fn relax_to_the_force_criterion_starts_compress_in_balance() {
    let d = Dir::new();
    tiny_case(&d);
    let o = d.fdem(&[
        "run",
        "tiny.toml",
        "--quiet",
        "--set",
        "stage.relax.until_force_ratio=0.001",
        "--set",
        "stage.load.mass_scaling=1",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = summary(&d, "out");
    let relax = &s["stages"][1];
    assert_eq!(relax["ended_by"], "criterion");
    assert!(relax["force_ratio"].as_f64().unwrap() < 1e-3, "{relax}");
    let load = &s["stages"][2];
    let start = &load["start"];
    assert!(start["wall_imbalance"].as_f64().unwrap() < 0.02, "{start}");
    assert!(start["force_ratio"].as_f64().unwrap() < 0.01, "{start}");
    let warnings = load["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .all(|w| !w.as_str().unwrap().contains("out of equilibrium")),
        "{warnings:?}"
    );
    assert!(load["constrained_modulus"].as_f64().unwrap() > 0.0);
    assert!(load["max_imbalance"].as_f64().unwrap() < 0.1, "{load}");
}

/// `--resume` on a run that finished under the same settings says so and rewrites nothing (it
/// used to rerun the tail from the last checkpoint); under other settings it is not kept.
#[test]
fn resume_of_a_finished_run_does_nothing() {
    let d = Dir::new();
    block_case(&d);
    let every = "output.checkpoint_every=1000";
    let o = d.fdem(&["run", "block.toml", "--quiet", "--set", every]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let csv = d.path().join("out").join("stress_strain.csv");
    let before = std::fs::metadata(&csv).unwrap().modified().unwrap();
    let again = d.fdem(&["run", "block.toml", "--resume", "--set", every]);
    assert_eq!(again.status.code(), Some(0), "{}", stderr(&again));
    assert!(
        stderr(&again).contains("finished earlier"),
        "{}",
        stderr(&again)
    );
    assert_eq!(std::fs::metadata(&csv).unwrap().modified().unwrap(), before);
    // other settings: not taken for finished (the checkpoint decides, as before)
    let other = d.fdem(&[
        "run",
        "block.toml",
        "--resume",
        "--set",
        every,
        "--set",
        "run.seed=99",
    ]);
    assert!(
        !stderr(&other).contains("finished earlier"),
        "{}",
        stderr(&other)
    );
}

/// The tiny case with its energy tracked (every 1,000 steps): the ledger of a damped,
/// frictional granular run closes. Over relax and over load, end energy + dissipation − start
/// energy − work stays within 6 % of start energy plus work (measured: −3.1 % and +4.4 %,
/// `docs/stability.md` § "Energy balance"), read from energy.csv; and no stage is warned about
/// created energy. A dissipation booked twice or a work term dropped breaks it by far more.
#[test]
fn a_damped_granular_run_closes_its_energy_balance() {
    let d = Dir::new();
    tiny_case(&d);
    let s = d.run_summary("tiny.toml", "out", &["output.energy_every=1000"]);
    let csv = String::from_utf8(d.read("out", "energy.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let stages = s["stages"].as_array().unwrap();
    let mut start = 0.0;
    for st in stages {
        let end = start + st["steps"].as_f64().unwrap();
        let kind = st["kind"].as_str().unwrap();
        assert!(st.get("energy_warning").is_none(), "{st}");
        let within: Vec<&Vec<f64>> = rows
            .iter()
            .filter(|r| r[0] >= start && r[0] <= end)
            .collect();
        start = end;
        if kind == "settle" {
            continue; // growth feeds energy in
        }
        let (a, b) = (within[0], within[within.len() - 1]);
        let e = |r: &Vec<f64>| r[2] + r[3] + r[4];
        let work = b[5] - a[5];
        let created = e(b) + (b[6] - a[6]) - e(a) - work;
        let budget = e(a) + work.max(0.0);
        assert!(
            (created / budget).abs() < 0.06,
            "stage {kind}: created {created:e} of {budget:e} J/m"
        );
    }
    let warnings = s["warnings"].as_array().unwrap();
    assert!(
        !warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("created energy")),
        "{warnings:?}"
    );
}
