//! `summary.json`: every numeric field within tolerance, every text, boolean and null equal,
//! timings and machine-dependent fields ignored.

use super::report::{Problem, Report};
use super::tolerance::Tolerances;
use crate::error::CaseError;
use serde_json::Value;

/// Whether the field at `path` (`stages[2].wall_seconds`, `stages[0].phase_seconds.contact`) is
/// ignored: the timings (every key ending in `wall_seconds` — `total_wall_seconds`,
/// `generate_wall_seconds` — every `element_steps_per_second`, everything under
/// `phase_seconds`), the case file's path (`case`), the version (`fdem_version`, so that a
/// regression check spans versions), the settings' fingerprint (`case_fingerprint`: a hash of
/// the settings' internal form, which changes with the version) and the thread count (`threads`: results do not depend on
/// it, and CI machines differ).
pub fn ignored_field(path: &str) -> bool {
    let keys: Vec<&str> = path
        .split('.')
        .map(|k| k.split('[').next().unwrap_or(k))
        .collect();
    let leaf = keys.last().copied().unwrap_or("");
    leaf.ends_with("wall_seconds")
        || leaf == "element_steps_per_second"
        || keys.contains(&"phase_seconds")
        || (keys.len() == 1
            && matches!(
                leaf,
                "case" | "fdem_version" | "threads" | "case_fingerprint"
            ))
}

/// The leaves of `v` with their paths, in key order (serde_json's maps are sorted).
pub(crate) fn leaves<'a>(path: String, v: &'a Value, out: &mut Vec<(String, &'a Value)>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                leaves(p, x, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaves(format!("{path}[{i}]"), x, out);
            }
        }
        _ => out.push((path, v)),
    }
}

/// The paths of the objects and arrays in `v` (the root is `""`).
fn containers(path: String, v: &Value, out: &mut std::collections::BTreeSet<String>) {
    let sep = if path.is_empty() { "" } else { "." };
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                containers(format!("{path}{sep}{k}"), x, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                containers(format!("{path}[{i}]"), x, out);
            }
        }
        _ => return,
    }
    out.insert(path);
}

/// Whether the field `path`, absent from the reference whose containers are `have`, is a key
/// added to an object the reference has (`stages[1].energy_warning`, or a new object such as
/// `stages[1].balance.created`), not an entry added to an array (`stages[3].k0`, `warnings[2]`).
fn new_key(path: &str, have: &std::collections::BTreeSet<String>) -> bool {
    // the deepest container of the reference that `path` lies in; what follows it decides
    let mut cut = path.len();
    loop {
        let head = &path[..cut];
        if have.contains(head) {
            return path[cut..].starts_with('.') || (cut == 0 && !path.starts_with('['));
        }
        match head.rfind(['.', '[']) {
            Some(i) => cut = i,
            None if cut > 0 => cut = 0,
            None => return false,
        }
    }
}

fn parse(path: &str, text: &str) -> Result<Value, CaseError> {
    serde_json::from_str(text).map_err(|e| CaseError::new(format!("{path}: not valid JSON: {e}")))
}

/// Compares the JSON file `name` of the two folders, given as text.
pub fn compare(
    name: &str,
    (ref_path, reference): (&str, &str),
    (res_path, result): (&str, &str),
    tol: &Tolerances,
    report: &mut Report,
) -> Result<(), CaseError> {
    let (a, b) = (parse(ref_path, reference)?, parse(res_path, result)?);
    let (mut la, mut lb) = (Vec::new(), Vec::new());
    leaves(String::new(), &a, &mut la);
    leaves(String::new(), &b, &mut lb);
    let keep = |p: &str| !ignored_field(p) && !tol.ignored(name, p);
    let lb: std::collections::BTreeMap<&str, &Value> = lb
        .iter()
        .filter(|(p, _)| keep(p))
        .map(|(p, v)| (p.as_str(), *v))
        .collect();
    let la: std::collections::BTreeMap<&str, &Value> = la
        .iter()
        .filter(|(p, _)| keep(p))
        .map(|(p, v)| (p.as_str(), *v))
        .collect();
    for (p, x) in &la {
        let Some(y) = lb.get(p) else {
            report.problems.push(Problem::Missing {
                file: name.to_string(),
                item: format!("field {p}"),
            });
            continue;
        };
        match (x.as_f64(), y.as_f64()) {
            (Some(x), Some(y)) => report.value(name, p, None, x, y, tol.get(name, p)),
            _ if x == y => {}
            _ => report.problems.push(Problem::Text {
                file: name.to_string(),
                item: p.to_string(),
                row: None,
                reference: x.to_string(),
                result: y.to_string(),
            }),
        }
    }
    let mut have = std::collections::BTreeSet::new();
    containers(String::new(), &a, &mut have);
    for p in lb.keys().filter(|p| !la.contains_key(*p)) {
        report.extra(name, format!("field {p}"), new_key(p, &have));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::tolerance::Tolerance;

    #[test]
    fn timings_paths_and_versions_are_ignored() {
        for p in [
            "total_wall_seconds",
            "generate_wall_seconds",
            "stages[1].wall_seconds",
            "stages[0].element_steps_per_second",
            "stages[2].phase_seconds.contact",
            "case",
            "fdem_version",
            "threads",
            "case_fingerprint",
        ] {
            assert!(ignored_field(p), "{p}");
        }
        for p in [
            "k0",
            "stages[2].k0",
            "stages[0].steps",
            "sample.porosity_achieved",
            "fracture.case",
        ] {
            assert!(!ignored_field(p), "{p}");
        }
    }

    #[test]
    fn numbers_texts_and_fields_are_compared() {
        let a = r#"{"k0": 0.4, "case": "a.toml", "stages": [{"ended_by": "criterion", "wall_seconds": 3.0, "steps": 10}], "x": 1}"#;
        let b = r#"{"k0": 0.41, "case": "b.toml", "stages": [{"ended_by": "max_steps", "wall_seconds": 9.0, "steps": 10}], "y": 1}"#;
        let mut r = Report::default();
        let t = Tolerances::uniform(Tolerance::default());
        compare("summary.json", ("a", a), ("b", b), &t, &mut r).unwrap();
        assert_eq!(r.outside(), 1);
        assert_eq!(r.largest()[0].item, "k0");
        assert_eq!(r.values(), 2, "k0 and stages[0].steps, not the timing");
        let items: Vec<String> = r.problems.iter().map(|p| p.to_string()).collect();
        assert_eq!(items.len(), 3, "{items:?}");
        assert!(items[0].contains("stages[0].ended_by"), "{items:?}");
        assert!(items[1].contains("missing field x") && items[2].contains("extra field y"));
        assert!(compare("s", ("a", "{"), ("b", "{}"), &t, &mut r).is_err());
    }

    #[test]
    fn keys_a_newer_version_adds_are_allowed_only_when_asked_and_never_array_entries() {
        let a = r#"{"k0": 0.4, "stages": [{"steps": 10}], "warnings": []}"#;
        let b = r#"{"k0": 0.4, "stages": [{"steps": 10, "balance": {"created": 0.01}, "note": "x"}, {"steps": 3}], "warnings": ["w"], "version_note": 1}"#;
        let t = Tolerances::uniform(Tolerance::default());
        let mut strict = Report::default();
        compare("summary.json", ("a", a), ("b", b), &t, &mut strict).unwrap();
        assert_eq!(strict.problems.len(), 5, "{:?}", strict.problems);
        let mut r = Report::allowing_new(true);
        compare("summary.json", ("a", a), ("b", b), &t, &mut r).unwrap();
        let items = |v: &[Problem]| -> Vec<String> { v.iter().map(|p| p.to_string()).collect() };
        let (fail, added) = (items(&r.problems), items(&r.added));
        assert_eq!(fail.len(), 2, "{fail:?}");
        assert!(fail[0].contains("field stages[1].steps"), "{fail:?}");
        assert!(fail[1].contains("field warnings[0]"), "{fail:?}");
        assert_eq!(added.len(), 3, "{added:?}");
        for k in [
            "stages[0].balance.created",
            "stages[0].note",
            "version_note",
        ] {
            assert!(added.iter().any(|p| p.contains(k)), "{k}: {added:?}");
        }
        assert!(!r.passed() && r.verdict().contains("3 new in the result, allowed"));
    }
}
