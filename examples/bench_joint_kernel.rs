//! Micro-benchmark of the joint kernel alone (`fracture::joint_forces`): ns per call on an
//! intact, slightly opened joint. `cargo run --release --example bench_joint_kernel`
use fdem::fracture::{joint_forces, JointLaw, JointState};
use std::time::Instant;
fn main() {
    let law = JointLaw {
        ft: 5e6,
        cohesion: 20e6,
        mu_i: 0.577,
        gi: 10.0,
        gii: 50.0,
        penalty: 2e11,
    };
    let n = 10_000_000u64;
    let mut acc = 0.0;
    let t0 = Instant::now();
    for i in 0..n {
        let o = 1e-9 * (i % 7) as f64;
        let x = [[0.0, 0.0], [0.003, 0.0], [0.003, o], [0.0, o]];
        let mut st = JointState::default();
        let mut f = [[0.0; 2]; 4];
        let out = joint_forces(&x, &law, &mut st, &mut f);
        acc += f[0][1] + out.dissipated;
    }
    let dt = t0.elapsed().as_secs_f64();
    println!("{:.1} ns per joint call ({acc:e})", 1e9 * dt / n as f64);
}
