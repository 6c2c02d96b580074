//! The mechanics core through the binary: the verification suite, thread-count determinism on a
//! contact-heavy scene, and the energy balance of a damped, frictional run.

use crate::util::*;

#[test]
fn quick_verification_suite_passes() {
    let d = Dir::new();
    let o = d.fdem(&["verify", "--quick", "--output", "v"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}\n{}", stderr(&o));
    let csv = std::fs::read_to_string(d.path().join("v/verify.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(rows.len() >= 15, "{csv}");
    assert!(rows.iter().all(|r| r.ends_with(",true")), "{csv}");
    for p in [
        "patch test",
        "rigid rotation",
        "uniaxial stress",
        "wave in a bar",
        "block on incline",
        "head-on collision",
        "penetration",
        "confined block",
    ] {
        assert!(csv.contains(p), "{p} missing from verify.csv");
    }
}

/// A settle (gradual inflation with velocity resets) then a dynamic stage under gravity: many
/// contacts, friction, damping.
fn contact_heavy() -> String {
    format!(
        "{}
[[stage]]
name = \"settle\"
kind = \"settle\"
inflation_steps = 300
max_steps = 1500
[[stage]]
name = \"fall\"
kind = \"dynamic\"
max_steps = 1500
record_every = 50
[output]
body_history = [\"p0\", \"p3\", \"p7\", \"top\"]
energy_every = 100
frame_every = 0
",
        SMALL_SAMPLE.replace("porosity = 0.2", "porosity = 0.7\nshrink = 0.8")
    )
}

#[test]
fn one_and_two_threads_give_identical_bytes() {
    let d = Dir::new();
    d.write("case.toml", &contact_heavy());
    for (out, t) in [("t1", "1"), ("t2", "2")] {
        let o = d.fdem(&[
            "run",
            "case.toml",
            "--quiet",
            "--output",
            out,
            "--threads",
            t,
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    for f in [
        "bodies.csv",
        "energy.csv",
        "frames/small_000001.vtu",
        "sample_inflated.vtu",
    ] {
        let a = std::fs::read(d.path().join("t1").join(f)).unwrap();
        let b = std::fs::read(d.path().join("t2").join(f)).unwrap();
        assert!(a == b, "{f} differs between 1 and 2 threads");
    }
    let bodies = std::fs::read_to_string(d.path().join("t1/bodies.csv")).unwrap();
    assert!(bodies.starts_with("step,time,body,x,y,vx,vy,rotation,fx,fy\n"));
    assert!(bodies.lines().count() > 50);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("t1/summary.json")).unwrap())
            .unwrap();
    let settle = &s["stages"][0];
    assert!(
        settle["contact_pairs"].as_u64().unwrap() > 30,
        "not contact-heavy: {settle}"
    );
}

#[test]
fn energy_balance_with_friction_and_damping_within_one_percent() {
    let d = Dir::new();
    d.write(
        "case.toml",
        "[materials.rock]\ndamping = 20000.0\n[contact]\nfriction_angle = 30.0\n\
         [[body]]\nname = \"block\"\npolygon = [[0.0, 0.001], [0.05, 0.001], [0.05, 0.051], [0.0, 0.051]]\nvelocity = [1.0, -0.5]\nelement_size = 0.0125\n\
         [[body]]\nname = \"floor\"\npolygon = [[-0.1, -0.05], [0.4, -0.05], [0.4, 0.0], [-0.1, 0.0]]\nmotion = \"fixed\"\nelement_size = 0.05\n\
         [[stage]]\nname = \"slide\"\nkind = \"dynamic\"\nduration = 0.05\n\
         [output]\nenergy_every = 500\nframe_every = 0\n",
    );
    let o = d.fdem(&["run", "case.toml", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let csv = std::fs::read_to_string(d.path().join("out/case/energy.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let first = &rows[0];
    let e0 = first[2] + first[3] + first[4];
    let last = rows.last().unwrap();
    let (dissipated, work) = (last[6], last[5]);
    assert!(
        dissipated > 0.5 * e0,
        "friction and damping should take most of the energy: {last:?}"
    );
    for r in &rows {
        let balance = r[2] + r[3] + r[4] + r[6] - r[5];
        assert!(
            (balance - e0).abs() < 0.01 * (e0 + work.abs()),
            "row {r:?}: balance {balance} vs {e0}"
        );
    }
}

/// A free block placed half inside a fixed floor: `fdem check` warns that the two overlap as
/// placed (with the overlap's area), the run stops within its first steps with exit code 1 and
/// says when and where (an inverted element of the block), and summary.json keeps both. The
/// same block resting on the floor along an edge is not warned.
#[test]
fn bodies_that_overlap_as_placed_are_warned_and_the_instability_is_located() {
    let case = |y0: f64| {
        format!(
            "[run]\nname = \"overlap\"\noutput = \"out\"\n\
             [materials.rock]\ndensity = 2500.0\nyoung = 1e9\npoisson = 0.25\n\
             [[body]]\nname = \"floor\"\nmotion = \"fixed\"\n\
             polygon = [[-0.1, -0.1], [0.2, -0.1], [0.2, 0.0], [-0.1, 0.0]]\n\
             [[body]]\nname = \"block\"\n\
             polygon = [[0.0, {y0}], [0.1, {y0}], [0.1, {y1}], [0.0, {y1}]]\n\
             [[stage]]\nkind = \"dynamic\"\nduration = 0.001\ngravity = [0.0, -9.81]\n\
             [output]\nframe_every = 0\n",
            y1 = y0 + 0.1
        )
    };
    let d = Dir::new();
    d.write("deep.toml", &case(-0.05));
    d.write("resting.toml", &case(0.0));
    let check = d.fdem(&["check", "deep.toml"]);
    let printed = String::from_utf8_lossy(&check.stdout).to_string();
    assert_eq!(check.status.code(), Some(0), "{printed}");
    assert!(
        printed.contains("bodies 'floor' and 'block' overlap as placed (5.000e-3 m², 50.0 %"),
        "{printed}"
    );
    let resting = d.fdem(&["check", "resting.toml"]);
    assert!(!String::from_utf8_lossy(&resting.stdout).contains("overlap as placed"));
    let o = d.fdem(&["run", "deep.toml", "--quiet"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("step ") && err.contains("inverted element") && err.contains("'block'"),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&d.read("out", "summary.json")).unwrap();
    assert!(summary["error"]
        .as_str()
        .unwrap()
        .contains("inverted element"));
    assert!(summary["warnings"][0]
        .as_str()
        .unwrap()
        .contains("overlap as placed"));
}

/// Two undamped elastic blocks flying into each other (p_n = 100 E, frictionless): at the
/// automatic step the stage's energy balance closes (no warning); at a fixed step of 0.99 of
/// the critical estimate the scheme creates energy without diverging, and the stage is warned
/// about in summary.json (stage `energy_warning` and top-level `warnings`) with its figures.
#[test]
fn a_stage_that_creates_energy_is_warned() {
    let d = Dir::new();
    d.write(
        "hit.toml",
        "[run]\nname = \"hit\"\noutput = \"out\"\n\
         [materials.rock]\ndensity = 2500.0\nyoung = 1e9\npoisson = 0.25\ndamping = 0.0\n\
         [contact]\nfriction_angle = 0.0\nnormal_penalty = 1e11\n\
         [[body]]\nname = \"a\"\npolygon = [[0.0, 0.0], [0.05, 0.0], [0.05, 0.05], [0.0, 0.05]]\n\
         velocity = [1.0, 0.0]\n\
         [[body]]\nname = \"b\"\npolygon = [[0.06, 0.0], [0.11, 0.0], [0.11, 0.05], [0.06, 0.05]]\n\
         [[stage]]\nname = \"fly\"\nkind = \"dynamic\"\nduration = 0.03\n\
         [output]\nframe_every = 0\nenergy_every = 100\n",
    );
    let auto = d.run_summary("hit.toml", "auto", &[]);
    assert!(auto["stages"][0].get("energy_warning").is_none(), "{auto}");
    assert!(auto["warnings"].as_array().unwrap().is_empty(), "{auto}");
    let critical = auto["stages"][0]["time_step"].as_f64().unwrap() / 0.2;
    let set = format!("solver.time_step={:e}", 0.99 * critical);
    let fast = d.run_summary("hit.toml", "fast", &[&set]);
    let w = fast["stages"][0]["energy_warning"].as_str().unwrap();
    assert!(w.starts_with("stage 'fly' created energy"), "{w}");
    let all: Vec<&str> = fast["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    assert!(all.contains(&w), "{all:?}");
}
