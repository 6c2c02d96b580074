//! The kernel skips the pairs the detection found separated: the run is bit for bit the one
//! that calls the kernel on every candidate pair.

use crate::case;
use crate::model::Model;
use crate::solver::{timestep, Solver, StepSettings};

/// Three polygons falling onto a fixed floor and onto each other, with friction: candidate
/// pairs of every kind (boxes apart, separated by more than the buffer, touching).
const SCENE: &str = "[materials.rock]\ndensity = 2180.0\nyoung = 20e9\npoisson = 0.2\ndamping = 4078.0\n\
    [contact]\nfriction_angle = 30.0\n\
    [[body]]\nname = \"a\"\npolygon = [[0.0, 0.0005], [0.012, 0.0005], [0.015, 0.006], [0.006, 0.011], [-0.002, 0.007]]\nelement_size = 0.003\n\
    [[body]]\nname = \"b\"\npolygon = [[0.014, 0.0004], [0.024, 0.0004], [0.026, 0.009], [0.016, 0.008]]\nelement_size = 0.003\n\
    [[body]]\nname = \"c\"\npolygon = [[0.004, 0.0135], [0.02, 0.0115], [0.017, 0.02], [0.009, 0.022]]\nelement_size = 0.003\n\
    [[body]]\nname = \"floor\"\npolygon = [[-0.01, -0.005], [0.04, -0.005], [0.04, 0.0], [-0.01, 0.0]]\nmotion = \"fixed\"\nelement_size = 0.004\n";

/// Runs the scene; with `all_near`, every detection is made before the step and all its pairs
/// are handed to the kernel. Returns the solver and the skipped and touching pair-steps.
fn run(all_near: bool) -> (Solver, usize, usize) {
    run_with(all_near, crate::solver::pairs::LANES)
}

/// [`run`], the plain kernel four pairs at a time or not (`lanes`).
fn run_with(all_near: bool, lanes: bool) -> (Solver, usize, usize) {
    let case = case::from_text("t.toml", SCENE).unwrap();
    let scene = crate::scene::build(&case).unwrap();
    let mut s = Solver::new(
        Model::from_scene(&case, &scene),
        crate::solver::build::contact_law(&case),
    );
    s.lanes = lanes;
    for (i, b) in s.model.bodies.clone().iter().enumerate() {
        let v = [[0.4, -1.5], [-0.4, -2.0], [0.2, -2.5], [0.0, 0.0]][i];
        for n in b.nodes.clone() {
            if !s.derived.kinematic[i] {
                s.model.v[n as usize] = v;
            }
        }
    }
    let set = StepSettings {
        dt: 0.5 * timestep::critical(&s).min(),
        gravity: [0.0, -9.81e3],
        track_energy: true,
        measure: true,
        local_damping: 0.0,
        modes: crate::solver::Modes::DEFAULT,
    };
    let (mut skipped, mut touching) = (0, 0);
    for _ in 0..3000 {
        if all_near && s.state.travel >= s.state.buffer {
            s.detect();
            for p in &mut s.state.pairs {
                p.near = true;
            }
        }
        s.step(&set);
        assert!(s.inverted.is_none());
        skipped += s.state.pairs.iter().filter(|p| !p.near).count();
        touching += s.pair_out.iter().filter(|r| r.touching).count();
    }
    (s, skipped, touching)
}

#[test]
fn skipping_separated_pairs_changes_no_bit() {
    let (a, skipped, touching) = run(false);
    let (b, none, touching_b) = run(true);
    assert_eq!(none, 0);
    // both paths ran many times: pairs in contact, and pairs the kernel skipped
    assert!(
        touching > 200 && skipped > 200,
        "{touching} touching and {skipped} skipped pair-steps"
    );
    assert_eq!(touching, touching_b);
    assert_eq!(a.state.detections, b.state.detections);
    assert_eq!(state_bits(&a), state_bits(&b));
    let energy = |s: &Solver| s.last_energy.map(|(_, e)| e.contact.to_bits());
    assert_eq!(energy(&a), energy(&b));
}

/// The plain kernel four pairs at a time (contact/batch.rs) and one pair at a time give the
/// same run, bit for bit: positions, velocities, energy ledger, slips, measured contact energy.
#[test]
fn four_pairs_at_a_time_change_no_bit() {
    let (a, _, touching) = run_with(false, true);
    let (b, _, touching_b) = run_with(false, false);
    assert!(touching > 200, "{touching} touching pair-steps");
    assert_eq!(touching, touching_b);
    assert_eq!(state_bits(&a), state_bits(&b));
    let energy = |s: &Solver| s.last_energy.map(|(_, e)| e.contact.to_bits());
    assert_eq!(energy(&a), energy(&b));
}

/// Every bit of the state a run ends in: positions, velocities, energy ledger, slips.
fn state_bits(s: &Solver) -> Vec<u64> {
    let m = &s.model;
    m.x.iter()
        .chain(&m.v)
        .flat_map(|p| [p[0].to_bits(), p[1].to_bits()])
        .chain([
            s.state.ledger.work.to_bits(),
            s.state.ledger.dissipated.to_bits(),
        ])
        .chain(s.state.pairs.iter().flat_map(|p| p.slip.map(f64::to_bits)))
        .collect()
}

/// Blocks that overlap by 10 µm as placed: a on the floor, b on a, d beside a and on the floor,
/// c alone in the air. [`Solver::body_contacts`] counts bodies, not triangle pairs.
#[test]
fn body_contacts_count_pairs_of_bodies_in_contact() {
    let o = 1e-5;
    let rect = |name: &str, x0: f64, y0: f64, x1: f64, y1: f64, motion: &str| {
        format!(
            "[[body]]\nname = \"{name}\"\npolygon = [[{x0}, {y0}], [{x1}, {y0}], [{x1}, {y1}], [{x0}, {y1}]]\n\
             element_size = 0.01\nmotion = \"{motion}\"\n"
        )
    };
    let text = format!(
        "[materials.rock]\ndensity = 2180.0\nyoung = 20e9\npoisson = 0.2\n{}{}{}{}{}",
        rect("floor", -0.1, -0.02, 0.2, 0.0, "fixed"),
        rect("a", 0.0, -o, 0.05, 0.05, "free"),
        rect("b", 0.0, 0.05 - o, 0.05, 0.1, "free"),
        rect("c", 0.1, 0.2, 0.15, 0.25, "free"),
        rect("d", 0.05 - o, -o, 0.09, 0.04, "free"),
    );
    let case = case::from_text("t.toml", &text).unwrap();
    let scene = crate::scene::build(&case).unwrap();
    let mut s = Solver::new(
        Model::from_scene(&case, &scene),
        crate::solver::build::contact_law(&case),
    );
    assert_eq!(s.body_contacts().free_bodies, 4);
    assert_eq!(
        s.body_contacts().free + s.body_contacts().walls,
        0,
        "no step yet"
    );
    let set = StepSettings {
        dt: 0.2 * timestep::critical(&s).min(),
        gravity: [0.0, 0.0],
        track_energy: false,
        measure: false,
        local_damping: 0.0,
        modes: crate::solver::Modes::DEFAULT,
    };
    s.step(&set);
    let touching = s.pair_out.iter().filter(|r| r.touching).count();
    let c = s.body_contacts();
    assert!(touching > 4, "{touching} touching triangle pairs");
    assert_eq!(
        (c.free, c.walls, c.free_bodies),
        (2, 2, 4),
        "a–b, a–d; a–floor, d–floor"
    );
    assert_eq!(c.coordination(), 1.0);
}
