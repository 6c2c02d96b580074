//! Tolerances: the test `|result − reference| ≤ atol + rtol·max(|reference|, |result|)` (the
//! relative test with an absolute floor near zero, as in MercuryDPM's `fpdiff`), the defaults,
//! and the per-file and per-column overrides of an optional `compare.toml` in the reference folder.

use crate::error::{CaseError, Origin};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use toml::Spanned;

/// Default relative tolerance. fdem is deterministic, so the same build on the same machine
/// reproduces its outputs byte for byte; another CPU, C library (`libm`) or compiler may change the
/// last bit of a transcendental function, and a granular packing amplifies that bit over tens of
/// thousands of steps (measured in `docs/compare.md`: about 1e-9 relative on the tiny case). 1e-6
/// leaves three decades of margin above that and still catches any change of the physics.
pub const DEFAULT_RTOL: f64 = 1e-6;
/// Default absolute floor, for values that pass through zero (the first row's strain, a velocity
/// changing sign): fdem writes SI units, and 1e-9 is far below any stress (Pa), strain or time
/// (s) that means something, so near zero only this floor decides.
pub const DEFAULT_ATOL: f64 = 1e-9;

/// Relative and absolute tolerance of one comparison.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    pub rtol: f64,
    pub atol: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            rtol: DEFAULT_RTOL,
            atol: DEFAULT_ATOL,
        }
    }
}

impl Tolerance {
    /// The allowed difference between `a` and `b`: `atol + rtol·max(|a|, |b|)`.
    pub fn allowed(&self, a: f64, b: f64) -> f64 {
        self.atol + self.rtol * a.abs().max(b.abs())
    }

    /// Whether `a` and `b` agree: within [`Tolerance::allowed`], or both NaN, or the same infinity.
    pub fn accepts(&self, a: f64, b: f64) -> bool {
        a == b || (a.is_nan() && b.is_nan()) || (a - b).abs() <= self.allowed(a, b)
    }

    /// How far outside the tolerance a pair is: |a − b| / allowed (above 1 fails); 0 when they
    /// agree exactly, infinite when one is NaN or infinite and the other is not.
    pub fn excess(&self, a: f64, b: f64) -> f64 {
        if a == b || (a.is_nan() && b.is_nan()) {
            return 0.0;
        }
        let d = (a - b).abs();
        if !d.is_finite() {
            return f64::INFINITY;
        }
        let allowed = self.allowed(a, b);
        if allowed > 0.0 {
            d / allowed
        } else {
            f64::INFINITY
        }
    }
}

/// An override of `rtol`, `atol` or both.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Rule {
    rtol: Option<Spanned<f64>>,
    atol: Option<Spanned<f64>>,
}

/// The overrides for one file.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRule {
    rtol: Option<Spanned<f64>>,
    atol: Option<Spanned<f64>>,
    /// Columns (or summary.json fields, or VTU arrays) not compared at all.
    #[serde(default)]
    ignore: Vec<String>,
    #[serde(default)]
    columns: BTreeMap<String, Rule>,
}

/// The contents of `compare.toml`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    rtol: Option<Spanned<f64>>,
    atol: Option<Spanned<f64>>,
    #[serde(default)]
    files: BTreeMap<String, FileRule>,
}

/// One file's resolved tolerance, ignored columns and column tolerances.
#[derive(Clone, Debug, Default)]
struct FileTol {
    tol: Tolerance,
    ignore: Vec<String>,
    columns: BTreeMap<String, Tolerance>,
}

/// The tolerances in force: the base (command line, else `compare.toml`'s top level, else the
/// defaults), then a file's override, then a column's: the most specific wins.
#[derive(Clone, Debug, Default)]
pub struct Tolerances {
    base: Tolerance,
    files: BTreeMap<String, FileTol>,
}

impl Tolerances {
    /// Tolerances with no overrides.
    #[cfg(test)]
    pub fn uniform(base: Tolerance) -> Self {
        Tolerances {
            base,
            files: BTreeMap::new(),
        }
    }

    /// The tolerance for `column` (a CSV column, a summary.json field path such as
    /// `stages[2].k0`, or a VTU array) of `file` (a path relative to the folder). A column rule
    /// matches the exact name, or for a field path its last key (`k0`).
    pub fn get(&self, file: &str, column: &str) -> Tolerance {
        let Some(f) = self.files.get(file) else {
            return self.base;
        };
        let leaf = column.rsplit('.').next().unwrap_or(column);
        let cols = &f.columns;
        cols.get(column)
            .or_else(|| cols.get(leaf))
            .copied()
            .unwrap_or(f.tol)
    }

    /// Whether `column` of `file` is listed under that file's `ignore`.
    pub fn ignored(&self, file: &str, column: &str) -> bool {
        self.files
            .get(file)
            .is_some_and(|f| f.ignore.iter().any(|c| c == column))
    }

    /// Reads `compare.toml` (when `path` exists) on top of the command line's tolerances.
    /// Errors (exit 2) name the file, the line and the key.
    pub fn load(path: &Path, rtol: Option<f64>, atol: Option<f64>) -> Result<Self, CaseError> {
        for (flag, v) in [("--rtol", rtol), ("--atol", atol)] {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(CaseError::new(format!(
                        "{flag} {v}: a tolerance must be a finite number ≥ 0"
                    )));
                }
            }
        }
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
            Err(e) => {
                return Err(CaseError::new(format!(
                    "cannot read {}: {e}",
                    path.display()
                )))
            }
        };
        let err = |key: String, span: Option<std::ops::Range<usize>>, msg: String| CaseError {
            file: Some(path.to_path_buf()),
            origin: span.map_or(Origin::Whole, |s| {
                let before = text.get(..s.start).unwrap_or(&text);
                Origin::File {
                    line: before.matches('\n').count() + 1,
                    col: before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1,
                }
            }),
            key: (!key.is_empty()).then_some(key),
            value: None,
            message: msg,
        };
        let de = toml::de::Deserializer::parse(&text)
            .map_err(|e| err(String::new(), e.span(), e.message().trim().to_string()))?;
        let raw: Raw = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = e.path().to_string();
            err(
                key,
                e.inner().span(),
                e.inner().message().trim().to_string(),
            )
        })?;
        let value = |key: &str, v: &Option<Spanned<f64>>, fallback: f64| match v {
            None => Ok(fallback),
            Some(s) if s.get_ref().is_finite() && *s.get_ref() >= 0.0 => Ok(*s.get_ref()),
            Some(s) => Err(err(
                key.to_string(),
                Some(s.span()),
                format!("{}: a tolerance must be a finite number ≥ 0", s.get_ref()),
            )),
        };
        let defaults = Tolerance::default();
        let base = Tolerance {
            rtol: rtol.map_or_else(|| value("rtol", &raw.rtol, defaults.rtol), Ok)?,
            atol: atol.map_or_else(|| value("atol", &raw.atol, defaults.atol), Ok)?,
        };
        let mut files = BTreeMap::new();
        for (name, f) in &raw.files {
            let k = |leaf: &str| format!("files.\"{name}\".{leaf}");
            let ft = Tolerance {
                rtol: value(&k("rtol"), &f.rtol, base.rtol)?,
                atol: value(&k("atol"), &f.atol, base.atol)?,
            };
            let mut cols = BTreeMap::new();
            for (c, r) in &f.columns {
                let ck = |leaf: &str| k(&format!("columns.{c}.{leaf}"));
                let ct = Tolerance {
                    rtol: value(&ck("rtol"), &r.rtol, ft.rtol)?,
                    atol: value(&ck("atol"), &r.atol, ft.atol)?,
                };
                cols.insert(c.clone(), ct);
            }
            files.insert(
                name.clone(),
                FileTol {
                    tol: ft,
                    ignore: f.ignore.clone(),
                    columns: cols,
                },
            );
        }
        Ok(Tolerances { base, files })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_test_is_relative_with_an_absolute_floor() {
        let t = Tolerance {
            rtol: 1e-3,
            atol: 1e-6,
        };
        assert!(t.accepts(1000.0, 1000.9));
        assert!(!t.accepts(1000.0, 1001.1));
        assert!(t.accepts(0.0, 5e-7));
        assert!(!t.accepts(0.0, 2e-6));
        assert!(t.accepts(f64::NAN, f64::NAN));
        assert!(!t.accepts(1.0, f64::NAN));
        assert_eq!(t.excess(1.0, f64::NAN), f64::INFINITY);
        assert!((t.excess(1000.0, 1002.0) - 2.0 / (1e-6 + 1.002)).abs() < 1e-12);
    }

    #[test]
    fn overrides_go_from_base_to_file_to_column() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("compare.toml");
        std::fs::write(
            &p,
            "rtol = 1e-4\n[files.\"a.csv\"]\natol = 2.0\nignore = [\"time\"]\n\
             [files.\"a.csv\".columns.stress]\nrtol = 0.1\n",
        )
        .unwrap();
        let t = Tolerances::load(&p, None, Some(1e-5)).unwrap();
        assert_eq!(
            t.get("b.csv", "x"),
            Tolerance {
                rtol: 1e-4,
                atol: 1e-5
            }
        );
        assert_eq!(
            t.get("a.csv", "x"),
            Tolerance {
                rtol: 1e-4,
                atol: 2.0
            }
        );
        assert_eq!(
            t.get("a.csv", "stress"),
            Tolerance {
                rtol: 0.1,
                atol: 2.0
            }
        );
        assert_eq!(t.get("a.csv", "stages[1].stress").rtol, 0.1);
        assert!(t.ignored("a.csv", "time") && !t.ignored("a.csv", "stress"));
    }

    #[test]
    fn bad_values_and_keys_are_located() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("compare.toml");
        std::fs::write(&p, "[files.\"a.csv\"]\n\nrtol = -1.0\n").unwrap();
        let e = Tolerances::load(&p, None, None).unwrap_err().to_string();
        assert!(
            e.contains("compare.toml:3:") && e.contains("files.\"a.csv\".rtol"),
            "{e}"
        );
        std::fs::write(&p, "rtoll = 1.0\n").unwrap();
        let e = Tolerances::load(&p, None, None).unwrap_err().to_string();
        assert!(e.contains("compare.toml:1:") && e.contains("rtoll"), "{e}");
        assert!(Tolerances::load(&p.with_extension("none"), Some(-1.0), None).is_err());
    }
}
