//! Selective mass scaling: the step it promises, the mass it adds, true weights, and undo.

use crate::case;
use crate::model::Model;
use crate::solver::{timestep, Solver, StepSettings};

/// A coarse block resting on a fixed floor with a finely meshed small block beside it: the
/// small block's triangles set the critical step.
const SCENE: &str = "[materials.rock]\ndensity = 2180.0\nyoung = 20e9\npoisson = 0.2\ndamping = 4078.0\n\
    [[body]]\nname = \"big\"\npolygon = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.05], [0.0, 0.05]]\nelement_size = 0.02\n\
    [[body]]\nname = \"small\"\npolygon = [[0.12, 0.0], [0.14, 0.0], [0.14, 0.01], [0.12, 0.01]]\nelement_size = 0.003\n\
    [[body]]\nname = \"floor\"\npolygon = [[-0.02, -0.02], [0.16, -0.02], [0.16, 0.0], [-0.02, 0.0]]\nmotion = \"fixed\"\nelement_size = 0.04\n";

fn solver() -> Solver {
    let case = case::from_text("t.toml", SCENE).unwrap();
    let scene = crate::scene::build(&case).unwrap();
    Solver::new(
        Model::from_scene(&case, &scene),
        crate::solver::build::contact_law(&case),
    )
}

fn limits(s: &Solver) -> Vec<f64> {
    let mut l: Vec<f64> = s
        .derived
        .active_tris
        .iter()
        .map(|&t| {
            let (e, c) = timestep::triangle_limits(s, t as usize);
            timestep::combined(e, c)
        })
        .collect();
    l.sort_by(f64::total_cmp);
    l
}

#[test]
fn the_step_is_set_by_the_quantile_and_only_the_triangles_below_get_heavier() {
    let mut s = solver();
    let true_mass = s.model.mass.clone();
    let before = limits(&s);
    let q = 0.3;
    let target = before[((before.len() - 1) as f64 * q) as usize];
    assert!(
        target > 1.5 * before[0],
        "the scene must have a spread of limits"
    );
    let sel = s.set_selective_mass(q).unwrap();
    // the critical step is now the quantile's, and no triangle is left below it
    let crit = timestep::critical(&s).min();
    assert!(
        (crit - target).abs() <= 1e-12 * target,
        "{crit:e} vs {target:e}"
    );
    let below = before.iter().filter(|&&d| d < target).count();
    assert_eq!(sel.triangles, below);
    assert!(limits(&s).iter().all(|&d| d >= target * (1.0 - 1e-12)));
    // only the small block's triangles (and all of them, its limits being the smallest) changed
    let small = s.model.bodies[1].tris.clone();
    for &t in &s.derived.active_tris {
        let f = s.state.tri_mass_factor[t as usize];
        assert!(f >= 1.0);
        if !small.contains(&t) {
            assert_eq!(f, 1.0, "triangle {t} of the big block");
        }
    }
    // the added mass, booked per triangle, is what the masses grew by
    let free: f64 = s
        .derived
        .free_nodes
        .iter()
        .map(|&n| true_mass[n as usize])
        .sum();
    let grown: f64 = s.model.mass.iter().sum::<f64>() - true_mass.iter().sum::<f64>();
    assert!((grown - sel.added_mass_fraction * free).abs() <= 1e-9 * grown);
    assert!(sel.added_mass_fraction > 0.0 && sel.max_factor > 1.0);
    // gravity's masses are the true ones; removing the scaling restores the masses exactly
    assert_eq!(s.state.weight_mass.as_deref(), Some(&true_mass[..]));
    s.set_inertia(1.0, 0.0);
    assert_eq!(s.model.mass, true_mass);
    assert!(s.state.weight_mass.is_none() && s.state.tri_mass_factor.is_empty());
    // on top of uniform scaling: κ = 16 lengthens every limit by 4 before the quantile is taken
    let sel16 = s.set_inertia(16.0, q).unwrap();
    assert_eq!(sel16.triangles, sel.triangles);
    let crit16 = timestep::critical(&s).min();
    assert!(crit16 > 3.9 * target, "{crit16:e} vs {target:e}");
    s.set_inertia(1.0, 0.0);
    assert_eq!(s.model.mass, true_mass);
}

#[test]
fn weights_stay_true_the_floor_carries_the_true_weight_at_rest() {
    // settle the blocks on the floor with heavy local damping, with and without selective
    // scaling: the floor's reaction is the true weight (the scaled run takes the longer step)
    let g = -9.81;
    let mut reactions = Vec::new();
    for q in [0.0, 0.4] {
        let mut s = solver();
        let weight = s.free_mass() * g;
        s.set_selective_mass(q);
        let dt = 0.2 * timestep::critical(&s).min();
        let set = StepSettings {
            dt,
            gravity: [0.0, g],
            track_energy: false,
            measure: false,
            local_damping: 0.7,
            modes: crate::solver::Modes::DEFAULT,
        };
        for _ in 0..20_000 {
            s.step(&set);
        }
        let floor = s.body_forces()[2][1];
        let heavier = s.model.mass.iter().sum::<f64>()
            / s.state
                .weight_mass
                .as_ref()
                .map_or(1.0, |w| w.iter().sum::<f64>());
        assert!(
            q == 0.0 || heavier > 1.004,
            "the scaling must add enough mass to tell: {heavier}"
        );
        reactions.push((floor, weight, dt));
    }
    for &(floor, weight, _) in &reactions {
        // the blocks press on the floor with their true weight (gravity on the scaled masses would
        // be 0.5 % off)
        assert!(
            (floor - weight).abs() <= 1e-5 * weight.abs(),
            "floor {floor:e} weight {weight:e}"
        );
    }
    assert!(reactions[1].2 > 1.5 * reactions[0].2, "{reactions:?}");
}

/// Uniform mass scaling with the viscosity × √κ is an exact time rescaling: κ = 16 stepped at
/// 4 Δt retraces, step for step, the true-mass motion at Δt (a damped free vibration of a
/// stretched block), and the critical step grows by exactly √κ. Without the viscosity factor the
/// damping ratio would drop 4× and the paths would part.
#[test]
fn mass_scaling_is_an_exact_time_rescaling() {
    let run = |kappa: f64| {
        let mut s = solver();
        let big = s.model.bodies[0].nodes.clone();
        for n in big {
            let x = &mut s.model.x[n as usize];
            *x = [0.05 + 1.002 * (x[0] - 0.05), 0.025 + 0.999 * (x[1] - 0.025)];
        }
        s.set_mass_scale(kappa);
        let crit = timestep::critical(&s).min();
        let set = StepSettings {
            dt: 0.2 * 2.5e-7 * kappa.sqrt(),
            gravity: [0.0, 0.0],
            track_energy: false,
            measure: false,
            local_damping: 0.0,
            modes: crate::solver::Modes::DEFAULT,
        };
        let mut path = Vec::new();
        for i in 0..3000 {
            s.step(&set);
            if i % 500 == 499 {
                path.push(s.model.x.clone());
            }
        }
        (path, crit)
    };
    let (true_path, crit1) = run(1.0);
    let (scaled_path, crit16) = run(16.0);
    assert!(((crit16 / crit1) - 4.0).abs() < 1e-12, "{crit16} / {crit1}");
    let mut moved = 0.0_f64;
    for (a, b) in true_path.iter().zip(&scaled_path) {
        for (p, q) in a.iter().zip(b) {
            assert!(
                (p[0] - q[0]).abs() < 1e-15 && (p[1] - q[1]).abs() < 1e-15,
                "{p:?} {q:?}"
            );
        }
        moved = moved.max((a[0][0] - true_path[0][0][0]).abs());
    }
    assert!(moved > 0.0, "the block must vibrate");
}
