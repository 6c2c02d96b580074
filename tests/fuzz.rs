//! Input fuzzing: valid cases (the configs and the test cases) mutated at random — values out
//! of range, huge, tiny, zero, negative, NaN and infinite, wrong types, duplicate tables and
//! keys, truncated and deleted lines, unknown sections and keys, `--set` overrides — pushed
//! through the loader, the validator and the scene and model build (what `fdem check` and
//! `fdem generate` do) in-process, and a few hundred through the real `fdem check`.
//!
//! Allowed outcomes: accepted, or an error that names the place (`file:line:col`, a key, or the
//! `--set` argument) with exit code 2. Never a panic, a hang, an "internal error" or another exit
//! code. Deterministic: the mutations come from seeded `rand_pcg` streams.

use crate::util::*;
use fdem::error::{CaseError, Origin};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use std::path::Path;
use std::time::{Duration, Instant};

/// Cases mutated in-process.
const IN_PROCESS: usize = 4000;
/// Cases mutated and run through `fdem check`.
const THROUGH_BINARY: usize = 300;
/// Longest a single case may take through the loader and the scene build.
const CASE_LIMIT: Duration = Duration::from_secs(10);

/// The base cases: every config, and the test cases.
fn bases() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    let mut out: Vec<(String, String)> = names
        .iter()
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read_to_string(p).unwrap(),
            )
        })
        .collect();
    out.push(("small.toml".into(), SMALL_SAMPLE.to_string()));
    out.push(("curve.toml".into(), SMALL_SAMPLE.replace(
        "grading = [\n  { d = [0.015, 0.025], fraction = 0.5 },\n  { d = [0.008, 0.015], fraction = 0.5 },\n]",
        "grading_curve = { d = [0.008, 0.015, 0.025], passing = [0, 50, 100] }\nd_min_cut = 0.009\nsides = [3, 12]",
    )));
    out
}

/// Replacement values: out of range, huge, tiny, zero, negative, NaN, inf, wrong types.
const VALUES: &[&str] = &[
    "1e300",
    "-1e300",
    "1e-300",
    "-1e-300",
    "0",
    "0.0",
    "-1",
    "-0.5",
    "nan",
    "inf",
    "-inf",
    "0.5",
    "1.0",
    "2",
    "1e9",
    "1e20",
    "3",
    "64",
    "65",
    "100000000000",
    "18446744073709551615",
    "99999999999999999999",
    "-9223372036854775808",
    "\"text\"",
    "\"\"",
    "true",
    "false",
    "[]",
    "[1, 2, 3]",
    "[0.0, 0.0]",
    "[1e300, 1e300]",
    "[1e-300, 1e-300]",
    "[nan, 1.0]",
    "[3, 2]",
    "{}",
    "{ velocity = [1.0] }",
    "\"auto\"",
    "\"fixed\"",
    "[[0.0, 0.0], [1.0, 0.0]]",
    "1979-05-27",
    "0x10",
    "[\"stress\", \"bogus\"]",
    "2e-10",
    "1e299",
    "4.9e-324",
];

/// Numbers put in the place of another number.
const NUMBERS: &[&str] = &[
    "1e300",
    "-1e300",
    "1e-300",
    "0",
    "0.0",
    "-1",
    "-0.5",
    "nan",
    "inf",
    "-inf",
    "1e299",
    "2e-10",
    "1e9",
    "3",
    "100000000000",
    "4.9e-324",
    "1.0",
];

/// Byte spans of the numbers in `text` outside comments: a digit run (with `.`, `e`, signs)
/// not preceded by a letter, digit or `_`.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let (mut i, mut comment) = (0, false);
    while i < b.len() {
        match b[i] {
            b'#' => comment = true,
            b'\n' => comment = false,
            c if !comment
                && c.is_ascii_digit()
                && (i == 0
                    || !(b[i - 1].is_ascii_alphanumeric()
                        || b[i - 1] == b'_'
                        || b[i - 1] == b'.')) =>
            {
                let s = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
                let mut e = i;
                while e < b.len()
                    && (b[e].is_ascii_digit()
                        || b[e] == b'.'
                        || b[e] == b'e'
                        || b[e] == b'E'
                        || ((b[e] == b'-' || b[e] == b'+')
                            && (b[e - 1] == b'e' || b[e - 1] == b'E')))
                {
                    e += 1;
                }
                out.push((s, e));
                i = e;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// A number of the line scaled by a power of ten or negated.
fn scale_number(v: &str, rng: &mut Pcg64) -> Option<String> {
    let x: f64 = v.trim().parse().ok()?;
    let f = [
        1e-300, 1e-12, 1e-6, 1e-3, 10.0, 1e3, 1e6, 1e12, 1e300, -1.0, 0.0,
    ][rng.random_range(0..11)];
    Some(format!("{:e}", x * f))
}

/// Lines of the form `key = value` (not comments, not inside a multi-line array).
fn value_lines(lines: &[&str]) -> Vec<usize> {
    (0..lines.len())
        .filter(|&i| {
            let l = lines[i].trim_start();
            !l.starts_with('#') && !l.starts_with('[') && l.contains(" = ")
        })
        .collect()
}

/// One random mutation of `text`.
fn mutate(text: &str, rng: &mut Pcg64) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let vals = value_lines(&lines);
    let pick = |rng: &mut Pcg64, v: &[usize]| v[rng.random_range(0..v.len())];
    let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    match rng.random_range(0..10) {
        // one number anywhere (an element of an array, a class bound) replaced
        0..=1 if !numbers(text).is_empty() => {
            let spans = numbers(text);
            let (s, e) = spans[rng.random_range(0..spans.len())];
            let new = match rng.random_range(0..3) {
                0 => scale_number(&text[s..e], rng).unwrap_or_else(|| "0".into()),
                _ => NUMBERS[rng.random_range(0..NUMBERS.len())].to_string(),
            };
            return format!("{}{new}{}", &text[..s], &text[e..]);
        }
        // a value replaced (most often: that is where validation lives)
        2..=3 if !vals.is_empty() => {
            let i = pick(rng, &vals);
            let (k, v) = lines[i].split_once(" = ").unwrap();
            let v = v.split(" #").next().unwrap_or(v);
            let new = match rng.random_range(0..3) {
                0 => scale_number(v, rng)
                    .unwrap_or_else(|| VALUES[rng.random_range(0..VALUES.len())].to_string()),
                _ => VALUES[rng.random_range(0..VALUES.len())].to_string(),
            };
            out[i] = format!("{k} = {new}");
        }
        // a table header or a key line duplicated
        4 if !lines.is_empty() => {
            let i = rng.random_range(0..lines.len());
            let j = rng.random_range(0..=lines.len());
            out.insert(j, lines[i].to_string());
        }
        // truncated at a random character
        5 => {
            let n = text.chars().count();
            let cut = rng.random_range(0..=n);
            return text.chars().take(cut).collect();
        }
        // a line deleted
        6 if !lines.is_empty() => {
            out.remove(rng.random_range(0..lines.len()));
        }
        // an unknown section or key
        7 => {
            let j = rng.random_range(0..=lines.len());
            let s = [
                "[bogus]\nx = 1",
                "[sample.extra]\ny = 2",
                "typo_key = 1.0",
                "[[stage]]\nkind = \"settle\"\nname = \"settle\"",
                "[[body]]\nname = \"bottom\"\npolygon = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]",
            ][rng.random_range(0..5)];
            out.insert(j, s.to_string());
        }
        // a line truncated
        8 if !lines.is_empty() => {
            let i = rng.random_range(0..lines.len());
            let n = lines[i].chars().count();
            out[i] = lines[i].chars().take(rng.random_range(0..=n)).collect();
        }
        // two mutations
        _ => return mutate(&mutate(text, rng), rng),
    }
    let mut s = out.join("\n");
    s.push('\n');
    s
}

/// A random `--set` of a documented key (sometimes none).
fn random_set(rng: &mut Pcg64) -> Vec<String> {
    if rng.random_range(0..3) != 0 {
        return Vec::new();
    }
    let keys = fdem::case::defaults::KEYS;
    let k = keys[rng.random_range(0..keys.len())].path;
    let k = k
        .replace("materials.NAME", "materials.rock")
        .replace(
            "stage.",
            if rng.random_bool(0.5) {
                "stage.load."
            } else {
                "stage.settle."
            },
        )
        .replace("body.", "body.block.");
    let v = VALUES[rng.random_range(0..VALUES.len())];
    vec![format!("{k}={v}")]
}

/// The place an error names: a line and column, a key, or the `--set` argument.
fn names_a_place(e: &CaseError) -> bool {
    matches!(e.origin, Origin::File { .. } | Origin::Set(_))
        || e.key.is_some()
        || (e.file.is_some() && e.message.contains("nothing to simulate"))
}

/// Accepted cases larger than this many estimated triangles are only loaded and estimated by
/// the suite (a case at the limits takes about a minute to build).
const SUITE_TRIANGLES: f64 = 2e5;

/// Whether the case is valid but too large to build within the suite's time.
fn too_slow_for_the_suite(name: &str, text: &str, sets: &[String]) -> bool {
    let Ok(case) = fdem::case::from_text_with(name, text, sets) else {
        return false;
    };
    fdem::sample::cost::check(&case).is_ok_and(|c| c.triangles() > SUITE_TRIANGLES)
}

/// What `fdem check` and `generate` do before writing: load, validate, build the scene and the
/// model. Returns the error of an invalid case.
fn check_in_process(name: &str, text: &str, sets: &[String]) -> Result<(), CaseError> {
    let case = fdem::case::from_text_with(name, text, sets)?;
    let cost = fdem::sample::cost::check(&case)?;
    // keep the test fast: the large cases stop at the estimate
    if cost.triangles() > SUITE_TRIANGLES {
        return Ok(());
    }
    let scene = fdem::scene::build(&case)?;
    let model = fdem::model::Model::from_scene(&case, &scene);
    assert!(model.x.iter().all(|p| p[0].is_finite() && p[1].is_finite()));
    Ok(())
}

#[test]
fn mutated_cases_in_process() {
    let bases = bases();
    let mut rng = Pcg64::seed_from_u64(20151);
    let (mut accepted, mut rejected) = (0, 0);
    let mut failures = Vec::new();
    let t0 = Instant::now();
    for n in 0..IN_PROCESS {
        let (name, base) = &bases[n % bases.len()];
        let text = mutate(base, &mut rng);
        let sets = random_set(&mut rng);
        let t = Instant::now();
        let r = std::panic::catch_unwind(|| check_in_process(name, &text, &sets));
        let took = t.elapsed();
        match r {
            Ok(Ok(())) => accepted += 1,
            Ok(Err(e)) if names_a_place(&e) => rejected += 1,
            Ok(Err(e)) => {
                failures.push(format!("error names no place: {e}\n--set {sets:?}\n{text}"))
            }
            Err(_) => failures.push(format!("panic\n--set {sets:?}\n{text}")),
        }
        if took > CASE_LIMIT {
            failures.push(format!("took {took:?}\n--set {sets:?}\n{text}"));
        }
    }
    eprintln!(
        "fuzz in-process: {IN_PROCESS} cases, {accepted} accepted, {rejected} rejected, {} failures, {:.1} s",
        failures.len(),
        t0.elapsed().as_secs_f64()
    );
    assert!(
        failures.is_empty(),
        "{} failures; first:\n{}",
        failures.len(),
        failures[0]
    );
    // the mutations reach both outcomes
    assert!(accepted > IN_PROCESS / 20 && rejected > IN_PROCESS / 5);
}

/// Runs `fdem check` with a deadline; `None` if it had to be killed.
fn check_with_deadline(d: &Dir, args: &[String], limit: Duration) -> Option<std::process::Output> {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_fdem"))
        .args(args)
        .current_dir(d.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return Some(child.wait_with_output().unwrap());
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn mutated_cases_through_fdem_check() {
    let bases = bases();
    let mut rng = Pcg64::seed_from_u64(2015);
    let d = Dir::new();
    let mut failures = Vec::new();
    let (mut ok, mut invalid, mut large) = (0, 0, 0);
    for n in 0..THROUGH_BINARY {
        let (name, base) = &bases[n % bases.len()];
        let text = mutate(base, &mut rng);
        let sets = random_set(&mut rng);
        if too_slow_for_the_suite(name, &text, &sets) {
            large += 1;
            continue;
        }
        d.write(name, &text);
        let mut args = vec!["check".to_string(), name.clone()];
        for s in sets {
            args.push("--set".into());
            args.push(s);
        }
        let Some(o) = check_with_deadline(&d, &args, Duration::from_secs(30)) else {
            failures.push(format!("hang: {args:?}\n{text}"));
            continue;
        };
        let err = stderr(&o);
        let bad = err.contains("internal error") || err.contains("panicked");
        match o.status.code() {
            Some(0) if !bad => ok += 1,
            Some(2)
                if !bad
                    && err.lines().any(|l| {
                        l.starts_with("error: ")
                            && (l.contains(name.as_str()) || l.contains("--set"))
                    }) =>
            {
                invalid += 1
            }
            c => failures.push(format!("exit {c:?}: {err}\n{args:?}\n{text}")),
        }
    }
    eprintln!("fuzz through fdem check: {THROUGH_BINARY} cases, {ok} accepted, {invalid} rejected, {large} within the limits but too large to build in the suite, {} failures", failures.len());
    assert!(
        failures.is_empty(),
        "{} failures; first:\n{}",
        failures.len(),
        failures[0]
    );
}

#[test]
fn mutations_are_deterministic() {
    let (_, base) = &bases()[0];
    let run = |seed| {
        let mut rng = Pcg64::seed_from_u64(seed);
        (0..50).map(|_| mutate(base, &mut rng)).collect::<Vec<_>>()
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5), run(6));
}
