//! `fdem compare`: two output folders within tolerance (exit 0), outside it (exit 1, naming the
//! file, column and row), bad arguments (exit 2), tolerance overrides and `--update`.

use crate::util::*;
use std::process::Output;

const HEADER: &str = "step,time,strain,stress,lateral_stress\n";

/// A small stress–strain table; `lateral(i)` gives row i's lateral stress.
fn table(lateral: impl Fn(usize) -> f64) -> String {
    let mut s = HEADER.to_string();
    for i in 0..5 {
        let e = 1e-4 * i as f64;
        s += &format!(
            "{},{:e},{e:e},{:e},{:e}\n",
            200 * i,
            3e-6 * i as f64,
            2e9 * e,
            lateral(i)
        );
    }
    s
}

const SUMMARY: &str = r#"{"case": "a.toml", "k0": 0.41, "total_wall_seconds": 3.0,
  "stages": [{"name": "load", "steps": 1000, "wall_seconds": 2.0, "ended_by": "until_strain"}]}"#;

/// `csv` with `header` appended to its header line and a value 0 to every row.
fn append_column(csv: &str, header: &str) -> String {
    csv.lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                format!("{l}{header}\n")
            } else {
                format!("{l},0\n")
            }
        })
        .collect()
}

/// A synthetic output folder `name` of `d` with stress_strain.csv and summary.json.
fn folder(d: &Dir, name: &str, csv: &str, summary: &str) {
    std::fs::create_dir_all(d.path().join(name)).unwrap();
    d.write(&format!("{name}/stress_strain.csv"), csv);
    d.write(&format!("{name}/summary.json"), summary);
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Asserts exit code `code` and no panic; returns stdout and stderr together.
fn expect(o: &Output, code: i32) -> String {
    let all = format!("{}{}", stdout(o), stderr(o));
    assert_eq!(o.status.code(), Some(code), "{all}");
    assert!(
        !all.contains("internal error") && !all.contains("panicked"),
        "{all}"
    );
    all
}

/// The table line of `file` and `column`.
fn line<'a>(out: &'a str, file: &str, column: &str) -> &'a str {
    out.lines()
        .find(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            f.len() > 2 && f[0] == file && f[1] == column
        })
        .unwrap_or_else(|| panic!("no line for {file} {column} in\n{out}"))
}

#[test]
fn a_perturbed_column_fails_naming_the_column_and_the_row() {
    let d = Dir::new();
    folder(&d, "ref", &table(|i| 1e5 * i as f64), SUMMARY);
    // data row 4 (1-based, after the header) off by 1e-4 relative, row 5 by 1e-8 (inside the default 1e-6)
    let lateral = |i: usize| 1e5 * i as f64 * [1.0, 1.0, 1.0, 1.0001, 1.00000001][i];
    folder(&d, "res", &table(lateral), &SUMMARY.replace("3.0", "99.0"));
    let o = d.fdem(&["compare", "ref", "res"]);
    let out = expect(&o, 1);
    let l = line(&out, "stress_strain.csv", "lateral_stress");
    let f: Vec<&str> = l.split_whitespace().collect();
    assert_eq!((f[2], f.last().copied()), ("4", Some("FAIL")), "{l}");
    assert_eq!(f[3].parse::<f64>().unwrap(), 3e5);
    assert!(
        (f[5].parse::<f64>().unwrap() - 1e-4 / 1.0001).abs() < 1e-7,
        "{l}"
    );
    assert!(
        out.contains("lateral_stress: 1 of 5 values outside rtol 1e-6"),
        "{out}"
    );
    assert!(
        !out.contains("total_wall_seconds"),
        "timings are ignored: {out}"
    );
    // within a looser tolerance from the command line
    expect(&d.fdem(&["compare", "ref", "res", "--rtol", "2e-4"]), 0);
}

#[test]
fn missing_files_and_changed_headers_fail_and_are_named() {
    let d = Dir::new();
    folder(&d, "ref", &table(|i| i as f64), SUMMARY);
    d.write("ref/energy.csv", "step,kinetic\n0,1.0\n");
    folder(&d, "res", &table(|i| i as f64), SUMMARY);
    let out = expect(&d.fdem(&["compare", "ref", "res"]), 1);
    assert!(out.contains("missing file: energy.csv"), "{out}");
    d.write("res/energy.csv", "step,kinetic\n0,1.0\n");
    expect(&d.fdem(&["compare", "ref", "res"]), 0);
    d.write("res/extra.csv", "a\n1\n");
    let out = expect(&d.fdem(&["compare", "ref", "res"]), 1);
    assert!(out.contains("extra file: extra.csv"), "{out}");
    std::fs::remove_file(d.path().join("res/extra.csv")).unwrap();
    // a renamed column and a new one (the wall forces to come)
    let csv = table(|i| i as f64).replacen("stress,lateral_stress", "stress,lateral,wall_force", 1);
    d.write("res/stress_strain.csv", &append_column(&csv, ""));
    let out = expect(&d.fdem(&["compare", "ref", "res"]), 1);
    assert!(
        out.contains("stress_strain.csv: missing column lateral_stress"),
        "{out}"
    );
    assert!(
        out.contains("stress_strain.csv: extra column lateral"),
        "{out}"
    );
    assert!(
        out.contains("stress_strain.csv: extra column wall_force"),
        "{out}"
    );
    // a missing row and a missing summary field
    let short: String = table(|i| i as f64)
        .lines()
        .take(4)
        .map(|l| format!("{l}\n"))
        .collect();
    d.write("res/stress_strain.csv", &short);
    d.write("res/summary.json", &SUMMARY.replace("\"k0\": 0.41,", ""));
    let out = expect(&d.fdem(&["compare", "ref", "res"]), 1);
    assert!(
        out.contains("stress_strain.csv: 5 rows in the reference, 3 in the result"),
        "{out}"
    );
    assert!(out.contains("summary.json: missing field k0"), "{out}");
}

#[test]
fn allow_new_passes_what_a_newer_version_adds_and_nothing_else() {
    let d = Dir::new();
    folder(&d, "ref", &table(|i| i as f64), SUMMARY);
    // a newer fdem: a further column, a stage key and a top-level key, the numbers unchanged
    let csv = append_column(&table(|i| i as f64), ",wall_force");
    let newer = SUMMARY
        .replace(
            "\"steps\": 1000,",
            "\"steps\": 1000, \"energy_created\": 0.01,",
        )
        .replace(
            "\"k0\": 0.41,",
            "\"k0\": 0.41, \"protocol\": {\"walls\": \"top\"},",
        );
    folder(&d, "res", &csv, &newer);
    let out = expect(&d.fdem(&["compare", "ref", "res"]), 1);
    assert!(out.contains("3 structural differences"), "{out}");
    let out = expect(&d.fdem(&["compare", "ref", "res", "--allow-new"]), 0);
    for item in [
        "stress_strain.csv: extra column wall_force",
        "summary.json: extra field stages[0].energy_created",
        "summary.json: extra field protocol.walls",
    ] {
        assert!(
            out.contains(&format!(
                "{item} (in the result, not in the reference): allowed"
            )),
            "{item}: {out}"
        );
    }
    assert!(out.contains("(3 new in the result, allowed)"), "{out}");
    // a changed number, a further stage and a missing field still fail
    let more = newer.replace(
        "\"ended_by\": \"until_strain\"}]",
        "\"ended_by\": \"until_strain\"}, {\"name\": \"unload\"}]",
    );
    d.write("res/summary.json", &more);
    let out = expect(&d.fdem(&["compare", "ref", "res", "--allow-new"]), 1);
    assert!(
        out.contains(
            "summary.json: extra field stages[1].name (in the result, not in the reference)\n"
        ),
        "{out}"
    );
    d.write("res/summary.json", &newer.replace("0.41", "0.42"));
    let out = expect(&d.fdem(&["compare", "ref", "res", "--allow-new"]), 1);
    assert!(line(&out, "summary.json", "k0").ends_with("FAIL"), "{out}");
    d.write("res/summary.json", &newer.replace("\"k0\": 0.41,", ""));
    let out = expect(&d.fdem(&["compare", "ref", "res", "--allow-new"]), 1);
    assert!(out.contains("summary.json: missing field k0"), "{out}");
}

#[test]
fn compare_toml_overrides_apply_per_file_and_column() {
    let d = Dir::new();
    folder(&d, "ref", &table(|i| 1e5 * i as f64), SUMMARY);
    folder(
        &d,
        "res",
        &table(|i| 1.001e5 * i as f64),
        &SUMMARY.replace("0.41", "0.4101"),
    );
    assert!(expect(&d.fdem(&["compare", "ref", "res"]), 1).contains("k0"));
    d.write(
        "ref/compare.toml",
        "[files.\"stress_strain.csv\".columns.lateral_stress]\nrtol = 2e-3\n\
         [files.\"summary.json\".columns.k0]\nrtol = 1e-3\n",
    );
    let out = expect(&d.fdem(&["compare", "ref", "res"]), 0);
    assert!(
        line(&out, "stress_strain.csv", "lateral_stress").ends_with("ok"),
        "{out}"
    );
    // the column's override wins over the command line; other columns keep the command line's
    let o = d.fdem(&["compare", "ref", "res", "--rtol", "0", "--atol", "0"]);
    expect(&o, 0);
    d.write("res/summary.json", &SUMMARY.replace("1000", "1001"));
    let out = expect(&d.fdem(&["compare", "ref", "res"]), 1);
    assert!(
        line(&out, "summary.json", "stages[0].steps").ends_with("FAIL"),
        "{out}"
    );
    // a file-wide override, and an ignored field
    d.write(
        "ref/compare.toml",
        "[files.\"stress_strain.csv\"]\nrtol = 2e-3\n[files.\"summary.json\"]\nignore = [\"stages[0].steps\"]\n",
    );
    expect(&d.fdem(&["compare", "ref", "res"]), 0);
    // --only narrows the comparison to the named files
    d.write("ref/compare.toml", "");
    expect(
        &d.fdem(&["compare", "ref", "res", "--only", "summary.json"]),
        1,
    );
    d.write("res/summary.json", SUMMARY);
    expect(
        &d.fdem(&["compare", "ref", "res", "--only", "summary.json"]),
        0,
    );
}

#[test]
fn update_re_mints_the_reference_and_keeps_compare_toml() {
    let d = Dir::new();
    folder(&d, "ref", &table(|i| i as f64), SUMMARY);
    let config = "# loose lateral stress\n[files.\"stress_strain.csv\".columns.lateral_stress]\nrtol = 0.5\n";
    d.write("ref/compare.toml", config);
    d.write("ref/README.md", "how this reference was made\n");
    d.write("ref/old.csv", "a\n1\n");
    let csv = table(|i| 7.0 * i as f64).replace("0,0e0,0e0", "0,0e0,1e0");
    folder(&d, "res", &csv, SUMMARY);
    d.write("res/energy.csv", "step,kinetic\n0,1.0\n");
    d.write("res/stress_strain.png", "not compared");
    assert!(expect(&d.fdem(&["compare", "ref", "res"]), 1).contains("missing file: old.csv"));
    let out = expect(&d.fdem(&["compare", "--update", "ref", "res"]), 0);
    assert!(
        out.contains("FAIL") && out.contains("re-minted ref from res: 3 files"),
        "{out}"
    );
    let read = |p: &str| std::fs::read_to_string(d.path().join(p)).unwrap();
    assert_eq!(read("ref/stress_strain.csv"), csv);
    assert_eq!(read("ref/energy.csv"), read("res/energy.csv"));
    assert_eq!(read("ref/compare.toml"), config);
    assert_eq!(read("ref/README.md"), "how this reference was made\n");
    assert!(
        !d.path().join("ref/old.csv").exists(),
        "a file the result lacks is removed"
    );
    assert!(
        !d.path().join("ref/stress_strain.png").exists(),
        "only compared files are minted"
    );
    let mut names = d.files();
    names.retain(|f| !f.starts_with("ref/") && !f.starts_with("res/"));
    assert!(
        names.is_empty(),
        "nothing left beside the reference: {names:?}"
    );
    expect(&d.fdem(&["compare", "ref", "res"]), 0);
    // a missing reference is created
    let out = expect(&d.fdem(&["compare", "--update", "new/ref", "res"]), 2);
    assert!(out.contains("new/ref"), "{out}");
    std::fs::create_dir(d.path().join("new")).unwrap();
    expect(&d.fdem(&["compare", "--update", "new/ref", "res"]), 0);
    expect(&d.fdem(&["compare", "new/ref", "res"]), 0);
}

#[test]
fn bad_arguments_and_unreadable_files_exit_2() {
    let d = Dir::new();
    folder(&d, "ref", &table(|i| i as f64), SUMMARY);
    folder(&d, "res", &table(|i| i as f64), SUMMARY);
    let cases: &[(&[&str], &str)] = &[
        (&["compare", "ref"], "RESULT"),
        (
            &["compare", "ref", "nothing"],
            "result folder nothing: not found",
        ),
        (
            &["compare", "nothing", "res"],
            "reference folder nothing: not found",
        ),
        (&["compare", "ref", "res", "--rtol", "-1"], "--rtol -1"),
        (&["compare", "ref", "res", "--atol", "x"], "--atol"),
        (&["compare", "ref", "res", "--frames", "some"], "--frames"),
        (
            &["compare", "ref", "res", "--only", "no.csv"],
            "--only no.csv",
        ),
        (
            &["compare", "ref", "res", "--only", "stress_strain.png"],
            "--only",
        ),
    ];
    for (args, words) in cases {
        let out = expect(&d.fdem(args), 2);
        assert!(out.contains(words), "{args:?}: {out}");
    }
    d.write(
        "ref/compare.toml",
        "rtol = 1e-6\n[files.\"summary.json\"]\natoll = 1.0\n",
    );
    let out = expect(&d.fdem(&["compare", "ref", "res"]), 2);
    assert!(
        out.contains("compare.toml:3:") && out.contains("atoll"),
        "{out}"
    );
    d.write(
        "ref/compare.toml",
        "[files.\"summary.json\"]\natol = -1.0\n",
    );
    let out = expect(&d.fdem(&["compare", "ref", "res"]), 2);
    assert!(out.contains("compare.toml:2:"), "{out}");
    std::fs::remove_file(d.path().join("ref/compare.toml")).unwrap();
    d.write("res/stress_strain.csv", &format!("{HEADER}0,1,2\n"));
    let out = expect(&d.fdem(&["compare", "ref", "res"]), 2);
    assert!(
        out.contains("stress_strain.csv:2: 3 fields, the header has 5"),
        "{out}"
    );
    d.write("res/stress_strain.csv", &table(|i| i as f64));
    d.write("res/summary.json", "{\"k0\": ");
    let out = expect(&d.fdem(&["compare", "ref", "res"]), 2);
    assert!(out.contains("summary.json: not valid JSON"), "{out}");
    d.write("res/summary.json", SUMMARY);
    d.write("ref/sample.vtu", "<VTKFile");
    d.write("res/sample.vtu", "<VTKFile");
    let out = expect(&d.fdem(&["compare", "ref", "res"]), 2);
    assert!(
        out.contains("sample.vtu: cannot read the VTK file"),
        "{out}"
    );
    expect(&d.fdem(&["compare", "ref", "res", "--frames", "none"]), 0);
}

/// The real tiny case twice, with frames and energy: every file (the last frame's arrays
/// included) compares equal; one changed field of a real summary.json fails; `--update`
/// mints the real outputs (the last frame only).
#[test]
fn two_runs_of_the_tiny_case_compare_equal() {
    let d = Dir::new();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/tiny_granular.toml"
    ))
    .unwrap()
    .replace("output = \"../out/tiny-granular\"", "output = \"out\"")
    .replace("frame_every = 0\n", "frame_every = 0.002\n")
    .replace("energy_every = 0\n", "energy_every = 2000\n");
    d.write("tiny.toml", &text);
    for (out, threads) in [("a", "1"), ("b", "2")] {
        let o = d.fdem(&[
            "run",
            "tiny.toml",
            "--quiet",
            "--output",
            out,
            "--threads",
            threads,
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let out = expect(
        &d.fdem(&["compare", "a", "b", "--rtol", "0", "--atol", "0"]),
        0,
    );
    assert!(out.contains("every compared value is identical"), "{out}");
    let frames: Vec<String> = d
        .files()
        .into_iter()
        .filter(|f| f.starts_with("a/frames/"))
        .collect();
    assert!(frames.len() >= 2, "{frames:?}");
    // sample.vtu, sample_inflated.vtu, the last frame, energy.csv, stress_strain.csv, summary.json
    assert!(out.contains("6 files"), "{out}");
    let all = expect(&d.fdem(&["compare", "a", "b", "--frames", "all"]), 0);
    assert!(
        all.contains(&format!("{} files", 5 + frames.len())),
        "{all}"
    );
    let s = std::fs::read_to_string(d.path().join("b/summary.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&s).unwrap();
    let k0 = v["k0"].as_f64().unwrap();
    v["k0"] = serde_json::json!(k0 * (1.0 + 1e-5));
    d.write("b/summary.json", &serde_json::to_string_pretty(&v).unwrap());
    let out = expect(&d.fdem(&["compare", "a", "b"]), 1);
    assert!(line(&out, "summary.json", "k0").ends_with("FAIL"), "{out}");
    expect(&d.fdem(&["compare", "--update", "ref", "a"]), 0);
    let minted: Vec<String> = d
        .files()
        .into_iter()
        .filter(|f| f.starts_with("ref/frames/"))
        .collect();
    assert_eq!(minted, [frames.last().unwrap().replacen("a/", "ref/", 1)]);
    expect(
        &d.fdem(&["compare", "ref", "a", "--rtol", "0", "--atol", "0"]),
        0,
    );
}
