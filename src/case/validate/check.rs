//! Range checks that produce uniform messages, and the lookups that several sections share.

use super::R;
use crate::case::{Material, Motion, Source};
use crate::error::CaseError;
use crate::geom::Vec2;

/// Range checks that produce uniform messages.
pub(super) struct Check<'a> {
    pub(super) src: &'a Source,
}

impl Check<'_> {
    pub(super) fn err(&self, key: &str, msg: impl Into<String>) -> CaseError {
        self.src.error(key, msg)
    }
    pub(super) fn finite(&self, key: &str, v: f64) -> R<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(key, "must be a finite number"))
        }
    }
    pub(super) fn positive(&self, key: &str, v: f64, what: &str) -> R<f64> {
        if self.finite(key, v)? > 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, format!("{what} must be > 0")))
        }
    }
    pub(super) fn non_negative(&self, key: &str, v: f64, what: &str) -> R<f64> {
        if self.finite(key, v)? >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, format!("{what} must be >= 0")))
        }
    }
    /// `lo <= v < hi` (closed = false: `lo < v < hi`).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn range(
        &self,
        key: &str,
        v: f64,
        lo: f64,
        hi: f64,
        lo_closed: bool,
        hi_closed: bool,
        what: &str,
    ) -> R<f64> {
        self.finite(key, v)?;
        let ok_lo = if lo_closed { v >= lo } else { v > lo };
        let ok_hi = if hi_closed { v <= hi } else { v < hi };
        if ok_lo && ok_hi {
            Ok(v)
        } else {
            let l = if lo_closed { '[' } else { '(' };
            let h = if hi_closed { ']' } else { ')' };
            Err(self.err(key, format!("{what} must be in {l}{lo}, {hi}{h}")))
        }
    }
    pub(super) fn pair(&self, key: &str, v: &[f64]) -> R<Vec2> {
        if v.len() != 2 {
            return Err(self.err(key, format!("expected 2 numbers [x, y], got {}", v.len())));
        }
        Ok([self.finite(key, v[0])?, self.finite(key, v[1])?])
    }
    pub(super) fn at_least(&self, key: &str, v: u64, lo: u64, what: &str) -> R<u64> {
        if v >= lo {
            Ok(v)
        } else {
            Err(self.err(key, format!("{what} must be >= {lo}")))
        }
    }
}

/// The index of the material `name`, or an error that lists the defined ones.
pub(super) fn material_index(c: &Check, key: &str, name: &str, materials: &[Material]) -> R<usize> {
    materials
        .iter()
        .position(|m| m.name == name)
        .ok_or_else(|| {
            let known: Vec<_> = materials
                .iter()
                .map(|m| format!("\"{}\"", m.name))
                .collect();
            c.err(
                key,
                if known.is_empty() {
                    format!(
                        "unknown material \"{name}\": the case defines no [materials.NAME] section"
                    )
                } else {
                    format!("unknown material \"{name}\"; defined: {}", known.join(", "))
                },
            )
        })
}

/// A body's or a stage override's `motion`: `"free"`, `"fixed"` or `{ velocity = [vx, vy] }`.
pub(super) fn motion(c: &Check, key: &str, v: &toml::Value) -> R<Motion> {
    const ALLOWED: &str = "allowed: \"free\", \"fixed\" or { velocity = [vx, vy] }";
    match v {
        toml::Value::String(s) if s == "free" => Ok(Motion::Free),
        toml::Value::String(s) if s == "fixed" => Ok(Motion::Fixed),
        toml::Value::Table(t) if t.len() == 1 && t.contains_key("velocity") => {
            let arr = t["velocity"].as_array().map(|a| {
                a.iter()
                    .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                    .collect::<Option<Vec<f64>>>()
            });
            match arr {
                Some(Some(a)) => Ok(Motion::Velocity(c.pair(key, &a)?)),
                _ => Err(c.err(key, format!("velocity must be [vx, vy] in m/s; {ALLOWED}"))),
            }
        }
        _ => Err(c.err(key, format!("unknown motion; {ALLOWED}"))),
    }
}
