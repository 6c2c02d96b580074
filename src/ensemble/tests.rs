//! The collector on hand-written replica folders.

use super::*;
use crate::case::ModulusFrom;
use crate::error::Origin;
use serde_json::json;

fn write(dir: &Path, folder: &str, summary: &Value, csv: Option<&str>) {
    let d = dir.join(folder);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("summary.json"), summary.to_string()).unwrap();
    if let Some(c) = csv {
        std::fs::write(d.join("stress_strain.csv"), c).unwrap();
    }
}

/// A summary as `fdem run` writes it: a settle stage (with its settled porosity) and a compress
/// stage carrying the modulus keys.
fn summary(seed: u64, porosity: f64, modulus: f64, k0: f64) -> Value {
    json!({
        "seed": seed,
        "sample": { "porosity_achieved": 0.2 },
        "constrained_modulus": modulus,
        "k0": k0,
        "stages": [
            { "kind": "settle", "porosity_settled": porosity },
            { "kind": "relax" },
            { "kind": "compress", "constrained_modulus": modulus, "secant_modulus": modulus / 2.0,
              "k0": k0 },
        ],
    })
}

const CSV: &str = "step,time,strain,stress,lateral_stress\n0,0e0,0e0,0e0,0e0\n\
                   10,1e-3,4e-3,8e6,1e6\n20,2e-3,6e-3,1e7,2e6\n";

#[test]
fn collects_by_seed_whatever_the_folder_names() {
    let d = tempfile::tempdir().unwrap();
    // listing order (a, b, c) is not seed order (13, 11, 12)
    write(d.path(), "a", &summary(13, 0.21, 3.0e9, 0.5), Some(CSV));
    write(d.path(), "b", &summary(11, 0.19, 1.0e9, 0.3), Some(CSV));
    write(d.path(), "c", &summary(12, 0.20, 2.0e9, 0.4), None);
    std::fs::create_dir(d.path().join("frames")).unwrap(); // no summary.json: not a replica
    let e = collect(d.path(), None).unwrap();
    let seeds: Vec<u64> = e.replicas.iter().map(|r| r.seed).collect();
    assert_eq!(seeds, [11, 12, 13]);
    let folders: Vec<&str> = e.replicas.iter().map(|r| r.folder.as_str()).collect();
    assert_eq!(folders, ["b", "c", "a"]);
    let q = quantities();
    let at = |name: &str| q.iter().position(|x| *x == name).unwrap();
    let b = &e.replicas[0];
    assert_eq!(b.values[at("porosity")], Some(0.19), "the settled porosity");
    assert_eq!(b.values[at("constrained_modulus")], Some(1.0e9));
    assert_eq!(b.values[at("secant_modulus")], Some(0.5e9));
    assert_eq!(b.values[at("k0")], Some(0.3));
    assert_eq!(
        b.values[at("k0_incremental")],
        None,
        "absent from the summary"
    );
    // 0.25 %: 0 + 8e6 · 2.5e-3/4e-3 = 5e6; 0.5 %: halfway from 8e6 to 1e7; 1 % and 2 %: beyond
    assert_eq!(b.values[at("stress_at_0.25pct")], Some(5.0e6));
    assert_eq!(b.values[at("stress_at_0.5pct")], Some(9.0e6));
    assert_eq!(b.values[at("stress_at_1pct")], None);
    assert_eq!(b.values[at("stress_at_2pct")], None);
    assert_eq!(
        e.replicas[1].values[at("stress_at_0.25pct")],
        None,
        "no curve"
    );
    // moduli 1, 2, 3 GPa: mean 2 GPa, sd 1 GPa, se 1/√3 GPa
    let m = e.stat("constrained_modulus").unwrap();
    assert_eq!((m.mean, m.sd, m.n), (Some(2.0e9), Some(1.0e9), 3));
    assert!((m.se.unwrap() - 1.0e9 / 3f64.sqrt()).abs() < 1.0);
    let s = e.stat("stress_at_0.25pct").unwrap();
    assert_eq!((s.mean, s.n), (Some(5.0e6), 2));
    assert_eq!(e.stat("k0_incremental").unwrap().n, 0);
    assert!(e.skipped.is_empty());
}

#[test]
fn a_refit_reads_its_wall_for_the_curve_and_the_fixed_strain_stresses() {
    // the top at 2 GPa × strain, the bottom wall at half of it, the mean at three quarters
    let mut csv = String::from("step,time,strain,stress,lateral_stress,bottom_stress\n");
    for i in 0..6 {
        let e = 2e-3 * i as f64;
        csv += &format!("{i},0,{e:e},{:e},0e0,{:e}\n", 2e9 * e, 1e9 * e);
    }
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "a", &summary(1, 0.2, 1e9, 0.4), Some(&csv));
    let q = quantities();
    let at = |name: &str| q.iter().position(|x| *x == name).unwrap();
    let read = |from: ModulusFrom| {
        let p = Protocol {
            window: crate::case::ModulusWindow::Strain([0.002, 0.008]),
            from,
        };
        collect(d.path(), Some(p)).unwrap().replicas.remove(0)
    };
    let (top, bottom, mean) = (
        read(ModulusFrom::Top),
        read(ModulusFrom::Bottom),
        read(ModulusFrom::Mean),
    );
    let near = |a: Option<f64>, b: f64| (a.unwrap() - b).abs() <= 1e-9 * b;
    assert!(near(top.values[at("stress_at_0.5pct")], 1e7));
    assert!(near(bottom.values[at("stress_at_0.5pct")], 5e6));
    assert!(near(mean.values[at("stress_at_0.5pct")], 7.5e6));
    assert_eq!(bottom.curve[3], (6e-3, 6e6));
    assert!(near(top.values[at("constrained_modulus")], 2e9));
    assert!(near(bottom.values[at("constrained_modulus")], 1e9));
    // without a refit the curve is the top platen's
    let plain = collect(d.path(), None).unwrap().replicas.remove(0);
    assert_eq!(plain.curve, top.curve);
}

#[test]
fn falls_back_to_the_sample_porosity_and_the_top_level_keys() {
    let d = tempfile::tempdir().unwrap();
    let s = json!({ "seed": 5, "sample": { "porosity_achieved": 0.25 }, "k0": 0.45,
                    "stages": [{ "kind": "compress" }] });
    write(d.path(), "seed_0005", &s, None);
    let e = collect(d.path(), None).unwrap();
    let r = &e.replicas[0];
    assert_eq!(r.values[0], Some(0.25));
    assert_eq!(r.values[3], Some(0.45));
    assert_eq!(r.values[1], None);
}

#[test]
fn failed_runs_are_skipped_with_their_reason() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "seed_0001", &summary(1, 0.2, 1e9, 0.4), None);
    let mut failed = summary(2, 0.2, 1e9, 0.4);
    failed["error"] = json!("interrupted");
    write(d.path(), "seed_0002", &failed, None);
    let e = collect(d.path(), None).unwrap();
    assert_eq!(e.replicas.len(), 1);
    assert_eq!(e.skipped.len(), 1);
    assert_eq!(e.skipped[0].folder, "seed_0002");
    assert!(e.skipped[0].reason.contains("interrupted"));
    assert_eq!(e.to_json()["skipped"][0]["folder"], "seed_0002");
}

#[test]
fn refuses_an_empty_folder_a_folder_of_failures_and_a_seed_twice() {
    let d = tempfile::tempdir().unwrap();
    let err = collect(d.path(), None).unwrap_err();
    assert!(err.message.contains("holds no replica"), "{err}");
    assert!(collect(&d.path().join("missing"), None).is_err());
    let mut failed = summary(2, 0.2, 1e9, 0.4);
    failed["error"] = json!("stage 'load': unstable");
    write(d.path(), "x", &failed, None);
    let err = collect(d.path(), None).unwrap_err();
    assert!(
        err.message
            .contains("no finished replica: x (the run did not finish: stage 'load'"),
        "{err}"
    );
    write(d.path(), "y", &summary(4, 0.2, 1e9, 0.4), None);
    write(d.path(), "z", &summary(4, 0.2, 1e9, 0.4), None);
    let err = collect(d.path(), None).unwrap_err();
    assert!(
        err.message.contains("seed 4 is in two folders, y and z"),
        "{err}"
    );
}

#[test]
fn a_malformed_curve_names_its_file_and_line() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "r",
        &summary(1, 0.2, 1e9, 0.4),
        Some("step,time,strain,stress\n1,0,0,0\n2,1,1e-3,oops\n"),
    );
    let err = collect(d.path(), None).unwrap_err();
    assert_eq!(err.origin, Origin::File { line: 3, col: 1 });
    assert!(err.file.unwrap().ends_with("r/stress_strain.csv"));
    assert!(err.message.contains("stress = \"oops\""));
}

#[test]
fn csv_and_json_carry_the_replicas_and_the_statistics() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "seed_0002", &summary(2, 0.2, 4.0e9, 0.75), None);
    write(d.path(), "seed_0001", &summary(1, 0.2, 2.0e9, 0.25), None);
    let e = collect(d.path(), None).unwrap();
    let csv = e.to_csv();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "seed,folder,porosity,constrained_modulus,secant_modulus,k0,k0_incremental,\
         stress_at_0.25pct,stress_at_0.5pct,stress_at_1pct,stress_at_2pct"
    );
    assert_eq!(lines[1], "1,seed_0001,2e-1,2e9,1e9,2.5e-1,,,,,");
    assert_eq!(lines[2], "2,seed_0002,2e-1,4e9,2e9,7.5e-1,,,,,");
    // moduli 2 and 4 GPa: mean 3, sd √2, se 1 (GPa)
    assert!(
        lines[3].starts_with("mean,,2e-1,3e9,1.5e9,5e-1,,"),
        "{}",
        lines[3]
    );
    // sd and se of the moduli: √2 and 1 GPa, to round-off
    let field = |line: &str, i: usize| line.split(',').nth(i).unwrap().parse::<f64>().unwrap();
    assert!(lines[4].starts_with("sd,,0e0,"), "{}", lines[4]);
    assert!(
        (field(lines[4], 3) - 2f64.sqrt() * 1e9).abs() < 1e-6,
        "{}",
        lines[4]
    );
    assert!(lines[5].starts_with("se,,0e0,"), "{}", lines[5]);
    assert!((field(lines[5], 3) - 1e9).abs() < 1e-6, "{}", lines[5]);
    assert_eq!(lines[6], "n,,2,2,2,2,0,0,0,0,0");
    let j = e.to_json();
    assert_eq!(j["count"], 2);
    assert_eq!(j["replicas"][0]["seed"], 1);
    assert_eq!(j["replicas"][1]["constrained_modulus"], 4.0e9);
    assert_eq!(j["replicas"][0]["k0_incremental"], Value::Null);
    assert_eq!(j["statistics"]["constrained_modulus"]["mean"], 3.0e9);
    assert_eq!(j["statistics"]["constrained_modulus"]["n"], 2);
    assert_eq!(j["statistics"]["k0_incremental"]["mean"], Value::Null);
    assert_eq!(j["strains"], json!([0.0025, 0.005, 0.01, 0.02]));
}

#[test]
fn folder_names_with_commas_are_quoted() {
    assert_eq!(csv_field("seed_0001"), "seed_0001");
    assert_eq!(csv_field("a,b"), "\"a,b\"");
    assert_eq!(csv_field("a\"b"), "\"a\"\"b\"");
}

#[test]
fn pairs_by_seed_and_lists_the_unpaired() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    // this ensemble: seeds 1, 2, 3; the baseline: 2, 3, 4 under other folder names
    write(a.path(), "s1", &summary(1, 0.2, 5.0e9, 0.4), None);
    write(a.path(), "s2", &summary(2, 0.2, 7.0e9, 0.4), None);
    write(a.path(), "s3", &summary(3, 0.2, 4.0e9, 0.5), None);
    write(b.path(), "x", &summary(2, 0.2, 6.0e9, 0.3), None);
    write(b.path(), "y", &summary(3, 0.2, 1.0e9, 0.3), None);
    write(b.path(), "z", &summary(4, 0.2, 9.0e9, 0.3), None);
    let (ea, eb) = (
        collect(a.path(), None).unwrap(),
        collect(b.path(), None).unwrap(),
    );
    let p = paired::pair(&ea, &eb).unwrap();
    let seeds: Vec<u64> = p.rows.iter().map(|r| r.0).collect();
    assert_eq!(seeds, [2, 3]);
    assert_eq!(p.unpaired, (vec![1], vec![4]));
    let q = quantities();
    let m = q.iter().position(|x| *x == "constrained_modulus").unwrap();
    assert_eq!(p.rows[0].1[m], Some(1.0e9));
    assert_eq!(p.rows[1].1[m], Some(3.0e9));
    // mean 2e9, sd √2·1e9, se 1e9: the paired differences, not the difference of the means
    let s = p.stats[m].1;
    close(s.mean, 2.0e9);
    close(s.se, 1.0e9);
    assert_eq!(s.n, 2);
    let k = q.iter().position(|x| *x == "k0_incremental").unwrap();
    assert_eq!(p.stats[k].1.n, 0, "absent on both sides: no difference");
    let csv = p.to_csv();
    assert!(
        csv.starts_with("seed,porosity,constrained_modulus,"),
        "{csv}"
    );
    assert!(csv.contains("\n2,0e0,1e9,"), "{csv}");
    assert!(csv.contains("\nn,2,2,"), "{csv}");
    let j = p.to_json(b.path());
    assert_eq!(j["seeds"], json!([2, 3]));
    assert_eq!(j["only_in_baseline"], json!([4]));
    assert_eq!(j["statistics"]["constrained_modulus"]["mean"], json!(2.0e9));
}

#[test]
fn pairing_without_a_common_seed_is_refused() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    write(a.path(), "s1", &summary(1, 0.2, 5.0e9, 0.4), None);
    write(b.path(), "s2", &summary(2, 0.2, 5.0e9, 0.4), None);
    let (ea, eb) = (
        collect(a.path(), None).unwrap(),
        collect(b.path(), None).unwrap(),
    );
    let msg = paired::pair(&ea, &eb).unwrap_err();
    assert!(
        msg.contains("no seed is in both") && msg.contains("this one: 1"),
        "{msg}"
    );
}

fn close(a: Option<f64>, b: f64) {
    let a = a.expect("a value");
    assert!((a - b).abs() <= 1e-12 * b.abs(), "{a} vs {b}");
}
