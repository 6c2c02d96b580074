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

/// A body's or a stage override's `motion`: `"free"`, `"fixed"`, `{ velocity = [vx, vy] }` or
/// `{ servo_stress = σ, servo_max_velocity = v }` (the speed cap optional).
pub(super) fn motion(c: &Check, key: &str, v: &toml::Value) -> R<Motion> {
    const ALLOWED: &str = "allowed: \"free\", \"fixed\", { velocity = [vx, vy] } or { servo_stress = σ (Pa), servo_max_velocity = v (m/s, optional) }";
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
        toml::Value::Table(t)
            if t.contains_key("servo_stress")
                && t.keys()
                    .all(|k| k == "servo_stress" || k == "servo_max_velocity") =>
        {
            let num = |k: &str| -> R<Option<f64>> {
                match t.get(k) {
                    None => Ok(None),
                    Some(x) => x
                        .as_float()
                        .or(x.as_integer().map(|i| i as f64))
                        .map(Some)
                        .ok_or_else(|| {
                            c.err(
                                &format!("{key}.{k}"),
                                format!("must be a number; {ALLOWED}"),
                            )
                        }),
                }
            };
            let stress = num("servo_stress")?.unwrap_or(0.0);
            let stress = c.positive(
                &format!("{key}.servo_stress"),
                stress,
                "servo stress (Pa, compression positive)",
            )?;
            let vmax =
                num("servo_max_velocity")?.unwrap_or(crate::case::defaults::SERVO_MAX_VELOCITY);
            let max_velocity = c.positive(
                &format!("{key}.servo_max_velocity"),
                vmax,
                "servo speed cap (m/s)",
            )?;
            Ok(Motion::Servo {
                stress,
                max_velocity,
            })
        }
        _ => Err(c.err(key, format!("unknown motion; {ALLOWED}"))),
    }
}
