//! The driver restores the solver's inertia on every exit path; the stage's modes are a value
//! handed to each step ([`crate::solver::StepSettings::modes`]), so none can stay behind.

use super::stage::{self, Context};
use crate::case;
use crate::error::Failure;
use crate::io::record::Records;
use crate::solver::build;
use std::sync::atomic::AtomicBool;

/// A block dropped on a floor, in a relax stage with mass scaling and a dynamic stage.
const CASE: &str = "[materials.rock]\ndensity = 2180.0\nyoung = 20e9\npoisson = 0.2\n\
    [[body]]\nname = \"block\"\npolygon = [[0.0, 0.001], [0.05, 0.001], [0.05, 0.03], [0.0, 0.03]]\nelement_size = 0.02\n\
    [[body]]\nname = \"floor\"\npolygon = [[-0.02, -0.02], [0.07, -0.02], [0.07, 0.0], [-0.02, 0.0]]\nmotion = \"fixed\"\nelement_size = 0.04\n\
    [[stage]]\nname = \"rest\"\nkind = \"relax\"\nmass_scaling = 4.0\nfriction = false\nmax_steps = 1000\n";

fn context<'a>(case: &'a case::Case, flag: &'a AtomicBool, dir: &std::path::Path) -> Context<'a> {
    Context {
        case,
        records: Records::new(dir, "t", &[]),
        history: Vec::new(),
        interrupted: flag,
        domain: super::checks::Domain {
            lo: [-1.0, -1.0],
            hi: [1.0, 1.0],
        },
        next_frame: None,
        global_step: 0,
        progress: super::progress::Progress::new(true),
        interrupt_at: Some(5),
        previous_ended_by: None,
    }
}

#[test]
fn an_interrupted_stage_restores_modes_and_inertia() {
    let case = case::from_text("t.toml", CASE).unwrap();
    let scene = crate::scene::build(&case).unwrap();
    let mut s = build::for_scene(&case, &scene);
    let true_mass = s.model.mass.clone();
    let dir = tempfile::tempdir().unwrap();
    let flag = AtomicBool::new(false);
    let mut ctx = context(&case, &flag, dir.path());
    let st = stage::begin_stage(&mut s, &case.stages[0], &mut ctx).unwrap();
    assert_eq!(s.state.mass_scale, 4.0, "the stage's inertia is in force");
    let r = stage::continue_stage(&mut s, &case.stages[0], &mut ctx, st, &mut ());
    assert!(matches!(r, Err(Failure::Interrupted)));
    assert_eq!(ctx.global_step, 5);
    assert_eq!(s.state.mass_scale, 1.0);
    assert_eq!(s.model.mass, true_mass);
    assert_eq!(s.state.step_count, 5);
}

#[test]
fn a_failing_stage_restores_modes_and_inertia() {
    // a settle stage (its modes are the furthest from the defaults: surface potential on,
    // joints hold) whose first check fails: the domain the nodes must stay in is made too small
    // with selective mass scaling on top of the uniform one
    let text = CASE
        .replace("kind = \"relax\"", "kind = \"settle\"")
        .replace(
            "mass_scaling = 4.0\n",
            "mass_scaling = 4.0\nselective_mass_scaling = 0.5\n",
        )
        + "[solver]\ncheck_every = 1\n";
    let case = case::from_text("t.toml", &text).unwrap();
    let scene = crate::scene::build(&case).unwrap();
    let mut s = build::for_scene(&case, &scene);
    let dir = tempfile::tempdir().unwrap();
    let flag = AtomicBool::new(false);
    let mut ctx = context(&case, &flag, dir.path());
    ctx.interrupt_at = None;
    ctx.domain = super::checks::Domain {
        lo: [0.0, 0.0],
        hi: [1e-6, 1e-6],
    };
    let true_mass = s.model.mass.clone();
    let st = stage::begin_stage(&mut s, &case.stages[0], &mut ctx).unwrap();
    assert!(
        s.state.weight_mass.is_some(),
        "selective scaling is in force"
    );
    let r = stage::continue_stage(&mut s, &case.stages[0], &mut ctx, st, &mut ());
    match r {
        Err(Failure::Run(e)) => assert!(e.to_string().contains("left the domain"), "{e}"),
        other => panic!("expected the domain check to fail, got {:?}", other.err()),
    }
    assert_eq!(ctx.global_step, 1);
    assert_eq!(s.state.mass_scale, 1.0);
    assert!(s.state.weight_mass.is_none() && s.state.tri_mass_factor.is_empty());
    assert_eq!(s.model.mass, true_mass);
}
