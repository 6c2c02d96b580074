//! Wave propagation (problem 4): the stress front in a thin bar pushed at one end travels at
//! c = √(E/((1−ν²)ρ)) = 3091 m/s (plane strain, free sides). The pusher's speed ramps up over
//! 20 µs, so the front is about 6 cm long — three bar heights: long enough that the thin-bar
//! speed applies (a sharp front carries short waves, which the bar's lateral inertia slows), and
//! resolved by every mesh of the sequence. Measured between two stations a quarter and three
//! quarters along the bar, at the time the mean axial velocity of the nodes there first reaches
//! half the pusher's final speed. The sequence shows error against run time. Tolerance 2 %.

use super::elastic::row;
use super::{auto_dt, settings, setup, Row};
use std::time::Instant;

pub fn p_wave(quick: bool) -> Vec<Row> {
    let (e, nu, rho) = (20e9f64, 0.2f64, 2180.0f64);
    let c = (e / ((1.0 - nu * nu) * rho)).sqrt();
    let sizes: &[f64] = if quick {
        &[0.01, 0.005]
    } else {
        &[0.01, 0.005, 0.0025]
    };
    let len = 0.6;
    let mut rows = Vec::new();
    for &h in sizes {
        let t0 = Instant::now();
        let text = format!(
            "[materials.rock]\ndamping = 0.0\n[contact]\nfriction_angle = 0.0\nnormal_penalty = 200e9\n\
             [[body]]\nname = \"bar\"\npolygon = [[0.0, 0.0], [{len}, 0.0], [{len}, 0.02], [0.0, 0.02]]\nelement_size = {h}\n\
             [[body]]\nname = \"pusher\"\npolygon = [[-0.02, -0.01], [0.0, -0.01], [0.0, 0.03], [-0.02, 0.03]]\nmotion = {{ velocity = [0.0, 0.0] }}\nelement_size = 0.01\n"
        );
        let (_case, mut s) = setup(&text);
        let dt = auto_dt(&s, 0.2);
        let set = settings(dt, [0.0, 0.0]);
        let stations = [0.25 * len, 0.75 * len];
        let near: Vec<Vec<usize>> = stations
            .iter()
            .map(|&xs| {
                (0..s.model.x.len())
                    .filter(|&n| {
                        s.model.node_body[n] == 0 && (s.model.x[n][0] - xs).abs() < 0.6 * h
                    })
                    .collect()
            })
            .collect();
        let mut arrival = [f64::NAN; 2];
        let t_end = 1.5 * len / c;
        let (ramp, v0) = (20e-6, 0.1);
        let pusher = s.model.bodies[1].nodes.clone();
        while s.state.time < t_end && arrival[1].is_nan() {
            let vp = v0 * (s.state.time / ramp).min(1.0);
            for n in pusher.clone() {
                s.model.v[n as usize] = [vp, 0.0];
            }
            s.step(&set);
            for k in 0..2 {
                if arrival[k].is_nan() {
                    let mean = near[k].iter().map(|&n| s.model.v[n][0]).sum::<f64>()
                        / near[k].len() as f64;
                    if mean >= 0.05 {
                        arrival[k] = s.state.time;
                    }
                }
            }
        }
        let speed = (stations[1] - stations[0]) / (arrival[1] - arrival[0]);
        let mut r = row(
            "wave in a bar",
            &format!("front speed m/s, h = {h} m"),
            c,
            speed,
            2e-2,
        );
        r.seconds = t0.elapsed().as_secs_f64();
        rows.push(r);
    }
    rows
}
