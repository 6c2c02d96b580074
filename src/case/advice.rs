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

/// The case's time-step warning (none or one): the stages whose safety factor exceeds the
/// measured limit, the undamped one where any material has `damping = 0`.
pub fn time_step(case: &Case) -> Vec<String> {
    if case.solver.time_step != TimeStep::Auto {
        return Vec::new();
    }
    let undamped: Vec<&str> = case
        .materials
        .iter()
        .filter(|m| m.damping == 0.0)
        .map(|m| m.name.as_str())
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
        .map(|st| (st, st.safety.unwrap_or(case.solver.safety)))
        .filter(|&(_, g)| g > limit)
        .map(|(st, g)| format!("{} ({g})", st.name))
        .collect();
    if above.is_empty() {
        return Vec::new();
    }
    vec![format!(
        "safety factor above {limit} in stage(s) {}: the automatic step is an estimate, and \
         `fdem verify` measures contact going unstable at {limit} x the critical step {what} \
         (docs/stability.md); lower solver.safety (or the stage's safety) to {limit} or less",
        above.join(", ")
    )]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(extra: &str) -> Case {
        case_with(extra, "safety = 0.8")
    }

    fn case_with(extra: &str, late: &str) -> Case {
        let text = format!(
            "[materials.rock]\ndensity = 2000.0\nyoung = 1e9\n{extra}\n\
             [[body]]\nname = \"b\"\npolygon = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]\n\
             [[stage]]\nkind = \"relax\"\n[[stage]]\nkind = \"relax\"\nname = \"late\"\n{late}\n"
        );
        crate::case::from_text("advice.toml", &text).unwrap()
    }

    #[test]
    fn warns_where_the_measured_limits_say_so() {
        // damped: only the stage above the damped limit
        let w = time_step(&case(""));
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("late (0.8)") && !w[0].contains("relax (0.2)"),
            "{w:?}"
        );
        // damped at 0.6, the paper's: below the damped limit
        assert!(time_step(&case_with("[solver]\nsafety = 0.6", "")).is_empty());
        // undamped at the default safety 0.2: only the stage at 0.8
        let w = time_step(&case("damping = 0.0"));
        assert!(
            w.len() == 1 && w[0].contains("rock") && !w[0].contains("relax (0.2)"),
            "{w:?}"
        );
        // undamped at 0.6: both stages
        let w = time_step(&case("damping = 0.0\n[solver]\nsafety = 0.6"));
        assert!(
            w[0].contains("relax (0.6)") && w[0].contains("late (0.8)"),
            "{w:?}"
        );
        // a fixed step: no advice on the automatic one
        let fixed = case_with(
            "damping = 0.0\n[solver]\ntime_step = 1e-7\nsafety = 0.6",
            "",
        );
        assert!(time_step(&fixed).is_empty());
    }
}
