//! `fdem run --replicas` and `fdem ensemble` on the tiny granular case, shortened (relax cut at
//! 4000 steps, compress to 0.3 % at 0.2 m/s): the machinery is under test here, not the physics.

use crate::util::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// The shortening `--set`s.
const SHORT: [&str; 6] = [
    "--set",
    "stage.relax.max_steps=4000",
    "--set",
    "stage.load.until_strain=0.003",
    "--set",
    "stage.load.platen_velocity=0.2",
];

const SEEDS: [u64; 3] = [11, 12, 13];

fn tiny_case(d: &Dir) {
    let path = format!("{}/configs/tiny_granular.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    d.write(
        "tiny.toml",
        &text.replace("output = \"../out/tiny-granular\"", "output = \"out\""),
    );
}

/// `fdem run tiny.toml --quiet --output OUT` + the shortening + `extra`.
fn run(d: &Dir, out: &str, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["run", "tiny.toml", "--quiet", "--output", out];
    args.extend(SHORT);
    args.extend(extra);
    d.fdem(&args)
}

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// Every file under `dir` (relative path → bytes), summary.json without its timings, checkpoints
/// left out (they hold the timings of the stages done).
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, d: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            let name = p.strip_prefix(base).unwrap().display().to_string();
            if p.is_dir() {
                walk(base, &p, out);
            } else if name.ends_with("summary.json") {
                let mut v = json(&p);
                strip_timings(&mut v, &["threads"]);
                out.insert(name, v.to_string().into_bytes());
            } else if !name.ends_with("checkpoint.json") {
                out.insert(name, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn assert_same_tree(a: &Path, b: &Path) {
    let (ta, tb) = (tree(a), tree(b));
    assert_eq!(
        ta.keys().collect::<Vec<_>>(),
        tb.keys().collect::<Vec<_>>(),
        "different files"
    );
    for (k, v) in &ta {
        assert!(
            *v == tb[k],
            "{k} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

/// The stress where the (strain, stress) rows of a stress_strain.csv first reach `e`, linear
/// between the rows around it.
fn stress_at(csv: &str, e: f64) -> Option<f64> {
    let rows: Vec<(f64, f64)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (f[2], f[3])
        })
        .collect();
    let i = rows.iter().position(|r| r.0 >= e)?;
    let ((e0, s0), (e1, s1)) = (rows[i - 1], rows[i]);
    Some(s0 + (s1 - s0) * (e - e0) / (e1 - e0))
}

/// Each replica's quantities in ensemble.json are its own summary's (and curve's), and the
/// statistics are those of the replicas' values.
fn assert_ensemble_matches_summaries(out: &Path) {
    let ens = json(&out.join("ensemble.json"));
    assert_eq!(ens["count"], 3);
    let reps = ens["replicas"].as_array().unwrap();
    let mut porosities = Vec::new();
    for (r, seed) in reps.iter().zip(SEEDS) {
        assert_eq!(r["seed"], seed);
        let folder = format!("seed_{seed:04}");
        assert_eq!(r["folder"], folder.as_str());
        let s = json(&out.join(&folder).join("summary.json"));
        assert_eq!(s["seed"], seed);
        let settle = &s["stages"][0];
        assert_eq!(settle["kind"], "settle");
        assert_eq!(r["porosity"], settle["porosity_settled"]);
        porosities.push(r["porosity"].as_f64().unwrap());
        let compress = &s["stages"][2];
        assert_eq!(compress["kind"], "compress");
        assert!(r["constrained_modulus"].is_number(), "{r}");
        assert_eq!(r["constrained_modulus"], s["constrained_modulus"]);
        assert_eq!(r["k0"], s["k0"]);
        for k in ["secant_modulus", "k0_incremental"] {
            // absent from the summary: null here
            let want = compress.get(k).cloned().unwrap_or(Value::Null);
            assert_eq!(r[k], want, "{k}");
        }
        let csv = std::fs::read_to_string(out.join(&folder).join("stress_strain.csv")).unwrap();
        let at = stress_at(&csv, 0.0025).expect("the curve reaches 0.25 %");
        assert_eq!(r["stress_at_0.25pct"].as_f64(), Some(at));
        // the curve ends at 0.3 %
        for k in ["stress_at_0.5pct", "stress_at_1pct", "stress_at_2pct"] {
            assert_eq!(r[k], Value::Null, "{k}");
        }
    }
    assert!(
        porosities[0] != porosities[1] && porosities[1] != porosities[2],
        "three seeds, three packings: {porosities:?}"
    );
    for q in ens["quantities"].as_array().unwrap() {
        let q = q.as_str().unwrap();
        let xs: Vec<f64> = reps.iter().filter_map(|r| r[q].as_f64()).collect();
        let st = &ens["statistics"][q];
        assert_eq!(st["n"], xs.len(), "{q}");
        if xs.len() == 3 {
            let mean = (xs[0] + xs[1] + xs[2]) / 3.0;
            let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
            assert_eq!(st["mean"].as_f64(), Some(mean), "{q}");
            let (got_sd, got_se) = (st["sd"].as_f64().unwrap(), st["se"].as_f64().unwrap());
            assert!((got_sd - sd).abs() <= 1e-12 * sd, "{q}: {got_sd} vs {sd}");
            assert!((got_se - sd / 3f64.sqrt()).abs() <= 1e-12 * sd, "{q}");
        } else {
            assert_eq!(st["mean"], Value::Null, "{q}");
        }
    }
}

/// `fdem ensemble --modulus-window --modulus-from --name` on the replicas in `a`: under the
/// protocol they ran with (auto, top) every value is the summaries' own, exactly; under another
/// window and wall the modulus changes and the rest stays; bad flags exit 2, naming the flag.
fn refits(d: &Dir, a: &Path) {
    let refit = |name: &str, window: &str, from: &str| {
        let o = d.fdem(&[
            "ensemble",
            "a",
            "--quiet",
            "--modulus-window",
            window,
            "--modulus-from",
            from,
            "--name",
            name,
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        json(&a.join(format!("{name}.json")))
    };
    let plain = json(&a.join("ensemble.json"));
    assert_eq!(plain["refit"], Value::Null);
    let same = refit("same", "auto", "top");
    assert_eq!(same["refit"]["modulus_window"], "auto");
    assert_eq!(same["refit"]["modulus_from"], "top");
    assert_eq!(same["replicas"], plain["replicas"]);
    assert_eq!(same["statistics"], plain["statistics"]);
    assert!(a.join("same.csv").is_file());
    let other = refit("bottom", "0.001,0.003", "bottom");
    assert_eq!(other["refit"]["modulus_window"]["strain"][1], 0.003);
    for (x, y) in other["replicas"]
        .as_array()
        .unwrap()
        .iter()
        .zip(plain["replicas"].as_array().unwrap())
    {
        assert_eq!(x["k0"], y["k0"]);
        assert_eq!(x["porosity"], y["porosity"]);
        let (m, m0) = (
            x["constrained_modulus"].as_f64(),
            y["constrained_modulus"].as_f64(),
        );
        assert!(m.is_some() && m != m0, "{m:?} vs {m0:?}");
    }
    for (flag, value) in [
        ("--modulus-window", "0.02,0.01"),
        ("--modulus-from", "side"),
        ("--name", "a/b"),
    ] {
        let o = d.fdem(&["ensemble", "a", "--quiet", flag, value]);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}");
        assert!(stderr(&o).contains(flag), "{}", stderr(&o));
    }
    for stem in ["same", "bottom"] {
        for ext in [".json", ".csv", "_curve.csv", ".png"] {
            std::fs::remove_file(a.join(format!("{stem}{ext}"))).unwrap();
        }
    }
}

/// Three replicas: the ensemble holds each replica's own values and their statistics; `--jobs 2`
/// reproduces every file of `--jobs 1` (but timings); `fdem ensemble` rewrites the same
/// ensemble; `--resume` after a replica was deleted recomputes that one only; a replica that
/// fails does not stop the others and is named (exit 1).
#[test]
fn replicas_ensemble_jobs_and_resume() {
    let d = Dir::new();
    tiny_case(&d);
    let o = run(&d, "a", &["--replicas", "3", "--jobs", "1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let a = d.path().join("a");
    assert_ensemble_matches_summaries(&a);
    let csv = std::fs::read_to_string(a.join("ensemble.csv")).unwrap();
    assert!(
        csv.starts_with("seed,folder,porosity,constrained_modulus,"),
        "{csv}"
    );
    assert_eq!(csv.lines().count(), 1 + 3 + 4, "{csv}");

    // the same ensemble two at a time: every file identical
    let o = run(&d, "b", &["--replicas", "3", "--jobs", "2"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let b = d.path().join("b");
    assert_same_tree(&a, &b);
    let before = std::fs::read(a.join("ensemble.json")).unwrap();
    let o = d.fdem(&["ensemble", "a", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(std::fs::read(a.join("ensemble.json")).unwrap() == before);
    refits(&d, &a);

    // delete one replica and resume: only that one runs again (the others keep their timings)
    std::fs::remove_dir_all(b.join("seed_0012")).unwrap();
    let kept: Vec<Vec<u8>> = [11, 13]
        .map(|s| std::fs::read(b.join(format!("seed_{s:04}/summary.json"))).unwrap())
        .to_vec();
    let o = run(&d, "b", &["--replicas", "3", "--jobs", "2", "--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for (s, k) in [11, 13].iter().zip(&kept) {
        let now = std::fs::read(b.join(format!("seed_{s:04}/summary.json"))).unwrap();
        assert!(now == *k, "seed {s} was run again");
    }
    assert_same_tree(&a, &b);

    // resuming with other settings would keep replicas run under the old ones: refused, exit 2,
    // before anything runs or changes
    let before = tree(&b);
    let o = run(
        &d,
        "b",
        &[
            "--replicas",
            "3",
            "--resume",
            "--set",
            "contact.friction_angle=20",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("seed 11 in") && err.contains("finished under other settings"),
        "{err}"
    );
    assert!(tree(&b) == before, "the refused resume changed the folder");

    // a replica that cannot run (a broken checkpoint to resume from): the others stand
    std::fs::remove_file(b.join("seed_0013/summary.json")).unwrap();
    std::fs::write(b.join("seed_0013/checkpoint.json"), "not a checkpoint").unwrap();
    let o = run(&d, "b", &["--replicas", "3", "--resume"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("1 of 3 replicas failed: seed 13"), "{err}");
    assert!(err.contains("seed 13 failed: "), "{err}");
    let ens = json(&b.join("ensemble.json"));
    assert_eq!(ens["count"], 2);
    assert_eq!(ens["replicas"][1]["seed"], 12);
}

/// Ctrl-C during the first of two replicas stops the ensemble (exit 130) before the second
/// starts; `--resume` continues the first from its checkpoint and runs the second. The first
/// replica is then identical to a plain `fdem run` with its seed (the cluster way).
#[test]
fn ctrl_c_stops_the_ensemble_and_resume_continues_it() {
    let d = Dir::new();
    tiny_case(&d);
    let every = ["--set", "output.checkpoint_every=2000"];
    let mut args = vec![
        "run",
        "tiny.toml",
        "--quiet",
        "--output",
        "c",
        "--replicas",
        "2",
    ];
    args.extend(SHORT);
    args.extend(every);
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_fdem"))
        .args(&args)
        .current_dir(d.path())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // the first checkpoint is written after the Ctrl-C handler is set
    let first = d.path().join("c/seed_0011/checkpoint.json");
    let t0 = std::time::Instant::now();
    while !first.exists() {
        assert!(t0.elapsed().as_secs() < 300, "no checkpoint after 300 s");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let pid = child.id().to_string();
    let k = std::process::Command::new("kill")
        .args(["-INT", &pid])
        .status();
    assert!(k.unwrap().success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let s = json(&d.path().join("c/seed_0011/summary.json"));
    assert_eq!(s["error"], "interrupted");
    assert!(
        !d.path().join("c/seed_0012").exists(),
        "the second replica started"
    );

    let mut args = vec![
        "run",
        "tiny.toml",
        "--output",
        "c",
        "--replicas",
        "2",
        "--resume",
    ];
    args.extend(SHORT);
    args.extend(every);
    let o = d.fdem(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("seed 11: resuming into"), "{err}");
    assert!(err.contains("seed 12: running into"), "{err}");
    assert_eq!(json(&d.path().join("c/ensemble.json"))["count"], 2);

    let o = run(
        &d,
        "plain/seed_0011",
        &["--set", "run.seed=11", every[0], every[1]],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_same_tree(
        &d.path().join("c/seed_0011"),
        &d.path().join("plain/seed_0011"),
    );
}

/// Bad arguments exit 2 with a message naming what is wrong, before anything runs.
#[test]
fn bad_replica_arguments_exit_2() {
    let d = Dir::new();
    tiny_case(&d);
    for (args, says) in [
        (
            &["--replicas", "0"][..],
            "'--replicas <N>': must be at least 1",
        ),
        (
            &["--replicas", "2", "--jobs", "0"][..],
            "'--jobs <J>': must be at least 1",
        ),
        (&["--replicas", "x"][..], "expected a whole number"),
        (&["--jobs", "2"][..], "--replicas"),
        (&["--replicas", "100000000"][..], "must be at most 10000"),
        (
            &["--replicas", "2", "--set", "run.seed=18446744073709551615"][..],
            "run.seed",
        ),
    ] {
        let o = run(&d, "out", args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    }
    assert!(!d.path().join("out").exists(), "nothing is written");
    std::fs::create_dir(d.path().join("empty")).unwrap();
    std::fs::create_dir(d.path().join("empty/frames")).unwrap();
    for (dir, says) in [
        ("empty", "holds no replica: no subfolder has a summary.json"),
        ("missing", "cannot read the ensemble folder"),
    ] {
        let o = d.fdem(&["ensemble", dir]);
        assert_eq!(o.status.code(), Some(2), "{dir}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{dir}: {}", stderr(&o));
        assert!(stderr(&o).contains(dir), "{dir}: {}", stderr(&o));
    }
}
