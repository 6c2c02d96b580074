//! `fdem generate`: the sample files, their contents, and determinism across thread counts.

use crate::util::*;

fn generate(d: &Dir, out: &str, extra: &[&str]) {
    let mut args = vec!["generate", "case.toml", "--quiet", "--output", out];
    args.extend_from_slice(extra);
    let o = d.fdem(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// summary.json without its wall-clock fields.
fn summary(d: &Dir, out: &str) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(d.path().join(out).join("summary.json")).unwrap(),
    )
    .unwrap();
    v.as_object_mut()
        .unwrap()
        .retain(|k, _| !k.contains("wall_seconds") && k != "threads");
    v
}

#[test]
fn same_seed_same_bytes_for_1_and_2_threads_other_seed_differs() {
    let d = Dir::new();
    d.write("case.toml", SMALL_SAMPLE);
    generate(&d, "a", &["--threads", "1"]);
    generate(&d, "b", &["--threads", "2"]);
    generate(&d, "c", &["--threads", "1", "--set", "run.seed=8"]);
    for f in ["sample.vtu", "sample_inflated.vtu"] {
        let a = std::fs::read(d.path().join("a").join(f)).unwrap();
        assert_eq!(
            a,
            std::fs::read(d.path().join("b").join(f)).unwrap(),
            "{f} differs between 1 and 2 threads"
        );
        assert_ne!(
            a,
            std::fs::read(d.path().join("c").join(f)).unwrap(),
            "{f}: another seed gave the same sample"
        );
    }
    assert_eq!(summary(&d, "a"), summary(&d, "b"));
}

#[test]
fn summary_reports_exact_porosity_and_class_fractions() {
    let d = Dir::new();
    d.write("case.toml", SMALL_SAMPLE);
    generate(&d, "o", &[]);
    let s = summary(&d, "o");
    let sample = &s["sample"];
    let n = sample["porosity_achieved"].as_f64().unwrap();
    assert!((n - 0.2).abs() < 1e-9 * 0.8, "porosity {n}");
    let lambda = sample["lambda"].as_f64().unwrap();
    assert!(
        (lambda - 5.0).abs() < 0.5,
        "lambda {lambda} far from 1/omega"
    );
    assert_eq!(sample["omega"].as_f64().unwrap(), 0.2);
    let classes = sample["grading"].as_array().unwrap();
    assert_eq!(classes.len(), 2);
    let sum: f64 = classes
        .iter()
        .map(|c| c["fraction_achieved"].as_f64().unwrap())
        .sum();
    assert!((sum - 1.0).abs() < 1e-12);
    assert!(s["particles"].as_u64().unwrap() > 10);
    assert!(s["triangles"].as_u64().unwrap() > s["particles"].as_u64().unwrap());
}

#[test]
fn sample_files_read_back_with_particle_ids() {
    use vtkio::model::*;
    let d = Dir::new();
    d.write("case.toml", SMALL_SAMPLE);
    generate(&d, "o", &[]);
    let s = summary(&d, "o");
    for f in ["sample.vtu", "sample_inflated.vtu"] {
        let vtk = Vtk::import(d.path().join("o").join(f)).unwrap();
        let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
            panic!("{f}: not an unstructured grid")
        };
        let Piece::Inline(p) = &pieces[0] else {
            panic!()
        };
        assert_eq!(p.cells.types.len() as u64, s["triangles"].as_u64().unwrap());
        let Attribute::DataArray(a) = &p.data.cell[0] else {
            panic!()
        };
        assert_eq!(a.name, "particle");
        let ids: Vec<i32> = a.data.clone().into_vec().unwrap();
        let particles = s["particles"].as_i64().unwrap() as i32;
        assert_eq!(*ids.iter().max().unwrap(), particles - 1);
        assert_eq!(*ids.iter().min().unwrap(), -4, "four walls, ids -1..-4");
    }
}

#[test]
fn check_prints_counts_and_time_step() {
    let d = Dir::new();
    d.write("case.toml", SMALL_SAMPLE);
    let o = d.fdem(&["check", "case.toml"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for w in ["particles:", "triangles:", "nodes:", "critical time step"] {
        assert!(out.contains(w), "{out}");
    }
    assert_eq!(
        d.files(),
        vec!["case.toml".to_string()],
        "check wrote something"
    );
}

/// Without `[sample]` (explicit walls and a block) the compress estimate comes from the free
/// bodies' height above the bottom wall: 0.0002 of the block's 0.1 m at 5 mm/s is 4 ms
/// simulated (it printed 0 steps before).
#[test]
fn check_estimates_compress_without_a_sample() {
    let d = Dir::new();
    let case = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/block_confined.toml"),
    )
    .unwrap();
    d.write("case.toml", &case);
    let o = d.fdem(&["check", "case.toml"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let line = out.lines().find(|l| l.starts_with("stage load")).unwrap();
    assert!(line.contains("4.000e-3 s simulated"), "{line}");
}
