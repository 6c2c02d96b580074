//! `[output]`: frames, fields, body histories, energy rows and checkpoints.

use super::check::Check;
use super::R;
use crate::case::defaults as D;
use crate::case::raw::RawOutput;
use crate::case::{OutputSpec, FIELDS};

/// `fracture`: whether the case has `[fracture]` (then `broken` is a default field); `sample`:
/// whether it has a `[sample]` (then particles `p0`, `p1`, … may be named); `body_names`: the
/// walls and `[[body]]` names.
pub(super) fn validate_output(
    c: &Check,
    ro: RawOutput,
    fracture: bool,
    sample: bool,
    body_names: &[String],
) -> R<OutputSpec> {
    let fields = ro.fields.unwrap_or_else(|| {
        // `broken` only means something with [fracture]: then it is in the default set
        let n = if fracture { 6 } else { 5 };
        FIELDS[..n].iter().map(|s| s.to_string()).collect()
    });
    for f in &fields {
        if !FIELDS.contains(&f.as_str()) {
            return Err(c.err(
                "output.fields",
                format!("unknown field \"{f}\"; allowed: {}", FIELDS.join(", ")),
            ));
        }
    }
    let body_history = ro.body_history.unwrap_or_default();
    let is_particle = |b: &str| {
        sample && b.len() > 1 && b.starts_with('p') && b[1..].bytes().all(|c| c.is_ascii_digit())
    };
    for b in &body_history {
        if !body_names.contains(b) && !is_particle(b) {
            return Err(c.err(
                "output.body_history",
                format!(
                    "no body is named \"{b}\"; bodies: {}",
                    body_names.join(", ")
                ),
            ));
        }
    }
    Ok(OutputSpec {
        frame_every: c.non_negative(
            "output.frame_every",
            ro.frame_every.unwrap_or(D::FRAME_EVERY),
            "frame interval (s)",
        )?,
        fields,
        body_history,
        energy_every: ro.energy_every.unwrap_or(D::ENERGY_EVERY),
        checkpoint_every: ro.checkpoint_every.unwrap_or(D::CHECKPOINT_EVERY),
    })
}
