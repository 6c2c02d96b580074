//! The typed `fracture` entry writes exactly the bytes of the untyped one it replaced.

use super::{diameter, passing, summary};
use crate::fracture::FailureMode;
use crate::solver::{build, Solver};
use serde_json::{json, Value};

/// Two jointed blocks (one cut across) on a fixed floor.
const CASE: &str = "[materials.rock]\ndensity = 2180.0\nyoung = 20e9\npoisson = 0.2\n\
    [[body]]\nname = \"a\"\npolygon = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.02], [0.0, 0.02]]\nelement_size = 0.01\n\
    [[body]]\nname = \"b\"\npolygon = [[0.2, 0.0], [0.24, 0.0], [0.24, 0.03], [0.2, 0.03]]\nelement_size = 0.01\n\
    [[body]]\nname = \"floor\"\npolygon = [[0.0, -0.03], [0.3, -0.03], [0.3, -0.01], [0.0, -0.01]]\nmotion = \"fixed\"\nelement_size = 0.02\n\
    [fracture]\n";

/// The `fracture` entry as it was built before it was typed (a `json!` value), the reference.
fn untyped(s: &Solver) -> Value {
    let m = &s.model;
    let fr = m.fracture.as_ref().unwrap();
    let (m1, m2, mx) = fr.broken_by_mode();
    let before: Vec<f64> = fr
        .breakable
        .iter()
        .flat_map(|&b| {
            let r = &m.bodies[b as usize].tris;
            let a: f64 = m.a0[r.start as usize..r.end as usize].iter().sum();
            [diameter(a), a]
        })
        .collect();
    let after: Vec<f64> = fr
        .fragment_areas(&m.tri_body, &m.a0)
        .into_iter()
        .flat_map(|a| [diameter(a), a])
        .collect();
    let dmax = before.chunks(2).map(|p| p[0]).fold(0.0, f64::max);
    let sieves: Vec<f64> = (0..16)
        .map(|k| dmax * 0.5f64.powf(k as f64 / 2.0))
        .rev()
        .collect();
    let (pb, pa) = (passing(&before, &sieves), passing(&after, &sieves));
    let above: f64 = pb.iter().map(|p| 100.0 - p).sum();
    let between: f64 = pa.iter().zip(&pb).map(|(a, b)| a - b).sum();
    json!({
        "joints": fr.len(),
        "broken_joints": fr.broken_count(),
        "broken_by_mode": { "I": m1, "II": m2, "mixed": mx },
        "breakable_bodies": fr.breakable.len(),
        "fragments": after.len() / 2,
        "gradation": {
            "d": sieves,
            "passing_before": pb,
            "passing_after": pa,
        },
        "relative_breakage": if above > 0.0 { between / above } else { 0.0 },
    })
}

/// As summary.json writes it: through a `Value`, pretty.
fn text(v: impl serde::Serialize) -> String {
    serde_json::to_string_pretty(&serde_json::to_value(v).unwrap()).unwrap()
}

#[test]
fn the_typed_fracture_entry_writes_the_bytes_of_the_untyped_one() {
    let case = crate::case::from_text("t.toml", CASE).unwrap();
    let scene = crate::scene::build(&case).unwrap();
    let mut s = build::for_scene(&case, &scene);
    // intact, then with every joint of a's first column of cells and some of b's broken
    assert_eq!(text(summary(&s).unwrap()), text(untyped(&s)));
    let a_tris = s.model.bodies[0].tris.clone();
    let fr = s.model.fracture.as_mut().unwrap();
    let modes = [FailureMode::I, FailureMode::II, FailureMode::Mixed];
    let mut k = 0;
    for j in 0..fr.len() {
        let [ta, tb] = fr.tris[j];
        let cut_a = a_tris.contains(&ta) && (ta % 5 == 0 || tb % 5 == 0);
        if cut_a || (!a_tris.contains(&ta) && j % 3 == 0) {
            fr.state[j].broken = true;
            fr.state[j].mode = Some(modes[k % 3]);
            k += 1;
        }
    }
    s.model.refresh_fracture();
    let typed = summary(&s).unwrap();
    assert!(typed.broken_joints > 0 && typed.fragments > typed.breakable_bodies);
    assert!(typed.relative_breakage > 0.0);
    assert_eq!(text(&typed), text(untyped(&s)));
    assert!(text(&typed).contains("\"II\""));
    // no fracture, no entry
    let plain = crate::case::from_text("t.toml", &CASE.replace("[fracture]\n", "")).unwrap();
    let scene = crate::scene::build(&plain).unwrap();
    assert!(summary(&build::for_scene(&plain, &scene)).is_none());
}
