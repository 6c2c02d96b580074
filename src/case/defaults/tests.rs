//! The key table of `docs/case-format.md` agrees with [`KEYS`]: the same keys, in the same
//! order, with the same unit, default and extension mark.

use super::*;

const DOC: &str = include_str!("../../../docs/case-format.md");

/// One row of the doc's key table: (key, extension, unit, default).
fn doc_rows() -> Vec<(String, bool, String, String)> {
    let start = DOC
        .find("| key | unit | default | meaning |")
        .expect("docs/case-format.md has a key table");
    DOC[start..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split(" | ").map(str::trim).collect();
            assert_eq!(cells.len(), 4, "a key table row has 4 cells: {l}");
            let (key, extension) = match cells[0].strip_suffix(" *(fdem)*") {
                Some(k) => (k, true),
                None => (cells[0], false),
            };
            let key = key
                .strip_prefix('`')
                .and_then(|k| k.strip_suffix('`'))
                .unwrap_or_else(|| panic!("the key cell is `key`: {l}"));
            (
                key.to_string(),
                extension,
                cells[1].to_string(),
                cells[2].to_string(),
            )
        })
        .collect()
}

#[test]
fn doc_key_table_agrees_with_the_defaults() {
    let rows = doc_rows();
    for k in KEYS {
        assert!(
            rows.iter().any(|r| r.0 == k.path),
            "{} is in KEYS but not in the key table of docs/case-format.md",
            k.path
        );
    }
    for r in &rows {
        let k = KEYS.iter().find(|k| k.path == r.0).unwrap_or_else(|| {
            panic!(
                "{} is in the key table of docs/case-format.md but not in KEYS",
                r.0
            )
        });
        assert_eq!(r.1, k.extension, "{}: the *(fdem)* mark", k.path);
        assert_eq!(r.2, k.unit, "{}: unit", k.path);
        assert_eq!(r.3, k.default.render(), "{}: default", k.path);
    }
    assert_eq!(rows.len(), KEYS.len(), "a key appears twice");
}

#[test]
fn every_raw_key_is_in_the_table() {
    // the serde mirror of the file names every key a user may write; each must be documented
    let sections: [(&str, &[&str]); 10] = [
        ("run", &["name", "seed", "output", "threads"]),
        (
            "materials.NAME",
            &["density", "young", "poisson", "damping", "plane"],
        ),
        (
            "contact",
            &[
                "friction_angle",
                "wall_friction_angle",
                "normal_penalty",
                "tangential_penalty",
                "tangential_model",
            ],
        ),
        (
            "sample",
            &[
                "material",
                "box",
                "porosity",
                "sides",
                "min_ellipticity",
                "angle_jitter",
                "shrink",
                "max_trials",
                "grading",
                "grading_curve",
                "d_min_cut",
                "wall_thickness",
                "walls",
                "container",
                "shear_gap",
            ],
        ),
        ("mesh", &["element_size", "min_angle"]),
        (
            "body",
            &[
                "name",
                "material",
                "polygon",
                "velocity",
                "motion",
                "element_size",
            ],
        ),
        (
            "fracture",
            &[
                "tensile_strength",
                "cohesion",
                "internal_friction_angle",
                "fracture_energy_i",
                "fracture_energy_ii",
                "joint_penalty",
            ],
        ),
        ("solver", &["time_step", "safety", "check_every"]),
        (
            "stage",
            &[
                "name",
                "kind",
                "gravity",
                "velocity_reset_every",
                "kinetic_damping",
                "max_steps",
                "until_max_overlap",
                "inflation_steps",
                "local_damping",
                "mass_scaling",
                "selective_mass_scaling",
                "safety",
                "friction",
                "until_kinetic_ratio",
                "until_force_ratio",
                "seating_stress",
                "platen_velocity",
                "until_strain",
                "confining_stress",
                "normal_stress",
                "shear_velocity",
                "until_displacement",
                "modulus_window",
                "modulus_from",
                "record_every",
                "duration",
                "motion",
            ],
        ),
        (
            "output",
            &[
                "frame_every",
                "fields",
                "body_history",
                "energy_every",
                "checkpoint_every",
            ],
        ),
    ];
    let mut n = 0;
    for (sec, keys) in sections {
        for k in keys {
            let path = format!("{sec}.{k}");
            assert!(KEYS.iter().any(|x| x.path == path), "{path} is not in KEYS");
            n += 1;
        }
    }
    assert_eq!(n, KEYS.len());
}

#[test]
fn defaults_reach_the_validated_case() {
    // a case that gives only what is required: every default shows in the result
    let text = "[materials.rock]\n[sample]\nbox = [0.3, 0.6]\nporosity = 0.2\ngrading = [{ d = [0.02, 0.04], fraction = 1.0 }]\n[[stage]]\nkind = \"settle\"\n[[stage]]\nkind = \"relax\"\n[[stage]]\nkind = \"compress\"\n";
    let c = crate::case::from_text("d.toml", text).unwrap();
    let m = &c.materials[0];
    assert_eq!(
        (m.density, m.young, m.poisson, m.damping),
        (DENSITY, YOUNG, POISSON, DAMPING)
    );
    assert_eq!(c.contact.normal_penalty, NORMAL_PENALTY);
    assert_eq!(c.contact.friction_angle, FRICTION_ANGLE.to_radians());
    let s = c.sample.as_ref().unwrap();
    assert_eq!(
        (s.shrink, s.max_trials, s.wall_thickness),
        (SHRINK, MAX_TRIALS, WALL_THICKNESS)
    );
    assert_eq!(s.sides, (SIDES[0] as u32, SIDES[1] as u32));
    assert_eq!(
        (c.mesh.element_size, c.mesh.min_angle),
        (ELEMENT_SIZE, MIN_ANGLE)
    );
    assert_eq!(
        (c.solver.safety, c.solver.check_every),
        (SAFETY, CHECK_EVERY)
    );
    assert_eq!(c.run.seed, SEED);
    for st in &c.stages {
        assert_eq!(st.local_damping, LOCAL_DAMPING.of(&st.kind));
        assert_eq!(st.friction, FRICTION.of(&st.kind));
        assert_eq!(st.kinetic_damping, KINETIC_DAMPING.of(&st.kind));
        assert_eq!(
            st.selective_mass_scaling,
            SELECTIVE_MASS_SCALING.of(&st.kind)
        );
        assert_eq!(st.record_every, RECORD_EVERY.of(&st.kind));
        assert_eq!(
            Some(st.max_steps),
            MAX_STEPS.of(&st.kind).or(Some(u64::MAX))
        );
        assert_eq!(st.gravity, GRAVITY);
    }
    assert_eq!(c.stages[0].inflation_steps, Some(INFLATION_STEPS));
    assert_eq!(c.output.frame_every, FRAME_EVERY);
    assert_eq!(c.output.energy_every, ENERGY_EVERY);
}

#[test]
fn numbers_render_as_the_table_writes_them() {
    assert_eq!(num(2180.0), "2180");
    assert_eq!(num(20e9), "2e10");
    assert_eq!(num(1e-4), "1e-4");
    assert_eq!(num(0.005), "0.005");
    assert_eq!(num(-9.81), "-9.81");
    assert_eq!(num(100_000.0), "100000");
    assert_eq!(num(5e6), "5e6");
}
