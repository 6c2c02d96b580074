//! Fracture (issue 5) through the binary: an intact jointed block is as stiff as the continuous
//! one, a disc splits identically with 1 and 2 threads and after an interruption and resume,
//! and without `[fracture]` nothing about the outputs changes.

use crate::util::*;
use serde_json::Value;

fn summary(d: &Dir, out: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(d.path().join(out).join("summary.json")).unwrap())
        .unwrap()
}

fn block(extra: &str) -> String {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/block_confined.toml"
    ))
    .unwrap();
    text.replace("output = \"../out/block_confined\"", "output = \"out\"")
        .replace("until_strain = 0.0002", "until_strain = 0.0001")
        + extra
}

/// The confined block of `configs/block_confined.toml` with joints on every interior edge (and
/// strengths far above the load): its constrained modulus is within 25 % of the continuous
/// block's with the default joint penalty 10 E (the joints' compliance h/p), and within 3 % with
/// 200 E, so the joints hold the pieces together like the continuous mesh.
#[test]
fn intact_jointed_block_is_as_stiff_as_the_continuous_one() {
    let d = Dir::new();
    d.write("plain.toml", &block(""));
    d.write(
        "j10.toml",
        &block("\n[fracture]\ntensile_strength = 1e9\ncohesion = 1e9\n"),
    );
    d.write(
        "j200.toml",
        &block("\n[fracture]\ntensile_strength = 1e9\ncohesion = 1e9\njoint_penalty = 4e12\n"),
    );
    let mut m = Vec::new();
    for (case, out) in [("plain.toml", "p"), ("j10.toml", "a"), ("j200.toml", "b")] {
        let o = d.fdem(&["run", case, "--quiet", "--output", out]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let s = summary(&d, out);
        m.push(s["constrained_modulus"].as_f64().unwrap());
        if out != "p" {
            assert!(s["joints"].as_u64().unwrap() > 100);
            assert_eq!(s["fracture"]["broken_joints"], 0);
            assert_eq!(s["fracture"]["fragments"], 1);
        }
    }
    assert!((m[1] / m[0] - 1.0).abs() < 0.25, "moduli {m:?}");
    assert!((m[2] / m[0] - 1.0).abs() < 0.03, "moduli {m:?}");
    assert!(
        m[1] < m[2] && m[2] <= m[0] * 1.001,
        "joint compliance only softens: {m:?}"
    );
}

/// The Brazilian disc case, coarse and loaded fast so that it splits within a few thousand steps.
fn fast_disc() -> String {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/brazilian_disc.toml"
    ))
    .unwrap();
    let text = text
        .replace("output = \"../out/brazilian_disc\"", "output = \"out\"")
        .replace("velocity = [0.0, -5e-2]", "velocity = [0.0, -1.0]")
        .replace("duration = 2.0e-3", "duration = 1.5e-4")
        .replace("frame_every = 2.0e-4", "frame_every = 5.0e-5")
        .replace(
            "energy_every = 1000",
            "energy_every = 200\ncheckpoint_every = 1000",
        );
    // coarser mesh: element_size of the disc
    let i = text.find("name = \"disc\"").unwrap();
    let j = i + text[i..].find("element_size = ").unwrap();
    let k = j + text[j..].find('\n').unwrap();
    format!("{}element_size = 6.25e-3{}", &text[..j], &text[k..])
}

fn files_of(d: &Dir, out: &str) -> Vec<String> {
    d.files()
        .into_iter()
        .filter_map(|f| f.strip_prefix(&format!("{out}/")).map(str::to_string))
        .filter(|f| f != "summary.json" && f != "checkpoint.json")
        .collect()
}

#[test]
fn a_disc_breaks_identically_for_one_and_two_threads_and_after_resume() {
    let d = Dir::new();
    d.write("disc.toml", &fast_disc());
    for (out, t) in [("t1", "1"), ("t2", "2")] {
        let o = d.fdem(&[
            "run",
            "disc.toml",
            "--quiet",
            "--output",
            out,
            "--threads",
            t,
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let s = summary(&d, "t1");
    let fr = &s["fracture"];
    let broken = fr["broken_joints"].as_u64().unwrap();
    assert!(broken > 5, "the disc should break: {fr}");
    let by_mode = &fr["broken_by_mode"];
    let sum: u64 = ["I", "II", "mixed"]
        .iter()
        .map(|k| by_mode[*k].as_u64().unwrap())
        .sum();
    assert_eq!(sum, broken);
    assert_eq!(s["joints"], fr["joints"]);
    let g = &fr["gradation"];
    assert_eq!(
        g["d"].as_array().unwrap().len(),
        g["passing_after"].as_array().unwrap().len()
    );
    let files = files_of(&d, "t1");
    assert!(
        files.iter().any(|f| f.contains("_joints_000001.vtu")),
        "{files:?}"
    );
    let vtu =
        std::fs::read_to_string(d.path().join("t1/frames/brazilian-disc_000001.vtu")).unwrap();
    assert!(vtu.contains("Name=\"broken\""));
    let jv = std::fs::read_to_string(d.path().join("t1/frames/brazilian-disc_joints_000001.vtu"))
        .unwrap();
    assert!(jv.contains("Name=\"damage\""));
    assert_eq!(files, files_of(&d, "t2"));
    for f in &files {
        let a = std::fs::read(d.path().join("t1").join(f)).unwrap();
        let b = std::fs::read(d.path().join("t2").join(f)).unwrap();
        assert!(a == b, "{f} differs between 1 and 2 threads");
    }
    // interrupt after the first breakage, resume: identical again
    assert!(
        d.run_interrupted("disc.toml", "cut", 7000),
        "ends interrupted"
    );
    let o = d.fdem(&["run", "disc.toml", "--quiet", "--output", "cut", "--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for f in &files {
        let a = std::fs::read(d.path().join("t1").join(f)).unwrap();
        let b = std::fs::read(d.path().join("cut").join(f)).unwrap();
        assert!(a == b, "{f} differs after resume");
    }
}

/// Without `[fracture]`: no joints anywhere, no joint files, no `broken` field by default.
#[test]
fn without_fracture_there_are_no_joints() {
    let d = Dir::new();
    d.write("plain.toml", &block(""));
    let o = d.fdem(&[
        "run",
        "plain.toml",
        "--quiet",
        "--output",
        "p",
        "--set",
        "stage.load.until_strain=0.00002",
        "--set",
        "output.frame_every=0",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = summary(&d, "p");
    assert_eq!(s["joints"], 0);
    assert!(s.get("fracture").is_none());
    let files = files_of(&d, "p");
    assert!(files.iter().all(|f| !f.contains("joints")), "{files:?}");
    let vtu = std::fs::read_to_string(d.path().join("p/frames/block-confined_000000.vtu")).unwrap();
    assert!(!vtu.contains("broken"));
}
