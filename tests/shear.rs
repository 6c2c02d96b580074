//! The direct shear stage: two stacked elastic blocks in a shear box, run by the real
//! executable — the sliding interface gives τ/σ_n = tan φ under the held normal stress, the
//! outputs are independent of the thread count and survive an interruption in either phase
//! byte for byte; a shear box in the wrong stage and bad shear settings are refused with exit
//! 2, naming key and line.

use crate::util::*;

/// tan φ of the blocks' contact (φ = 30°).
fn mu() -> f64 {
    30f64.to_radians().tan()
}

/// The two 0.1 × 0.05 m blocks of the verification problem in a shear box of `[[body]]`
/// entries (frictionless walls), sheared by 50 µm under 1 MPa.
fn block_case(extra_output: &str) -> String {
    let body = |name: &str, poly: &str, motion: &str, size: f64| {
        format!("[[body]]\nname = \"{name}\"\npolygon = {poly}\nmotion = {motion}\nelement_size = {size}\n")
    };
    format!(
        "[run]\nname = \"blocks\"\noutput = \"out\"\n\
         [materials.rock]\ndamping = 80000.0\n[contact]\nfriction_angle = 30.0\nwall_friction_angle = 0.0\n\
         normal_penalty = 200e9\n[solver]\nsafety = 0.2\n{}{}{}{}{}\
         [[stage]]\nname = \"shear\"\nkind = \"shear\"\nnormal_stress = 1e6\nshear_velocity = 0.01\n\
         until_displacement = 5e-5\ngravity = [0.0, 0.0]\nrecord_every = 50\nmax_steps = 200000\n\
         [output]\nenergy_every = 100\n{extra_output}",
        body("below", "[[0.0, 0.0], [0.1, 0.0], [0.1, 0.05], [0.0, 0.05]]", "\"free\"", 0.025),
        body("above", "[[0.0, 0.05], [0.1, 0.05], [0.1, 0.1], [0.0, 0.1]]", "\"free\"", 0.025),
        body("lower", "[[-0.02, -0.02], [0.12, -0.02], [0.12, 0.048], [0.1, 0.048], [0.1, 0.0], [0.0, 0.0], [0.0, 0.048], [-0.02, 0.048]]", "\"fixed\"", 0.02),
        body("upper", "[[-0.03, 0.052], [0.0, 0.052], [0.0, 0.14], [0.1, 0.14], [0.1, 0.052], [0.13, 0.052], [0.13, 0.16], [-0.03, 0.16]]", "\"fixed\"", 0.02),
        body("top", "[[0.0, 0.1], [0.1, 0.1], [0.1, 0.12], [0.0, 0.12]]", "\"fixed\"", 0.02),
    )
}

fn rows(csv: &str) -> Vec<Vec<f64>> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

#[test]
fn sliding_blocks_give_tan_phi_under_the_held_normal_stress() {
    let d = Dir::new();
    d.write("case.toml", &block_case(""));
    d.run_ok("case.toml", "a", "1");
    let csv = String::from_utf8(d.read("a", "shear.csv")).unwrap();
    assert_eq!(
        csv.lines().next(),
        Some("step,time,shear_displacement,shear_stress,normal_stress,normal_displacement,contacts,wall_contacts,coordination")
    );
    let rows = rows(&csv);
    assert!(rows.len() > 10, "{} rows", rows.len());
    // the first row is the end of consolidation: no displacement, σ_n within the tolerance
    assert_eq!(rows[0][2], 0.0);
    assert!((rows[0][4] - 1e6).abs() <= 5e3, "{:?}", rows[0]);
    // the platen holds σ_n on the shrinking plane: within the servo's 5 % overshoot bound
    // while the blocks load elastically (they tilt and the platen lags), within its 0.5 %
    // steady-state tolerance once the interface slides
    for r in &rows {
        assert!((r[4] - 1e6).abs() < 5e4, "{r:?}");
        if r[2] >= 2e-5 {
            assert!((r[4] - 1e6).abs() < 5e3, "{r:?}");
        }
    }
    // the end: the displacement reached, the interface sliding at μ
    let last = rows.last().unwrap();
    assert!(last[2] >= 5e-5, "{last:?}");
    assert!((last[3] / last[4] / mu() - 1.0).abs() < 0.01, "{last:?}");
    // the two blocks touch each other (Z = 2 · 1 / 2) and the box: each its half, the upper
    // one the platen
    assert_eq!(last[6..], [1.0, 3.0, 1.0], "{last:?}");
    let s: serde_json::Value = serde_json::from_slice(&d.read("a", "summary.json")).unwrap();
    let st = &s["stages"][0];
    assert_eq!(st["kind"], "shear");
    assert_eq!(st["ended_by"], "until_displacement");
    assert!(st["consolidation_steps"].as_u64().unwrap() > 0);
    let residual = st["residual_stress_ratio"].as_f64().unwrap();
    assert!((residual / mu() - 1.0).abs() < 0.01, "{residual}");
    let peak = st["peak_stress_ratio"].as_f64().unwrap();
    assert!(peak >= residual && peak < 1.05 * mu(), "{peak}");
    let phi = st["phi_residual"].as_f64().unwrap();
    assert!((phi - 30.0).abs() < 0.3, "{phi}");
    assert_eq!(st["normal_stress"], 1e6);
    assert!(st["max_servo_error"].as_f64().unwrap() < 0.05);
    assert_eq!(st["servo"][0]["body"], "top");
}

#[test]
fn shear_outputs_do_not_depend_on_the_threads() {
    let d = Dir::new();
    d.write("case.toml", &block_case(""));
    d.run_ok("case.toml", "one", "1");
    d.run_ok("case.toml", "two", "2");
    for f in ["shear.csv", "energy.csv"] {
        assert!(d.read("one", f) == d.read("two", f), "{f} differs");
    }
}

#[test]
fn shear_resumes_identically_in_both_phases() {
    let d = Dir::new();
    d.write("case.toml", &block_case("checkpoint_every = 2000\n"));
    d.run_ok("case.toml", "full", "1");
    let s: serde_json::Value = serde_json::from_slice(&d.read("full", "summary.json")).unwrap();
    let consolidation = s["stages"][0]["consolidation_steps"].as_u64().unwrap();
    let steps = s["stages"][0]["steps"].as_u64().unwrap();
    assert!(
        consolidation > 1000 && steps > consolidation + 1000,
        "{consolidation} {steps}"
    );
    // one cut while consolidating, one while shearing
    let cuts = [consolidation / 2, (consolidation + steps) / 2];
    d.assert_resumes_identically("case.toml", "full", &cuts, &["shear.csv", "energy.csv"]);
}

/// A small generated sample in `container` with one stage of `kind` (and its `keys`).
fn sample_case(container: &str, kind: &str, keys: &str) -> String {
    format!(
        "[materials.rock]\n[sample]\nbox = [0.05, 0.05]\nporosity = 0.2\ngrading = [{{ d = [0.006, 0.012], fraction = 1.0 }}]\n\
         shrink = 0.5\nwall_thickness = 0.005\n{container}\
         [[stage]]\nname = \"s\"\nkind = \"{kind}\"\n{keys}"
    )
}

#[test]
fn bad_shear_settings_are_refused() {
    let case = block_case("");
    refused(
        &case.replace("normal_stress = 1e6", "normal_stress = -1e6"),
        &["stage.shear.normal_stress", "case.toml:", "must be > 0"],
    );
    refused(
        &case.replace("normal_stress = 1e6", "normal_stress = 0.0"),
        &["stage.shear.normal_stress", "must be > 0"],
    );
    refused(
        &case.replace("shear_velocity = 0.01", "shear_velocity = 0.0"),
        &["stage.shear.shear_velocity", "case.toml:", "must be > 0"],
    );
    refused(
        &case.replace("until_displacement = 5e-5", "until_displacement = 0.0"),
        &["stage.shear.until_displacement", "must be > 0"],
    );
    refused(
        &case.replace("until_displacement = 5e-5", "until_displacement = 0.03"),
        &["stage.shear.until_displacement", "more than 0.2", "0.1 m"],
    );
    refused(
        &case.replace("name = \"upper\"", "name = \"side\""),
        &["stage.shear.kind", "needs a shear box", "missing: upper"],
    );
    refused(
        &case.replace(
            "until_displacement = 5e-5",
            "until_displacement = 5e-5\nuntil_strain = 0.1",
        ),
        &["stage.shear.until_strain", "not a key of a shear stage"],
    );
    refused(
        &case.replace("kind = \"shear\"", "kind = \"dynamic\""),
        &["stage.shear.normal_stress", "belongs to shear stages"],
    );
}

#[test]
fn a_shear_box_only_serves_a_shear_stage() {
    let shear_box = "container = \"shear_box\"\n";
    for kind in ["compress", "biaxial"] {
        refused(
            &sample_case(shear_box, kind, ""),
            &[
                "stage.s.kind",
                "case.toml:",
                "needs the box of four walls",
                "shear_box",
            ],
        );
    }
    refused(
        &sample_case("", "shear", ""),
        &["stage.s.kind", "needs a shear box", "missing: lower, upper"],
    );
    refused(
        &sample_case("container = \"round\"\n", "settle", ""),
        &["sample.container", "unknown container", "shear_box"],
    );
    refused(
        &sample_case(
            "container = \"shear_box\"\nshear_gap = 0.006\n",
            "shear",
            "",
        ),
        &["sample.shear_gap", "below the smallest particle"],
    );
    refused(
        &sample_case("shear_gap = 0.001\n", "settle", ""),
        &["sample.shear_gap", "only with sample.container"],
    );
    // the default until_displacement (a tenth of the width) and a generated box check clean
    let d = Dir::new();
    d.write("case.toml", &sample_case(shear_box, "shear", ""));
    let o = d.fdem(&["check", "case.toml"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn granular_direct_shear_consolidates_dilates_and_mobilises_friction() {
    // configs/direct_shear.toml in a 0.05 m box, sheared by 0.2 mm instead of 2 mm
    let d = Dir::new();
    d.write("case.toml", include_str!("../configs/direct_shear.toml"));
    let o = d.fdem(&[
        "run",
        "case.toml",
        "--quiet",
        "--output",
        "g",
        "--set",
        "stage.shear.until_displacement=2e-4",
        // the config's first, narrower box (52 particles) keeps the test fast
        "--set",
        "sample.box=[0.05, 0.05]",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let csv = String::from_utf8(d.read("g", "shear.csv")).unwrap();
    let rows = rows(&csv);
    assert!(rows.len() > 5, "{} rows", rows.len());
    assert_eq!(rows[0][2], 0.0);
    // consolidated to the target within the servo tolerance (0.5 %)
    let target = 1e6;
    assert!(
        (rows[0][4] - target).abs() <= 5e-3 * target,
        "{:?}",
        rows[0]
    );
    let s: serde_json::Value = serde_json::from_slice(&d.read("g", "summary.json")).unwrap();
    let st = &s["stages"][2];
    assert_eq!(st["kind"], "shear");
    assert_eq!(st["ended_by"], "until_displacement");
    let last = rows.last().unwrap();
    assert!(last[2] >= 2e-4, "{last:?}");
    // the dense sample dilates: the platen rises
    assert!(last[5] > 0.0, "{last:?}");
    // interlocking mobilises more than the contact friction (30°), less than it plus the
    // steepest dilatancy (45°) gives
    let mu = 30f64.to_radians().tan();
    let peak = st["peak_stress_ratio"].as_f64().unwrap();
    assert!(peak > mu && peak < 75f64.to_radians().tan(), "{peak}");
    let phi = st["phi_peak"].as_f64().unwrap();
    assert!((phi.to_radians().tan() - peak).abs() < 1e-12 * peak);
}
