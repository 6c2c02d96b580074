//! Bad input: exit code 2, a message naming the key (and line and column where the text has
//! one), nothing written, no panic, no backtrace.

use crate::util::*;
use std::process::Stdio;

/// Runs `fdem generate` on `text` with extra arguments and checks the contract for bad input.
fn rejects(text: &str, extra: &[&str], expect: &[&str]) {
    run_rejects(
        text,
        &[&["generate", "case.toml"][..], extra].concat(),
        expect,
    );
}

/// Runs `fdem ARGS…` on `text` and checks the contract for bad input (exit 2, the message,
/// nothing written, no panic, no backtrace).
fn run_rejects(text: &str, args: &[&str], expect: &[&str]) {
    let d = Dir::new();
    d.write("case.toml", text);
    let o = d.fdem(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "exit code for {expect:?}: {err}");
    for e in expect {
        assert!(err.contains(e), "message {err:?} lacks {e:?}");
    }
    assert!(
        !err.contains("panicked") && !err.contains("stack backtrace"),
        "{err}"
    );
    assert_eq!(
        d.files(),
        vec!["case.toml".to_string()],
        "something was written for {expect:?}"
    );
}

fn with(key_line: &str, replacement: &str) -> String {
    assert!(SMALL_SAMPLE.contains(key_line), "{key_line}");
    SMALL_SAMPLE.replacen(key_line, replacement, 1)
}

#[test]
fn syntax_error_has_line_and_column() {
    rejects(
        &with("porosity = 0.2", "porosity = = 0.2"),
        &[],
        &["case.toml:15:", "syntax"],
    );
}

#[test]
fn unknown_key_is_named() {
    rejects(
        &with("porosity = 0.2", "porosty = 0.2"),
        &[],
        &["case.toml:15:1", "porosty"],
    );
}

#[test]
fn unknown_section_is_named() {
    rejects(
        &format!("{SMALL_SAMPLE}\n[sovler]\nsafety = 0.1\n"),
        &[],
        &["sovler"],
    );
}

#[test]
fn wrong_type_is_named() {
    rejects(
        &with("porosity = 0.2", "porosity = \"high\""),
        &[],
        &["case.toml:15:12", "sample.porosity", "expected a number"],
    );
}

#[test]
fn porosity_out_of_range() {
    rejects(
        &with("porosity = 0.2", "porosity = 1.3"),
        &[],
        &["case.toml:15:12: sample.porosity = 1.3: porosity must be in [0, 1)"],
    );
}

#[test]
fn negative_young() {
    rejects(
        &with("young = 20e9", "young = -1.0"),
        &[],
        &["materials.rock.young = -1.0", "must be > 0"],
    );
}

#[test]
fn poisson_too_large() {
    rejects(
        &with("poisson = 0.2", "poisson = 0.5"),
        &[],
        &["materials.rock.poisson", "(-1, 0.5)"],
    );
}

#[test]
fn fractions_must_sum_to_one() {
    rejects(
        &with("fraction = 0.5 },\n]", "fraction = 0.4 },\n]"),
        &[],
        &["sample.grading", "sum to 0.9"],
    );
}

#[test]
fn reversed_class_bounds() {
    rejects(
        &with("d = [0.015, 0.025]", "d = [0.025, 0.015]"),
        &[],
        &["sample.grading[0].d", "d_min < d_max"],
    );
}

#[test]
fn unknown_material() {
    rejects(
        &with("material = \"rock\"", "material = \"granite\""),
        &[],
        &[
            "sample.material",
            "unknown material \"granite\"",
            "\"rock\"",
        ],
    );
}

#[test]
fn shrink_out_of_range() {
    rejects(
        &with("[mesh]", "shrink = 1.0\n[mesh]"),
        &[],
        &["sample.shrink", "(0, 1)"],
    );
}

#[test]
fn element_size_out_of_range() {
    rejects(
        &with("element_size = 0.3", "element_size = 0.0"),
        &[],
        &["mesh.element_size", "(0, 1]"],
    );
}

#[test]
fn bad_set_syntax() {
    rejects(
        SMALL_SAMPLE,
        &["--set", "sample.porosity"],
        &["--set sample.porosity", "KEY=VALUE"],
    );
}

#[test]
fn set_out_of_range_names_the_argument() {
    rejects(
        SMALL_SAMPLE,
        &["--set", "sample.porosity=1.5"],
        &["--set sample.porosity=1.5", "porosity must be in [0, 1)"],
    );
}

#[test]
fn set_unknown_key() {
    rejects(
        SMALL_SAMPLE,
        &["--set", "sample.porosty=0.3"],
        &["--set sample.porosty=0.3", "unknown field"],
    );
}

#[test]
fn set_unknown_stage_name() {
    rejects(
        SMALL_SAMPLE,
        &["--set", "stage.load.until_strain=0.01"],
        &["--set stage.load.until_strain=0.01"],
    );
}

/// A stage without a `name` is named after its kind, and `--set` reaches it by that name; a
/// stage that has a name is reached by its name only.
#[test]
fn set_reaches_an_unnamed_stage_by_its_kind() {
    let d = Dir::new();
    let text = format!(
        "{SMALL_SAMPLE}\n[[stage]]\nkind = \"settle\"\n[[stage]]\nkind = \"relax\"\nname = \"rest\"\n"
    );
    d.write("case.toml", &text);
    let o = d.fdem(&["check", "case.toml", "--set", "stage.settle.max_steps=1234"]);
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        out.contains("stage settle (settle)") && out.contains("at most 1234 steps"),
        "{out}"
    );
    let o = d.fdem(&["check", "case.toml", "--set", "stage.relax.max_steps=1234"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("no [[stage]] with name = \"relax\""));
}

/// An error inside a `--set` value (an array element, a field of an inline table) and one about
/// a stage addressed by its kind name the argument, not a place in the file (the parser's
/// spans of the value are offsets into the argument).
#[test]
fn errors_inside_a_set_value_name_the_argument() {
    let d = Dir::new();
    let text = format!("{SMALL_SAMPLE}\n[[stage]]\nkind = \"settle\"\n[[stage]]\nkind = \"dynamic\"\nmax_steps = 10\n");
    d.write("case.toml", &text);
    for (set, says) in [
        ("sample.sides=[5.5,6]", "expected an integer"),
        ("sample.box=[0.05,\"x\"]", "expected a number"),
        (
            "sample.grading=[{d=[0.006,0.012],fraction=1.1}]",
            "fraction must be in (0, 1]",
        ),
        ("stage.dynamic.duration=0", "must be > 0"),
        ("stage.dynamic.mass_scaling=2", "mass scaling"),
    ] {
        let o = d.fdem(&["check", "case.toml", "--set", set]);
        assert_eq!(o.status.code(), Some(2), "{set}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.starts_with(&format!("error: --set {set}: ")) && e.contains(says),
            "{set}: {e}"
        );
        assert!(!e.contains("case.toml:"), "{set}: {e}");
    }
    assert!(d.files() == ["case.toml"], "{:?}", d.files());
}

/// A block on a fixed floor, one short dynamic stage.
const BLOCK: &str = "[materials.rock]\n[[body]]\nname = \"block\"\npolygon = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]\nelement_size = 0.05\n\
    [[body]]\nname = \"floor\"\npolygon = [[-0.1, -0.05], [0.2, -0.05], [0.2, -0.01], [-0.1, -0.01]]\nmotion = \"fixed\"\nelement_size = 0.1\n\
    [[stage]]\nkind = \"dynamic\"\nduration = 1e-4\n";

/// Settings a contract-conforming case can hold that cannot run or would be silently
/// misused (found by testing against the contract, session 19).
#[test]
fn settings_that_cannot_run_or_would_be_ignored_are_refused() {
    let run = ["run", "case.toml", "--quiet"];
    let with_args = |extra: &[&'static str]| [&run[..], extra].concat();
    run_rejects(
        BLOCK,
        &with_args(&["--threads", "5000"]),
        &["--threads", "0..=1024"],
    );
    run_rejects(
        BLOCK,
        &with_args(&["--set", "run.threads=5000"]),
        &["run.threads", "at most 1024"],
    );
    run_rejects(
        BLOCK,
        &with_args(&["--replicas", "100000000"]),
        &["--replicas", "at most 10000"],
    );
    let long = format!("run.name={}", "x".repeat(300));
    let long: &'static str = Box::leak(long.into_boxed_str());
    run_rejects(
        BLOCK,
        &with_args(&["--set", long]),
        &["run.name", "at most 200 bytes"],
    );
    run_rejects(
        BLOCK,
        &with_args(&["--set", "run.name=.hidden"]),
        &["run.name", "dot"],
    );
    // a time step of 0 (a massless material) or 1e-26 s (a sliver) never advances
    run_rejects(
        BLOCK,
        &with_args(&["--set", "materials.rock.density=1e-150"]),
        &["cannot advance"],
    );
    let sliver = BLOCK.replace(
        "[[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]",
        "[[0.0, 0.0], [0.1, 0.0], [0.1, 1e-12]]",
    );
    run_rejects(&sliver, &run, &["critical time step", "sliver"]);
    // a prescribed body's initial velocity, and a stage without a name
    run_rejects(
        BLOCK,
        &with_args(&["--set", "body.floor.velocity=[1.0, 0.0]"]),
        &["body.floor.velocity", "prescribed"],
    );
    run_rejects(
        &BLOCK.replace("kind = \"dynamic\"", "kind = \"dynamic\"\nname = \"\""),
        &run,
        &["name", "must not be empty"],
    );
    // the platen of a compress stage held fixed: the strain would be the platen's schedule
    let block = format!("{}/configs/block_confined.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(block).unwrap();
    run_rejects(
        &text,
        &with_args(&["--set", "stage.load.motion={top=\"fixed\"}"]),
        &["stage.load.motion", "no motion override"],
    );
    // a body named like a particle of the sample
    let named_p0 = format!(
        "{SMALL_SAMPLE}\n[[body]]\nname = \"p0\"\npolygon = [[1.0, 1.0], [1.1, 1.0], [1.1, 1.1]]\n"
    );
    run_rejects(&named_p0, &run, &["body.p0.name", "particle"]);
}

/// A material no body uses is warned about (its settings would change nothing).
#[test]
fn an_unused_material_is_warned_about() {
    let d = Dir::new();
    d.write("case.toml", BLOCK);
    let o = d.fdem(&["check", "case.toml", "--set", "materials.rok.young=1e9"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let all = format!("{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
    assert!(
        all.contains("material 'rok' is used by no [sample] and no [[body]]"),
        "{all}"
    );
    let s = d.run_summary("case.toml", "out", &["materials.rok.young=1e9"]);
    assert!(s["warnings"].to_string().contains("material 'rok'"), "{s}");
    let s = d.run_summary("case.toml", "plain", &[]);
    assert!(!s["warnings"].to_string().contains("material"), "{s}");
}

#[test]
fn missing_file() {
    let d = Dir::new();
    let o = d.fdem(&["generate", "nothere.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("nothere.toml") && stderr(&o).contains("cannot read"),
        "{}",
        stderr(&o)
    );
    assert!(d.files().is_empty());
}

#[test]
fn self_intersecting_body() {
    let text = "[materials.rock]\n[[body]]\nname = \"bow\"\nmaterial = \"rock\"\npolygon = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]\n";
    rejects(
        text,
        &[],
        &["case.toml:5:11", "body.bow.polygon", "intersects itself"],
    );
}

#[test]
fn nothing_to_simulate() {
    rejects("[run]\nseed = 3\n", &[], &["no [sample] and no [[body]]"]);
}

#[test]
fn stage_with_unknown_kind_and_foreign_key() {
    rejects(
        &format!("{SMALL_SAMPLE}\n[[stage]]\nname = \"s\"\nkind = \"squash\"\n"),
        &[],
        &["stage.s.kind", "unknown stage kind"],
    );
    rejects(
        &format!(
            "{SMALL_SAMPLE}\n[[stage]]\nname = \"s\"\nkind = \"settle\"\nplaten_velocity = 0.1\n"
        ),
        &[],
        &["stage.s.platen_velocity", "not a key of a settle stage"],
    );
}

#[test]
fn bad_stage_settings() {
    rejects(&format!("{SMALL_SAMPLE}\n[[stage]]\nname = \"load\"\nkind = \"compress\"\nplaten_velocity = -0.1\n"), &[], &["stage.load.platen_velocity = -0.1", "must be > 0"]);
    rejects(
        &format!(
            "{SMALL_SAMPLE}\n[[stage]]\nname = \"load\"\nkind = \"compress\"\nuntil_strain = 1.0\n"
        ),
        &[],
        &["stage.load.until_strain", "(0, 1)"],
    );
    let no_walls = "[materials.rock]\n[[body]]\nname = \"b\"\npolygon = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]\n[[stage]]\nname = \"load\"\nkind = \"compress\"\n";
    rejects(
        no_walls,
        &[],
        &[
            "stage.load.kind",
            "needs bodies named bottom, left, right and top",
        ],
    );
}

#[test]
fn mass_scaling_settings_are_checked() {
    let stage = |kind: &str, line: &str| {
        let duration = if kind == "dynamic" {
            "duration = 0.001\n"
        } else {
            ""
        };
        format!("{SMALL_SAMPLE}\n[[stage]]\nname = \"s\"\nkind = \"{kind}\"\n{duration}{line}\n")
    };
    rejects(
        &stage("compress", "selective_mass_scaling = 0.7"),
        &[],
        &["stage.s.selective_mass_scaling", "[0, 0.5]"],
    );
    rejects(
        &stage("settle", "selective_mass_scaling = -0.1"),
        &[],
        &["stage.s.selective_mass_scaling", "[0, 0.5]"],
    );
    rejects(
        &stage("dynamic", "selective_mass_scaling = 0.05"),
        &[],
        &[
            "stage.s.selective_mass_scaling",
            "only settle, relax and compress",
        ],
    );
    rejects(
        &stage("compress", "mass_scaling = 0.5"),
        &[],
        &["stage.s.mass_scaling", ">= 1"],
    );
    rejects(
        &stage("dynamic", "mass_scaling = 4.0"),
        &[],
        &["stage.s.mass_scaling", "only settle, relax and compress"],
    );
    rejects(
        &stage("compress", "kinetic_damping = true"),
        &[],
        &["stage.s.kinetic_damping", "only settle and relax"],
    );
    rejects(
        &stage("relax", "kinetic_damping = 1"),
        &[],
        &["stage.s.kinetic_damping"],
    );
    rejects(
        &stage("compress", "safety = 1.5"),
        &[],
        &["stage.s.safety", "(0, 1]"],
    );
    rejects(
        &stage("compress", "safety = 0.4"),
        &["--set", "solver.time_step=1e-8"],
        &["stage.s.safety", "solver.time_step = \"auto\""],
    );
}

#[test]
fn unwritable_output_folder() {
    let d = Dir::new();
    d.write("blocker", "a file, not a folder");
    d.write(
        "case.toml",
        &with("output = \"out\"", "output = \"blocker/out\""),
    );
    let o = d.fdem(&["generate", "case.toml"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("run.output"), "{}", stderr(&o));
    assert_eq!(
        d.files(),
        vec!["blocker".to_string(), "case.toml".to_string()]
    );
}

#[test]
fn placement_failure_names_class_and_remedy() {
    rejects(
        &with("[mesh]", "shrink = 0.99\nmax_trials = 50\n[mesh]"),
        &[],
        &[
            "sample.shrink",
            "could not place particle",
            "class d = ",
            "smaller sample.shrink",
        ],
    );
}

#[test]
fn fracture_settings_must_be_positive() {
    rejects(
        &format!("{SMALL_SAMPLE}\n[fracture]\ntensile_strength = 0.0\n"),
        &[],
        &["fracture.tensile_strength", "must be > 0"],
    );
    rejects(
        &format!("{SMALL_SAMPLE}\n[fracture]\nfracture_energy_i = -5.0\n"),
        &[],
        &["fracture.fracture_energy_i", "must be > 0"],
    );
}

/// Runs `fdem check` on `text`; checks exit code 2, the expected parts of the message, and that
/// the refusal is immediate.
fn check_refuses(text: &str, expect: &[&str]) {
    let d = Dir::new();
    d.write("case.toml", text);
    let t0 = std::time::Instant::now();
    let o = d.fdem(&["check", "case.toml"]);
    let err = stderr(&o);
    assert!(
        t0.elapsed().as_secs_f64() < 10.0,
        "check took {:?}",
        t0.elapsed()
    );
    assert_eq!(o.status.code(), Some(2), "{err}");
    for e in expect {
        assert!(err.contains(e), "message {err:?} lacks {e:?}");
    }
    assert!(
        !err.contains("internal error") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn huge_box_is_refused_at_once() {
    // used to hang: drawing particles for a 1e299 m box never ended
    check_refuses(
        &with("box = [0.12, 0.12]", "box = [1e299, 0.12]"),
        &[
            "case.toml:14:7: sample.box = [1e299, 0.12]",
            "at most 1e6 m",
        ],
    );
    // within the length limit, but far too many particles
    check_refuses(
        &with("box = [0.12, 0.12]", "box = [1e4, 1e4]"),
        &["sample.box", "particles", "limit of 1e6"],
    );
}

#[test]
fn tiny_shrink_is_refused_with_a_message_about_the_input() {
    // used to end in an internal error from the model: the shrunken meshes were flattened by
    // rounding, and their inflated copies had triangles of zero area
    check_refuses(
        &with("[mesh]", "shrink = 2e-10\n[mesh]"),
        &["sample.shrink = 2e-10", "use a larger sample.shrink"],
    );
    // a shrink the same case can still take
    let d = Dir::new();
    d.write("case.toml", &with("[mesh]", "shrink = 1e-5\n[mesh]"));
    let o = d.fdem(&["check", "case.toml"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn too_many_triangles_or_trials_are_refused() {
    check_refuses(
        &with("element_size = 0.3", "element_size = 1e-4"),
        &["mesh.element_size", "triangles", "limit of 5e6"],
    );
    check_refuses(
        &with("[mesh]", "max_trials = 100000000000\n[mesh]"),
        &["sample.max_trials", "at most 10000000"],
    );
    check_refuses(
        "[materials.rock]\n[[body]]\nname = \"far\"\npolygon = [[0.0, 0.0], [1e7, 0.0], [1e7, 1.0]]\n",
        &["body.far.polygon", "at most 1e6 m"],
    );
}

/// The compress stage's modulus protocol keys: a window outside the test or reversed, an unknown
/// wall, and either key in a stage that is not a compress stage.
#[test]
fn modulus_protocol_keys_are_checked() {
    let stage = |extra: &str| {
        format!(
            "{SMALL_SAMPLE}\n[[stage]]\nname = \"load\"\nkind = \"compress\"\nuntil_strain = 0.02\n{extra}\n"
        )
    };
    let line = SMALL_SAMPLE.lines().count() + 6;
    rejects(
        &stage("modulus_window = [0.01, 0.03]"),
        &[],
        &[
            &format!("case.toml:{line}:"),
            "stage.load.modulus_window",
            "until_strain = 0.02",
        ],
    );
    rejects(
        &stage("modulus_window = [0.015, 0.01]"),
        &[],
        &["stage.load.modulus_window", "0 <= e1 < e2"],
    );
    rejects(
        &stage("modulus_window = \"linear\""),
        &[],
        &["stage.load.modulus_window", "\"auto\""],
    );
    rejects(
        &stage("modulus_window = [0.01, nan]"),
        &[],
        &["stage.load.modulus_window", "finite"],
    );
    rejects(
        &stage("modulus_from = \"side\""),
        &[],
        &["stage.load.modulus_from", "\"bottom\""],
    );
    rejects(
        &format!("{SMALL_SAMPLE}\n[[stage]]\nname = \"rest\"\nkind = \"relax\"\nmodulus_from = \"top\"\n"),
        &[],
        &["stage.rest.modulus_from", "compress stages"],
    );
}

/// Wall friction, the plane idealisation and the relax force criterion are range-checked.
#[test]
fn wall_friction_plane_and_force_ratio_are_checked() {
    rejects(
        &format!("{SMALL_SAMPLE}\n[contact]\nwall_friction_angle = 95.0\n"),
        &[],
        &["contact.wall_friction_angle = 95", "[0, 90)"],
    );
    rejects(
        &with("poisson = 0.2", "poisson = 0.2\nplane = \"axisymmetric\""),
        &[],
        &["materials.rock.plane", "\"stress\""],
    );
    rejects(
        &format!("{SMALL_SAMPLE}\n[[stage]]\nname = \"rest\"\nkind = \"relax\"\nuntil_force_ratio = 0.0\n"),
        &[],
        &["stage.rest.until_force_ratio", "until_force_ratio"],
    );
    rejects(
        &format!("{SMALL_SAMPLE}\n[[stage]]\nname = \"load\"\nkind = \"compress\"\nuntil_force_ratio = 0.01\n"),
        &[],
        &["stage.load.until_force_ratio", "relax stages"],
    );
}

/// `until_force_ratio` is a number in (0, 1) or `"none"`; `"none"` is accepted (`fdem check`
/// exits 0 and prints the relax stage).
#[test]
fn until_force_ratio_takes_a_number_or_none() {
    let relax = |v: &str| {
        format!("{SMALL_SAMPLE}\n[[stage]]\nname = \"rest\"\nkind = \"relax\"\nuntil_force_ratio = {v}\n")
    };
    rejects(
        &relax("\"sometimes\""),
        &[],
        &["stage.rest.until_force_ratio", "\"none\""],
    );
    rejects(
        &relax("1.5"),
        &[],
        &["stage.rest.until_force_ratio", "(0, 1)"],
    );
    let d = Dir::new();
    d.write("case.toml", &relax("\"none\""));
    let o = d.fdem(&["check", "case.toml"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// `seating_stress` is a positive stress, of relax stages only, and needs a top platen.
#[test]
fn seating_stress_is_checked() {
    rejects(
        &format!(
            "{SMALL_SAMPLE}\n[[stage]]\nname = \"rest\"\nkind = \"relax\"\nseating_stress = -1e5\n"
        ),
        &[],
        &["stage.rest.seating_stress = -1e5", "> 0"],
    );
    rejects(
        &format!("{SMALL_SAMPLE}\n[[stage]]\nname = \"rest\"\nkind = \"relax\"\nseating_stress = \"low\"\n"),
        &[],
        &["case.toml:", "seating_stress", "expected"],
    );
    rejects(
        &format!("{SMALL_SAMPLE}\n[[stage]]\nname = \"load\"\nkind = \"compress\"\nseating_stress = 1e5\n"),
        &[],
        &["stage.load.seating_stress", "relax stages"],
    );
    rejects(
        &format!("{SMALL_SAMPLE}\n[[stage]]\nname = \"shear\"\nkind = \"biaxial\"\nseating_stress = 1e5\n"),
        &[],
        &["stage.shear.seating_stress", "relax stages"],
    );
    rejects(
        &(with("porosity = 0.2", "porosity = 0.2\nwalls = false")
            + "\n[[body]]\nname = \"floor\"\npolygon = [[0.0, -0.1], [1.0, -0.1], [1.0, 0.0], [0.0, 0.0]]\nmotion = \"fixed\"\n\n[[stage]]\nname = \"rest\"\nkind = \"relax\"\nseating_stress = 1e5\n"),
        &[],
        &["stage.rest.seating_stress", "no body named \"top\""],
    );
}

/// The tangential spring model is one of the two documented names.
#[test]
fn tangential_model_is_checked() {
    rejects(
        &format!("{SMALL_SAMPLE}\n[contact]\ntangential_model = \"cundall\"\n"),
        &[],
        &["contact.tangential_model", "\"cundall\"", "\"y2d\""],
    );
}

/// A folder that another fdem run is writing (its lock file held locked, here by the test) is
/// refused with exit 2, naming the key and the remedy, and nothing is written there; once the
/// lock is released the same command runs.
#[test]
fn an_output_folder_another_run_is_writing_is_refused() {
    let d = Dir::new();
    d.write("case.toml", SMALL_SAMPLE);
    std::fs::create_dir(d.path().join("out")).unwrap();
    let held = std::fs::File::create(d.path().join("out/.fdem.lock")).unwrap();
    held.lock().unwrap();
    let o = d.fdem(&["generate", "case.toml"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for w in ["run.output", "another fdem run", "--output"] {
        assert!(err.contains(w), "message {err:?} lacks {w:?}");
    }
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(d.files(), ["case.toml", "out/.fdem.lock"]);
    drop(held);
    let o = d.fdem(&["generate", "case.toml"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// `fdem check case.toml` started in `d` with the given stdout and a piped stderr.
fn spawn_check(d: &Dir, stdout: Stdio) -> std::process::Child {
    std::process::Command::new(env!("CARGO_BIN_EXE_fdem"))
        .args(["check", "case.toml"])
        .current_dir(d.path())
        .env("RUST_BACKTRACE", "1")
        .stdout(stdout)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// `fdem check case.toml | head -1`: when the reader of stdout has gone, fdem stops quietly (the
/// status 141 of a process stopped by SIGPIPE, or 0 if it had written everything before the
/// reader left), never with an internal error.
#[test]
fn a_closed_stdout_pipe_stops_quietly() {
    let d = Dir::new();
    d.write("case.toml", SMALL_SAMPLE);
    let mut child = spawn_check(&d, Stdio::piped());
    drop(child.stdout.take()); // the reader leaves before fdem prints its first line
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert!(
        matches!(o.status.code(), Some(0) | Some(141)),
        "exit {:?}: {err}",
        o.status.code()
    );
    assert!(
        !err.contains("internal error") && !err.contains("panicked"),
        "{err}"
    );
}

/// `fdem … 2>&1 | head`: when the reader of stderr has gone, an error message that cannot be
/// written stops fdem quietly too (141, or the case's 2 if it was written first), never an abort.
#[test]
fn a_closed_stderr_pipe_stops_quietly() {
    let d = Dir::new();
    d.write(
        "case.toml",
        &SMALL_SAMPLE.replacen("porosity = 0.2", "porosity = 1.3", 1),
    );
    let mut child = spawn_check(&d, Stdio::null());
    drop(child.stderr.take()); // the reader leaves before fdem writes its error
    let status = child.wait().unwrap();
    assert!(
        matches!(status.code(), Some(2) | Some(141)),
        "status {status:?}"
    );
}
