//! Warnings about a valid case whose settings lie outside what `fdem verify` has measured stable
//! (`docs/stability.md`). They do not stop a run: the run's own checks catch an instability
//! (exit code 1); these say beforehand that one is likely. `fdem check` prints them, `fdem run`
//! logs them and writes them into `summary.json`'s `warnings`.

use super::{Case, TimeStep};

/// The smallest contact-step limit that `fdem verify` measures with the paper's damping
/// (η = 4078 Pa·s), in units of the critical step Δt_crit: a triangle's corner seated in a notch
/// at p_n = 10E (the `contact step` rows).
pub const CONTACT_LIMIT_DAMPED: f64 = 0.77;

/// The same without viscous damping: two triangles pressed together at p_n = 10E (0.42; the
/// corner in a notch 0.45–0.49). The undamped paper sample agrees: it inverted an element in
/// relax at 0.6 on 5 of 5 packings and ran at 0.366 on 5 of 5 (`docs/stability.md`).
pub const CONTACT_LIMIT_UNDAMPED: f64 = 0.42;

/// The case's time-step warning (none or one): the stages whose step exceeds the measured limit
/// as a fraction of their critical step, the undamped limit where any material has
/// `damping = 0`. `fractions` holds each stage's fraction (`protocol::stage::step_and_fraction`:
/// its safety factor for the automatic step, Δt / Δt_crit for a fixed one). No warning where
/// nothing can come into contact (one body without `[fracture]`).
pub fn time_step(case: &Case, fractions: &[f64]) -> Vec<String> {
    let contacts = case.sample.is_some() || case.bodies.len() > 1 || case.fracture.is_some();
    if !contacts {
        return Vec::new();
    }
    let undamped: Vec<&str> = case
        .materials
        .iter()
        .enumerate()
        .filter(|(i, m)| m.damping == 0.0 && used(case, *i))
        .map(|(_, m)| m.name.as_str())
        .collect();
    let (limit, what) = if undamped.is_empty() {
        (CONTACT_LIMIT_DAMPED, "with the paper's damping".to_string())
    } else {
        (
            CONTACT_LIMIT_UNDAMPED,
            format!(
                "without viscous damping (material {} has damping = 0)",
                undamped.join(", ")
            ),
        )
    };
    let above: Vec<String> = case
        .stages
        .iter()
        .zip(fractions)
        .filter(|&(_, &g)| g > limit)
        .map(|(st, g)| format!("{} ({})", st.name, round3(*g)))
        .collect();
    if above.is_empty() {
        return Vec::new();
    }
    let (what_step, fix) = match case.solver.time_step {
        TimeStep::Auto => (
            "safety factor",
            format!("lower solver.safety (or the stage's safety) to {limit} or less"),
        ),
        TimeStep::Fixed(dt) => {
            let worst = fractions.iter().fold(0.0f64, |a, &g| a.max(g));
            (
                "fixed time step, as a fraction of the critical step,",
                format!(
                    "lower solver.time_step ({dt:e} s) to {:.3e} s or less, or use \"auto\"",
                    dt * limit / worst
                ),
            )
        }
    };
    vec![format!(
        "{what_step} above {limit} in stage(s) {}: the critical step is an estimate, and \
         `fdem verify` measures contact going unstable at {limit} x it {what} \
         (docs/stability.md); {fix}",
        above.join(", ")
    )]
}

/// `x` to three significant decimals, for the message (a safety factor prints as written).
fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Whether material `i` is the sample's or some `[[body]]`'s.
fn used(case: &Case, i: usize) -> bool {
    case.sample.as_ref().is_some_and(|s| s.material == i)
        || case.bodies.iter().any(|b| b.material == i)
}

/// A warning for each material that neither `[sample]` nor any `[[body]]` uses: a misspelt
/// name in `--set materials.NAME.…` or a material meant for a body that names another one
/// would otherwise change nothing without a word.
pub fn unused_materials(case: &Case) -> Vec<String> {
    case.materials
        .iter()
        .enumerate()
        .filter(|(i, _)| !used(case, *i))
        .map(|(_, m)| {
            format!(
                "material '{}' is used by no [sample] and no [[body]]: its settings change nothing",
                m.name
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_BODIES: &str =
        "[[body]]\nname = \"b\"\npolygon = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]\n\
         [[body]]\nname = \"c\"\npolygon = [[0.0, 2.0], [1.0, 2.0], [0.0, 3.0]]\n";

    fn case(extra: &str) -> Case {
        case_with(extra, "safety = 0.8")
    }

    fn case_with(extra: &str, late: &str) -> Case {
        case_of(extra, late, TWO_BODIES)
    }

    fn case_of(extra: &str, late: &str, bodies: &str) -> Case {
        let text = format!(
            "[materials.rock]\ndensity = 2000.0\nyoung = 1e9\n{extra}\n{bodies}\
             [[stage]]\nkind = \"relax\"\n[[stage]]\nkind = \"relax\"\nname = \"late\"\n{late}\n"
        );
        crate::case::from_text("advice.toml", &text).unwrap()
    }

    /// The automatic step's fractions: each stage's safety factor.
    fn auto(c: &Case) -> Vec<String> {
        let f: Vec<f64> = c
            .stages
            .iter()
            .map(|st| st.safety.unwrap_or(c.solver.safety))
            .collect();
        time_step(c, &f)
    }

    #[test]
    fn warns_where_the_measured_limits_say_so() {
        // damped: only the stage above the damped limit
        let w = auto(&case(""));
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("late (0.8)") && !w[0].contains("relax (0.2)"),
            "{w:?}"
        );
        // damped at 0.6, the paper's: below the damped limit
        assert!(auto(&case_with("[solver]\nsafety = 0.6", "")).is_empty());
        // undamped at the default safety 0.2: only the stage at 0.8
        let w = auto(&case("damping = 0.0"));
        assert!(
            w.len() == 1 && w[0].contains("rock") && !w[0].contains("relax (0.2)"),
            "{w:?}"
        );
        // undamped at 0.6: both stages
        let w = auto(&case("damping = 0.0\n[solver]\nsafety = 0.6"));
        assert!(
            w[0].contains("relax (0.6)") && w[0].contains("late (0.8)"),
            "{w:?}"
        );
        // one body without [fracture]: nothing can touch, no contact limit to warn about
        let one = case_of(
            "damping = 0.0",
            "safety = 0.8",
            "[[body]]\nname = \"b\"\npolygon = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]\n",
        );
        assert!(auto(&one).is_empty());
        // an undamped material that no body uses sets no limit, and is warned about itself
        let spare = case_with(
            "[materials.spare]\ndamping = 0.0\n[solver]\nsafety = 0.6",
            "",
        );
        assert!(auto(&spare).is_empty(), "{:?}", auto(&spare));
        let w = unused_materials(&spare);
        assert!(w.len() == 1 && w[0].contains("material 'spare'"), "{w:?}");
        assert!(unused_materials(&case("")).is_empty());
    }

    #[test]
    fn a_fixed_step_is_judged_by_its_fraction_of_the_critical_step() {
        let fixed = case_with("damping = 0.0\n[solver]\ntime_step = 1e-7", "");
        // 0.3 and 0.4 of the stages' critical steps: below the undamped limit
        assert!(time_step(&fixed, &[0.3, 0.4]).is_empty());
        // 0.5 in the second stage: warned, with the step that would be at the limit there
        let w = time_step(&fixed, &[0.3, 0.5]);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("late (0.5)")
                && !w[0].contains("relax (0.3)")
                && w[0].contains("8.400e-8 s or less"),
            "{w:?}"
        );
    }
}
