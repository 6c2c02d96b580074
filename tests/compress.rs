//! The compress stage end to end on small cases: analytic values and golden files.

use crate::util::*;

/// Compares two CSV files value by value: |a − b| ≤ rel·max(|a|, |b|) + floor.
fn assert_csv_close(got: &str, want: &str, rel: f64, floor: f64) {
    let (g, w): (Vec<&str>, Vec<&str>) = (got.lines().collect(), want.lines().collect());
    assert_eq!(g.len(), w.len(), "row count differs");
    assert_eq!(g[0], w[0], "header differs");
    for (i, (a, b)) in g.iter().zip(&w).enumerate().skip(1) {
        for (x, y) in a.split(',').zip(b.split(',')) {
            let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
            assert!(
                (x - y).abs() <= rel * x.abs().max(y.abs()) + floor,
                "row {i}: {x} vs {y}\n{a}\n{b}"
            );
        }
    }
}

fn block_case(d: &Dir) {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/block_confined.toml"
    ))
    .unwrap();
    d.write(
        "block.toml",
        &text.replace("output = \"../out/block_confined\"", "output = \"out\""),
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
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("out/summary.json")).unwrap())
            .unwrap();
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
    assert!(csv.starts_with("step,time,strain,stress,lateral_stress\n"));
}

/// Regression: the block's stress–strain curve against the committed golden file. Tolerance
/// 1e-9 relative (+1e-3 Pa): tight enough to catch any change of the physics, loose enough for a
/// change of the floating-point order. Re-mint deliberately (copy the new file) when the physics
/// is meant to change, saying why in the commit.
#[test]
fn block_stress_strain_matches_golden_file() {
    let d = Dir::new();
    block_case(&d);
    let o = d.fdem(&["run", "block.toml", "--quiet", "--threads", "1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let got = std::fs::read_to_string(d.path().join("out/stress_strain.csv")).unwrap();
    let want = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/block_confined_stress_strain.csv"
    ))
    .unwrap();
    assert_csv_close(&got, &want, 1e-9, 1e-3);
}
