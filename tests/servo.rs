//! Servo walls and the biaxial stage: an elastic block in a box of walls, run by the real
//! executable — the outputs are independent of the thread count and survive an interruption
//! byte for byte; bad servo and biaxial settings are refused with exit 2, naming key and line.

use crate::util::*;

/// The elastic 0.1 m block of the verification problems in a box of four walls, under a
/// biaxial stage at 1 MPa.
fn block_case(extra_output: &str) -> String {
    let wall = |name: &str, poly: &str| {
        format!("[[body]]\nname = \"{name}\"\npolygon = {poly}\nmotion = \"fixed\"\nelement_size = 0.02\n")
    };
    format!(
        "[run]\nname = \"block\"\noutput = \"out\"\n\
         [materials.rock]\ndamping = 80000.0\n[contact]\nfriction_angle = 0.0\nnormal_penalty = 200e9\n\
         [solver]\nsafety = 0.2\n\
         [[body]]\nname = \"block\"\npolygon = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]\nelement_size = 0.025\n\
         {}{}{}{}\
         [[stage]]\nname = \"shear\"\nkind = \"biaxial\"\nconfining_stress = 1e6\nplaten_velocity = 0.005\n\
         until_strain = 1e-4\nrecord_every = 50\nmax_steps = 100000\n\
         [output]\nenergy_every = 100\n{extra_output}",
        wall("bottom", "[[-0.02, -0.02], [0.12, -0.02], [0.12, 0.0], [-0.02, 0.0]]"),
        wall("top", "[[-0.02, 0.1], [0.12, 0.1], [0.12, 0.12], [-0.02, 0.12]]"),
        wall("left", "[[-0.02, 0.0], [0.0, 0.0], [0.0, 0.1], [-0.02, 0.1]]"),
        wall("right", "[[0.1, 0.0], [0.12, 0.0], [0.12, 0.1], [0.1, 0.1]]"),
    )
}

#[test]
fn biaxial_consolidates_then_shears_at_the_confining_stress() {
    let d = Dir::new();
    d.write("case.toml", &block_case(""));
    d.run_ok("case.toml", "a", "1");
    let csv = String::from_utf8(d.read("a", "biaxial.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(
            "step,time,axial_strain,volumetric_strain,sigma1,sigma3,q,p,left_x,right_x,servo_error,contacts,wall_contacts,coordination"
        )
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 10, "{} rows", rows.len());
    // the first row is the end of consolidation: isotropic at 1 MPa within the tolerance
    let first = &rows[0];
    assert_eq!(first[2], 0.0);
    assert!(
        (first[4] - 1e6).abs() < 1e4 && (first[5] - 1e6).abs() < 1e4,
        "{first:?}"
    );
    // the last row: the axial strain reached, q = σ1 − σ3 grown by about E' ε, σ3 held
    let last = rows.last().unwrap();
    assert!(last[2] >= 1e-4, "{last:?}");
    let e_ps = 20e9 / (1.0 - 0.04);
    assert!(
        (last[6] - e_ps * last[2]).abs() < 0.05 * e_ps * last[2],
        "{last:?}"
    );
    assert!((last[5] - 1e6).abs() < 0.05e6, "{last:?}");
    assert!((last[6] - (last[4] - last[5])).abs() <= 1e-9 * last[4]);
    let s: serde_json::Value = serde_json::from_slice(&d.read("a", "summary.json")).unwrap();
    let st = &s["stages"][0];
    assert_eq!(st["kind"], "biaxial");
    assert!(st["consolidation_steps"].as_u64().unwrap() > 0);
    let young = st["young"].as_f64().unwrap();
    assert!((young / 20e9 - 1.0).abs() < 0.02, "{young}");
    assert_eq!(st["servo"][0]["body"], "left");
    assert_eq!(st["servo"][0]["target_stress"], 1e6);
}

#[test]
fn biaxial_outputs_do_not_depend_on_the_threads() {
    let d = Dir::new();
    d.write("case.toml", &block_case(""));
    d.run_ok("case.toml", "one", "1");
    d.run_ok("case.toml", "two", "2");
    for f in ["biaxial.csv", "energy.csv"] {
        assert!(d.read("one", f) == d.read("two", f), "{f} differs");
    }
}

#[test]
fn biaxial_resumes_identically_in_both_phases() {
    let d = Dir::new();
    d.write("case.toml", &block_case("checkpoint_every = 3000\n"));
    d.run_ok("case.toml", "full", "1");
    // 2000: consolidating; 9000: shearing
    d.assert_resumes_identically(
        "case.toml",
        "full",
        &[2000, 9000],
        &["biaxial.csv", "energy.csv"],
    );
}

#[test]
fn bad_servo_and_biaxial_settings_are_refused() {
    let case = block_case("");
    refused(
        &case.replace("confining_stress = 1e6", "confining_stress = -1e6"),
        &["stage.shear.confining_stress", "case.toml:", "must be > 0"],
    );
    refused(
        &case.replace("name = \"left\"", "name = \"side\""),
        &["stage.shear.kind", "missing: left"],
    );
    refused(
        &case.replace("kind = \"biaxial\"", "kind = \"compress\""),
        &["stage.shear.confining_stress", "belongs to biaxial stages"],
    );
    refused(
        &case.replace(
            "until_strain = 1e-4",
            "until_strain = 1e-4\nmodulus_from = \"top\"",
        ),
        &["stage.shear.modulus_from", "not a key of a biaxial stage"],
    );
    refused(
        &case.replacen("motion = \"fixed\"", "motion = { servo_stress = -5.0 }", 1),
        &["servo_stress", "must be > 0"],
    );
    refused(
        &case.replacen(
            "motion = \"fixed\"",
            "motion = { servo_stress = 1e6, speed = 1.0 }",
            1,
        ),
        &["body", "unknown motion"],
    );
}
