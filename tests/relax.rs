//! The relax stage's kinetic damping (dynamic relaxation, docs/theory.md §5.4) against statics.

use crate::util::Dir;

/// An elastic block dropped onto a fixed floor under gravity (100 m/s², no material damping), as
/// it rests at the start: undamped, it oscillates about the position where the floor carries its
/// weight. Kinetic damping stops it at the first peak of the kinetic energy, which is there.
const BLOCK_ON_FLOOR: &str = r#"
[run]
name = "block-on-floor"
output = "out"

[materials.rock]
density = 2180.0
young = 20e9
poisson = 0.2
damping = 0.0

[contact]
friction_angle = 30.0
normal_penalty = 200e9

[[body]]
name = "block"
polygon = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]
element_size = 0.025

[[body]]
name = "bottom"
polygon = [[-0.02, -0.02], [0.12, -0.02], [0.12, 0.0], [-0.02, 0.0]]
motion = "fixed"
element_size = 0.04

[[stage]]
name = "relax"
kind = "relax"
gravity = [0.0, -100.0]
max_steps = 20000

[output]
frame_every = 0
energy_every = 0
body_history = ["bottom"]
"#;

/// The floor's vertical force in the last row of bodies.csv, and the stage's summary.
fn relax(d: &Dir, out: &str, sets: &[&str]) -> (f64, serde_json::Value) {
    let summary = d.run_summary("block.toml", out, sets);
    let csv = std::fs::read_to_string(d.path().join(out).join("bodies.csv")).unwrap();
    let last = csv.lines().last().unwrap();
    let fy: f64 = last.split(',').nth(9).unwrap().parse().unwrap();
    (fy, summary["stages"][0].clone())
}

/// Kinetic damping (the relax default) brings the block to rest where the floor carries its
/// weight ρ·A·g = 2180 N/m within 0.1 %, and the stage ends by its criterion. Without it (and
/// without local damping) the block is still oscillating after 20,000 steps.
#[test]
fn kinetic_damping_brings_a_block_to_static_equilibrium() {
    let d = Dir::new();
    d.write("block.toml", BLOCK_ON_FLOOR);
    let weight = 2180.0 * 0.1 * 0.1 * 100.0;
    let (fy, st) = relax(&d, "kd", &[]);
    assert_eq!(st["ended_by"], "criterion", "{st}");
    assert!(st["kinetic_damping_resets"].as_u64().unwrap() > 0, "{st}");
    assert!(
        (fy + weight).abs() < 1e-3 * weight,
        "floor force {fy} N/m against the weight {weight} N/m"
    );
    let (fy, st) = relax(
        &d,
        "free",
        &[
            "stage.relax.kinetic_damping=false",
            "stage.relax.local_damping=0.0",
        ],
    );
    assert_eq!(st["ended_by"], "max_steps", "{st}");
    assert!(st.get("kinetic_damping_resets").is_none(), "{st}");
    assert!(
        (fy + weight).abs() > 0.01 * weight,
        "undamped, the floor force {fy} N/m should still swing about the weight {weight} N/m"
    );
}

/// Any fixed body supports the block, not only one named like a container wall: on a floor
/// named "floor" the stage ends by its criterion with the floor's force balancing the weight
/// (the walls' balance used to count container walls only, so it stayed 1 and the stage ran
/// to max_steps).
#[test]
fn a_floor_with_any_name_is_a_support_for_the_relax_criterion() {
    let d = Dir::new();
    d.write(
        "block.toml",
        &BLOCK_ON_FLOOR.replace("\"bottom\"", "\"floor\""),
    );
    let (fy, st) = relax(&d, "floor", &[]);
    let weight = 2180.0 * 0.1 * 0.1 * 100.0;
    assert_eq!(st["ended_by"], "criterion", "{st}");
    assert!(st["wall_imbalance"].as_f64().unwrap() < 0.02, "{st}");
    assert!(
        (fy + weight).abs() < 1e-3 * weight,
        "floor {fy} N/m, weight {weight} N/m"
    );
}

/// The tiny granular case without its load stage, relaxed to the force criterion 0.01 with the
/// extra settings `sets`; its relax stage's summary entry.
fn tiny_relax(d: &Dir, out: &str, sets: &[&str]) -> serde_json::Value {
    let path = format!("{}/configs/tiny_granular.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    let cut = text.find("[[stage]]\nname = \"load\"").unwrap();
    let case = text[..cut].replace("output = \"../out/tiny-granular\"", "output = \"out\"")
        + "[output]\nframe_every = 0\nenergy_every = 0\n";
    d.write("tiny.toml", &case);
    let mut all = vec!["stage.relax.until_force_ratio=0.01"];
    all.extend_from_slice(sets);
    d.run_summary("tiny.toml", out, &all)["stages"][1].clone()
}

/// `seating_stress` (docs/validation/equilibrium.md): the relax stage seats the top platen and
/// drives it by servo towards that stress instead of lifting it clear. On the tiny case it
/// relaxes to the force criterion, which then needs the platen within 5 % of 0.2 MPa, the servo
/// entry and the wall-stress summary agreeing, and the walls in balance with the weight. Lifted
/// clear, the same packing leaves the platen below half the target (38 kPa measured: the
/// released top reaches it) and no servo acts.
#[test]
fn seating_stress_seats_the_platen_while_the_sample_relaxes() {
    let d = Dir::new();
    let target = 2e5;
    let st = tiny_relax(&d, "seated", &["stage.relax.seating_stress=2e5"]);
    assert_eq!(st["ended_by"], "criterion", "{st}");
    assert!(st["force_ratio"].as_f64().unwrap() < 0.01, "{st}");
    assert!(st["wall_imbalance"].as_f64().unwrap() < 0.02, "{st}");
    let servo = &st["servo"][0];
    assert_eq!(servo["body"], "top", "{st}");
    assert_eq!(servo["target_stress"].as_f64().unwrap(), target, "{st}");
    let held = servo["held_stress"].as_f64().unwrap();
    let top = st["top_stress"].as_f64().unwrap();
    assert!((top - held).abs() < 1e-9 * target, "top {top} Pa: {st}");
    assert!(
        (top - target).abs() <= 0.05 * target,
        "seated platen stress {top} Pa: {st}"
    );
    let lifted = tiny_relax(&d, "lifted", &[]);
    assert!(lifted.get("servo").is_none(), "{lifted}");
    let free = lifted["top_stress"].as_f64().unwrap();
    assert!(
        free < 0.5 * target,
        "lifted platen stress {free} Pa: {lifted}"
    );
}

/// The time-step advice reaches `summary.json`: the undamped block at the default safety (0.2)
/// gets no warning; at 0.5, above the smallest undamped contact limit that `fdem verify`
/// measures (0.42 × the critical step), the top level's `warnings` names the stage.
#[test]
fn undamped_contact_above_the_measured_limit_is_warned_in_the_summary() {
    let d = Dir::new();
    d.write("block.toml", BLOCK_ON_FLOOR);
    let warnings = |out: &str, sets: &[&str]| {
        d.run_summary("block.toml", out, sets)["warnings"]
            .as_array()
            .unwrap()
            .clone()
    };
    assert!(warnings("plain", &["stage.relax.max_steps=10"]).is_empty());
    let w = warnings("fast", &["stage.relax.max_steps=10", "solver.safety=0.5"]);
    assert_eq!(w.len(), 1, "{w:?}");
    let text = w[0].as_str().unwrap();
    assert!(
        text.contains("0.42") && text.contains("relax (0.5)") && text.contains("damping = 0"),
        "{text}"
    );
}

/// A fixed `solver.time_step` is judged by its fraction of the stage's critical step (read here
/// from the automatic step at safety 0.2): at 0.9 of it the undamped block is warned, with the
/// step that would sit at the measured limit; at 0.3 not.
#[test]
fn a_fixed_step_above_the_measured_limit_is_warned_in_the_summary() {
    let d = Dir::new();
    d.write("block.toml", BLOCK_ON_FLOOR);
    let auto = d.run_summary("block.toml", "auto", &["stage.relax.max_steps=10"]);
    let critical = auto["stages"][0]["time_step"].as_f64().unwrap() / 0.2;
    let warnings = |out: &str, fraction: f64| {
        let set = format!("solver.time_step={:e}", fraction * critical);
        d.run_summary("block.toml", out, &["stage.relax.max_steps=10", &set])["warnings"]
            .as_array()
            .unwrap()
            .clone()
    };
    assert!(warnings("slow", 0.3).is_empty());
    let w = warnings("fast", 0.9);
    assert_eq!(w.len(), 1, "{w:?}");
    let text = w[0].as_str().unwrap();
    let suggested = format!("{:.3e} s or less", 0.42 * critical);
    assert!(
        text.contains("relax (0.9)") && text.contains(&suggested),
        "{text} (expected {suggested})"
    );
}
