//! `[[stage]]`: the kind and its stop criterion, the keys only some kinds take, and the stage's
//! damping, friction, mass scaling, step limits and motion overrides.

use super::check::{motion, Check};
use super::R;
use crate::case::defaults as D;
use crate::case::raw::RawStage;
use crate::case::{ModulusFrom, ModulusWindow, Motion, SolverSpec, Stage, StageKind, TimeStep};
use std::collections::BTreeMap;

/// The key paths of one stage: `stage.NAME.…` or `stage[i].…`.
struct Keys {
    base: String,
}

impl Keys {
    fn k(&self, f: &str) -> String {
        format!("{}.{f}", self.base)
    }
}

pub(super) fn validate_stage(
    c: &Check,
    i: usize,
    s: RawStage,
    prev: &[Stage],
    bodies: &[String],
    shear_box: &super::shear::ShearBox,
    solver: &SolverSpec,
) -> R<Stage> {
    let keys = Keys {
        base: match &s.name {
            Some(n) => format!("stage.{n}"),
            None => format!("stage[{i}]"),
        },
    };
    let k = |f: &str| keys.k(f);
    let kind_word = s.kind.clone().ok_or_else(|| {
        c.err(
            &keys.base,
            "missing key kind; allowed: \"settle\", \"relax\", \"compress\", \"dynamic\", \"biaxial\", \"shear\"",
        )
    })?;
    let name = s.name.clone().unwrap_or_else(|| kind_word.clone());
    if name.is_empty() {
        return Err(c.err(
            &k("name"),
            "must not be empty (leave it out to name the stage after its kind)",
        ));
    }
    if prev.iter().any(|p| p.name == name) {
        return Err(c.err(
            &k("name"),
            format!("two stages are named \"{name}\"; names must be unique"),
        ));
    }
    let kind = stage_kind(c, &keys, &kind_word, &s, bodies, shear_box)?;
    let gravity = match &s.gravity {
        Some(g) => c.pair(&k("gravity"), g)?,
        None => D::GRAVITY,
    };
    let default_max = D::MAX_STEPS.of(&kind).unwrap_or(u64::MAX);
    let motion = motion_overrides(c, &keys, s.motion.clone().unwrap_or_default(), bodies)?;
    // the walls a test stage drives: an override would measure a strain that never happened
    let driven: &[&str] = match kind {
        StageKind::Compress { .. } | StageKind::Biaxial { .. } => &crate::case::WALLS,
        StageKind::Shear { .. } => &crate::case::SHEAR_BOX,
        _ => &[],
    };
    if let Some((b, _)) = motion.iter().find(|(b, _)| driven.contains(&b.as_str())) {
        return Err(c.err(
            &keys.k(&format!("motion.{b}")),
            format!(
                "a {kind_word} stage moves and holds its walls ({}) itself: \
                 it takes no motion override for them",
                driven.join(", ")
            ),
        ));
    }
    let kinetic_damping = {
        let on = s.kinetic_damping.unwrap_or(D::KINETIC_DAMPING.of(&kind));
        if on && !matches!(kind, StageKind::Settle { .. } | StageKind::Relax { .. }) {
            return Err(c.err(&k("kinetic_damping"), "kinetic damping stops the motion at every peak of the kinetic energy: only settle and relax stages take it"));
        }
        on
    };
    let safety = match s.safety {
        None => None,
        Some(_) if matches!(solver.time_step, TimeStep::Fixed(_)) => {
            return Err(c.err(&k("safety"), "a stage's safety factor scales the automatic time step: set solver.time_step = \"auto\", or leave the stage's safety out"));
        }
        Some(v) => Some(c.range(&k("safety"), v, 0.0, 1.0, false, true, "safety factor")?),
    };
    Ok(Stage {
        safety,
        velocity_reset_every: s.velocity_reset_every.unwrap_or(D::VELOCITY_RESET_EVERY),
        kinetic_damping,
        local_damping: local_damping(c, &keys, s.local_damping, &kind, kinetic_damping)?,
        friction: s.friction.unwrap_or(D::FRICTION.of(&kind)),
        mass_scaling: mass_scaling(c, &keys, s.mass_scaling, &kind)?,
        selective_mass_scaling: selective_mass_scaling(c, &keys, s.selective_mass_scaling, &kind)?,
        max_steps: c.at_least(
            &k("max_steps"),
            s.max_steps.unwrap_or(default_max),
            1,
            "max_steps",
        )?,
        record_every: c.at_least(
            &k("record_every"),
            s.record_every.unwrap_or(D::RECORD_EVERY.of(&kind)),
            1,
            "record_every",
        )?,
        inflation_steps: matches!(kind, StageKind::Settle { .. })
            .then(|| s.inflation_steps.unwrap_or(D::INFLATION_STEPS)),
        name,
        kind,
        gravity,
        motion,
    })
}

/// The kind with its stop criterion; a key that belongs to another kind is an error.
fn stage_kind(
    c: &Check,
    keys: &Keys,
    kind_word: &str,
    s: &RawStage,
    bodies: &[String],
    shear_box: &super::shear::ShearBox,
) -> R<StageKind> {
    let k = |f: &str| keys.k(f);
    refuse_other_kinds_keys(c, &k, kind_word, s)?;
    if matches!(kind_word, "compress" | "biaxial") {
        shear_box.refuse_in(c, &k("kind"), kind_word)?;
    }
    match kind_word {
        "biaxial" => super::servo::biaxial(c, &k, s, bodies),
        "shear" => super::shear::shear(c, &k, s, bodies, shear_box),
        "settle" => {
            Ok(StageKind::Settle {
                until_max_overlap: c.range(
                    &k("until_max_overlap"),
                    s.until_max_overlap.unwrap_or(D::UNTIL_MAX_OVERLAP),
                    0.0,
                    1.0,
                    false,
                    false,
                    "until_max_overlap",
                )?,
            })
        }
        "relax" => {
            Ok(StageKind::Relax {
                until_kinetic_ratio: c.range(
                    &k("until_kinetic_ratio"),
                    s.until_kinetic_ratio.unwrap_or(D::UNTIL_KINETIC_RATIO),
                    0.0,
                    1.0,
                    false,
                    false,
                    "until_kinetic_ratio",
                )?,
                until_force_ratio: until_force_ratio(c, &k("until_force_ratio"), s)?,
                seating_stress: seating_stress(c, &k("seating_stress"), s.seating_stress, bodies)?,
            })
        }
        "compress" => {
            compress_kind(c, keys, s, bodies)
        }
        "dynamic" => {
            let duration = match s.duration {
                Some(d) => Some(c.positive(&k("duration"), d, "duration (s)")?),
                None => None,
            };
            if duration.is_none() && s.max_steps.is_none() {
                return Err(c.err(&keys.base, "a dynamic stage needs duration (s) or max_steps"));
            }
            Ok(StageKind::Dynamic { duration })
        }
        other => Err(c.err(&k("kind"), format!("unknown stage kind \"{other}\"; allowed: \"settle\", \"relax\", \"compress\", \"dynamic\", \"biaxial\", \"shear\""))),
    }
}

/// The stage keys that only some kinds take, with those kinds: one table for every kind, so
/// that a key can never be accepted silently by a kind that ignores it (`docs/case-format.md`,
/// the stage keys).
const KIND_KEYS: [(&str, &[&str]); 14] = [
    ("inflation_steps", &["settle"]),
    ("until_max_overlap", &["settle"]),
    ("until_kinetic_ratio", &["relax"]),
    ("until_force_ratio", &["relax"]),
    ("seating_stress", &["relax"]),
    ("platen_velocity", &["compress", "biaxial"]),
    ("until_strain", &["compress", "biaxial"]),
    ("modulus_window", &["compress"]),
    ("modulus_from", &["compress"]),
    ("confining_stress", &["biaxial"]),
    ("normal_stress", &["shear"]),
    ("shear_velocity", &["shear"]),
    ("until_displacement", &["shear"]),
    ("duration", &["dynamic"]),
];

/// Whether the stage gives the key `key` of [`KIND_KEYS`].
fn given(s: &RawStage, key: &str) -> bool {
    match key {
        "inflation_steps" => s.inflation_steps.is_some(),
        "until_max_overlap" => s.until_max_overlap.is_some(),
        "until_kinetic_ratio" => s.until_kinetic_ratio.is_some(),
        "until_force_ratio" => s.until_force_ratio.is_some(),
        "seating_stress" => s.seating_stress.is_some(),
        "platen_velocity" => s.platen_velocity.is_some(),
        "until_strain" => s.until_strain.is_some(),
        "modulus_window" => s.modulus_window.is_some(),
        "modulus_from" => s.modulus_from.is_some(),
        "confining_stress" => s.confining_stress.is_some(),
        "normal_stress" => s.normal_stress.is_some(),
        "shear_velocity" => s.shear_velocity.is_some(),
        "until_displacement" => s.until_displacement.is_some(),
        "duration" => s.duration.is_some(),
        other => unreachable!("{other} is not in KIND_KEYS"),
    }
}

/// Refuses the first key of [`KIND_KEYS`] (in table order) that the stage gives and its kind
/// does not take, naming the kinds that take it. An unknown kind is left to the caller.
fn refuse_other_kinds_keys(
    c: &Check,
    k: &dyn Fn(&str) -> String,
    kind: &str,
    s: &RawStage,
) -> R<()> {
    const KINDS: [&str; 6] = ["settle", "relax", "compress", "dynamic", "biaxial", "shear"];
    if !KINDS.contains(&kind) {
        return Ok(());
    }
    match KIND_KEYS
        .iter()
        .find(|(key, kinds)| !kinds.contains(&kind) && given(s, key))
    {
        Some((key, kinds)) => Err(c.err(
            &k(key),
            format!(
                "{key} is not a key of a {kind} stage (it belongs to {} stages)",
                kinds.join(" and ")
            ),
        )),
        None => Ok(()),
    }
}

/// A relax stage's `until_force_ratio`: a number in (0, 1), or `"none"` for the kinetic
/// criterion alone.
fn until_force_ratio(c: &Check, key: &str, s: &RawStage) -> R<Option<f64>> {
    let allowed = "allowed: a number in (0, 1), or \"none\" (the kinetic criterion alone)";
    let r = match &s.until_force_ratio {
        None => return Ok(D::UNTIL_FORCE_RATIO),
        Some(toml::Value::String(w)) if w == "none" => return Ok(None),
        Some(toml::Value::Float(x)) => *x,
        Some(toml::Value::Integer(i)) => *i as f64,
        Some(_) => return Err(c.err(key, allowed)),
    };
    c.range(key, r, 0.0, 1.0, false, false, "until_force_ratio")
        .map(Some)
        .map_err(|_| c.err(key, format!("{r} is out of range; {allowed}")))
}

/// A relax stage's `seating_stress`: positive, and only where there is a `top` wall to hold.
fn seating_stress(c: &Check, key: &str, v: Option<f64>, bodies: &[String]) -> R<Option<f64>> {
    let Some(v) = v else {
        return Ok(D::SEATING_STRESS);
    };
    let v = c.positive(key, v, "seating stress (Pa, compression positive)")?;
    if !bodies.iter().any(|b| b == "top") {
        return Err(c.err(
            key,
            "the seating stress is held by the top platen: the case has no body named \"top\"",
        ));
    }
    Ok(Some(v))
}

/// Per-body motion overrides, in name order; every name must be a body of the case.
fn motion_overrides(
    c: &Check,
    keys: &Keys,
    raw: BTreeMap<String, toml::Value>,
    bodies: &[String],
) -> R<Vec<(String, Motion)>> {
    let mut out = Vec::new();
    for (bname, m) in raw {
        let key = keys.k(&format!("motion.{bname}"));
        if !bodies.contains(&bname) {
            return Err(c.err(
                &key,
                format!(
                    "no body is named \"{bname}\"; bodies: {}",
                    bodies.join(", ")
                ),
            ));
        }
        let mv = motion(c, &key, &m)?;
        out.push((bname, mv));
    }
    Ok(out)
}

fn local_damping(
    c: &Check,
    keys: &Keys,
    raw: Option<f64>,
    kind: &StageKind,
    kinetic_damping: bool,
) -> R<f64> {
    c.range(
        &keys.k("local_damping"),
        // see the defaults' doc for why
        raw.unwrap_or(match kind {
            StageKind::Relax { .. } if !kinetic_damping => D::LOCAL_DAMPING_RELAX_UNDAMPED,
            _ => D::LOCAL_DAMPING.of(kind),
        }),
        0.0,
        1.0,
        true,
        false,
        "local damping",
    )
}

fn mass_scaling(c: &Check, keys: &Keys, raw: Option<f64>, kind: &StageKind) -> R<f64> {
    let kappa = raw.unwrap_or(D::MASS_SCALING);
    if !(kappa.is_finite() && kappa >= 1.0) {
        return Err(c.err(
            &keys.k("mass_scaling"),
            "mass scaling must be a number >= 1",
        ));
    }
    if kappa > 1.0 && matches!(kind, StageKind::Dynamic { .. }) {
        return Err(c.err(
            &keys.k("mass_scaling"),
            "mass scaling changes the dynamics: only settle, relax and compress stages take it",
        ));
    }
    Ok(kappa)
}

fn selective_mass_scaling(c: &Check, keys: &Keys, raw: Option<f64>, kind: &StageKind) -> R<f64> {
    let q = c.range(
        &keys.k("selective_mass_scaling"),
        raw.unwrap_or(D::SELECTIVE_MASS_SCALING.of(kind)),
        0.0,
        0.5,
        true,
        true,
        "selective mass scaling (the quantile of the triangles' time-step limits that sets the step)",
    )?;
    if q > 0.0 && matches!(kind, StageKind::Dynamic { .. }) {
        return Err(c.err(
            &keys.k("selective_mass_scaling"),
            "mass scaling changes the dynamics: only settle, relax and compress stages take it",
        ));
    }
    Ok(q)
}

/// `modulus_window`: `"auto"` or `[e1, e2]` with 0 ≤ e1 < e2 ≤ `until_strain`.
fn modulus_window(c: &Check, key: &str, s: &RawStage, until: f64) -> R<ModulusWindow> {
    let allowed =
        "allowed: \"auto\", or [e1, e2] with 0 <= e1 < e2 <= until_strain (absolute strains)";
    match &s.modulus_window {
        None => Ok(ModulusWindow::Auto),
        Some(toml::Value::String(w)) if w == "auto" => Ok(ModulusWindow::Auto),
        Some(toml::Value::Array(a)) if a.len() == 2 => {
            let num = |v: &toml::Value| match v {
                toml::Value::Float(x) => Some(*x),
                toml::Value::Integer(i) => Some(*i as f64),
                _ => None,
            };
            match (num(&a[0]), num(&a[1])) {
                (Some(e1), Some(e2)) => {
                    c.finite(key, e1)?;
                    c.finite(key, e2)?;
                    if e1 >= 0.0 && e1 < e2 && e2 <= until {
                        Ok(ModulusWindow::Strain([e1, e2]))
                    } else {
                        Err(c.err(key, format!("[{e1}, {e2}] is not a window inside the test (until_strain = {until}); {allowed}")))
                    }
                }
                _ => Err(c.err(key, format!("the strains must be numbers; {allowed}"))),
            }
        }
        Some(_) => Err(c.err(key, allowed)),
    }
}

/// `modulus_from`: `"top"`, `"bottom"` or `"mean"`.
fn modulus_from(c: &Check, key: &str, s: &RawStage) -> R<ModulusFrom> {
    match s.modulus_from.as_deref() {
        None | Some("top") => Ok(ModulusFrom::Top),
        Some("bottom") => Ok(ModulusFrom::Bottom),
        Some("mean") => Ok(ModulusFrom::Mean),
        Some(other) => Err(c.err(
            key,
            format!("unknown wall \"{other}\"; allowed: \"top\", \"bottom\", \"mean\""),
        )),
    }
}

/// A compress stage's kind: its walls, speed, end strain and modulus protocol.
fn compress_kind(c: &Check, keys: &Keys, s: &RawStage, bodies: &[String]) -> R<StageKind> {
    let k = |f: &str| keys.k(f);
    super::servo::require_walls(c, &k("kind"), "compress", bodies)?;
    let until_strain = until_strain(c, &k("until_strain"), s)?;
    Ok(StageKind::Compress {
        platen_velocity: c.positive(
            &k("platen_velocity"),
            s.platen_velocity.unwrap_or(D::PLATEN_VELOCITY),
            "platen velocity (m/s, downward)",
        )?,
        until_strain,
        modulus_window: modulus_window(c, &k("modulus_window"), s, until_strain)?,
        modulus_from: modulus_from(c, &k("modulus_from"), s)?,
    })
}

/// `until_strain` of a compress or biaxial stage, in (0, 1).
pub(super) fn until_strain(c: &Check, key: &str, s: &RawStage) -> R<f64> {
    c.range(
        key,
        s.until_strain.unwrap_or(D::UNTIL_STRAIN),
        0.0,
        1.0,
        false,
        false,
        "until_strain",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tiny case with its stages replaced by one stage of `kind` giving `extra`.
    fn with_stage(kind: &str, extra: &str) -> Result<crate::case::Case, String> {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/tiny_granular.toml");
        let text = std::fs::read_to_string(path).unwrap();
        let head = &text[..text.find("[[stage]]").expect("the tiny case has stages")];
        let tail = text.find("[output]").map_or("", |i| &text[i..]);
        let stage = format!("[[stage]]\nname = \"s\"\nkind = \"{kind}\"\n{extra}\n");
        crate::case::from_text("tiny.toml", &format!("{head}{stage}{tail}"))
            .map_err(|e| e.to_string())
    }

    /// A value of the type each key takes.
    fn value(key: &str) -> &'static str {
        match key {
            "inflation_steps" => "100",
            "modulus_window" => "\"auto\"",
            "modulus_from" => "\"top\"",
            _ => "0.01",
        }
    }

    /// Every kind refuses every kind-specific key it does not take (naming the key, the kind
    /// and the kinds that take it), and never refuses one it takes as another kind's.
    #[test]
    fn each_kind_refuses_the_keys_of_the_others() {
        for kind in ["settle", "relax", "compress", "dynamic", "biaxial", "shear"] {
            for (key, kinds) in KIND_KEYS {
                let r = with_stage(kind, &format!("{key} = {}", value(key)));
                let msg = r.err().unwrap_or_default();
                let refused = msg.contains("is not a key of a");
                if kinds.contains(&kind) {
                    assert!(!refused, "{kind} refuses its own {key}: {msg}");
                } else {
                    let want = format!(
                        "{key} is not a key of a {kind} stage (it belongs to {} stages)",
                        kinds.join(" and ")
                    );
                    assert!(msg.contains(&want), "{kind} with {key}: {msg}");
                    assert!(msg.contains(&format!("stage.s.{key}")), "{msg}");
                }
            }
        }
    }
}
