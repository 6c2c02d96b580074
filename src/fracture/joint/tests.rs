use super::*;

const H: f64 = 0.01;

fn law() -> JointLaw {
    JointLaw {
        ft: 5e6,
        cohesion: 8e6,
        mu_i: 0.6,
        gi: 50.0,
        gii: 150.0,
        penalty: 2e11,
    }
}

/// Face A on the x axis from (0,0) to (h,0); face B displaced uniformly by (s, o).
fn uniform(h: f64, o: f64, s: f64) -> [Vec2; 4] {
    [[0.0, 0.0], [h, 0.0], [h + s, o], [s, o]]
}

/// (σ, τ, outcome) from the forces of a uniformly displaced joint along the x axis.
fn traction(o: f64, s: f64, law: &JointLaw, st: &mut JointState) -> (f64, f64, JointOutcome) {
    let x = uniform(H, o, s);
    let mut f = [[0.0; 2]; 4];
    let out = joint_forces(&x, law, st, &mut f);
    // Uniform state: each node pair carries h/2 of the traction; -F on the face-B node.
    let t = [-f[2][0] / (0.5 * H), -f[2][1] / (0.5 * H)];
    let t3 = [-f[3][0] / (0.5 * H), -f[3][1] / (0.5 * H)];
    let scale = 1.0 + t[0].abs() + t[1].abs();
    assert!((t[0] - t3[0]).abs() <= 1e-9 * scale && (t[1] - t3[1]).abs() <= 1e-9 * scale);
    (t[1], t[0], out)
}

fn simpson(fun: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = fun(a) + fun(b);
    for i in 1..n {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * fun(a + i as f64 * h);
    }
    s * h / 3.0
}

fn delta_p(law: &JointLaw) -> f64 {
    2.0 * H * law.ft / law.penalty
}
fn delta_c(law: &JointLaw) -> f64 {
    (law.gi - 2.0 / 3.0 * law.ft * delta_p(law)) / (Z_INTEGRAL * law.ft)
}

#[test]
fn fracture_z_endpoints_monotone_and_integral() {
    assert!((softening_z(0.0) - 1.0).abs() < 1e-14);
    assert!(softening_z(1.0).abs() < 1e-15);
    let mut prev = softening_z(0.0);
    for i in 1..=10_000 {
        let z = softening_z(i as f64 / 10_000.0);
        assert!(z < prev, "z not decreasing at D = {}", i as f64 / 1e4);
        prev = z;
    }
    let num = simpson(softening_z, 0.0, 1.0, 20_000);
    println!(
        "∫₀¹ z: closed form {:.17e}, Simpson {num:.15}",
        softening_integral(1.0)
    );
    assert!((num - 0.3863).abs() < 1e-4);
    assert!((num - Z_INTEGRAL).abs() < 1e-12);
    assert!((softening_integral(1.0) - Z_INTEGRAL).abs() < 1e-15);
    for d in [0.1, 0.37, 0.7, 0.95] {
        let num = simpson(softening_z, 0.0, d, 20_000);
        assert!((softening_integral(d) - num).abs() < 1e-12, "Z({d})");
    }
}

#[test]
fn fracture_mode_one_peak_softening_energy_break() {
    let law = law();
    let (dp, dc) = (delta_p(&law), delta_c(&law));
    // Peak exactly at δ_p.
    let (s_peak, _, _) = traction(dp, 0.0, &law, &mut JointState::default());
    assert!((s_peak - law.ft).abs() < 1e-9 * law.ft);
    // Slow opening: 2 000 pre-peak increments, 40 000 post-peak increments to 1.02 (δ_p + δ_c).
    let mut ops: Vec<f64> = (0..=2000).map(|i| dp * i as f64 / 2000.0).collect();
    let end = 1.02 * (dp + dc);
    ops.extend((1..=40_000).map(|i| dp + (end - dp) * i as f64 / 40_000.0));
    let mut st = JointState::default();
    let (mut w, mut diss, mut prev_o, mut prev_s) = (0.0, 0.0, 0.0, 0.0);
    let (mut peak, mut o_at_peak, mut before_break) = (0.0, 0.0, f64::NAN);
    let mut broke_at = None;
    for &o in &ops {
        let (s, _, out) = traction(o, 0.0, &law, &mut st);
        w += 0.5 * (s + prev_s) * (o - prev_o);
        diss += out.dissipated;
        if s > peak {
            (peak, o_at_peak) = (s, o);
        }
        if out.newly_broken {
            assert!(broke_at.is_none());
            broke_at = Some(o);
            before_break = prev_s;
            assert_eq!(s, 0.0);
        }
        if st.broken {
            assert_eq!(s, 0.0);
        }
        (prev_o, prev_s) = (o, s);
    }
    let o_b = broke_at.expect("joint did not break");
    println!(
        "mode I: δ_p {dp:.4e} δ_c {dc:.4e} peak {peak:.6e} at {o_at_peak:.4e}; \
         ∫σdo {w:.6} J/m², Σdissipated/h {:.9} J/m² (G_I {}); broke at o = {o_b:.5e}",
        diss / H,
        law.gi
    );
    assert!((peak - law.ft).abs() < 1e-3 * law.ft && peak <= law.ft * (1.0 + 1e-12));
    assert!((o_at_peak - dp).abs() < 1e-3 * dp);
    assert!((o_b - (dp + dc)).abs() <= (end - dp) / 40_000.0 * 1.01);
    assert!(
        before_break < 1e-3 * law.ft,
        "traction before D = 1: {before_break}"
    );
    assert!((w - law.gi).abs() < 0.01 * law.gi);
    assert!((diss / H - law.gi).abs() < 0.01 * law.gi);
    assert!((diss / H - law.gi).abs() < 1e-9 * law.gi);
    assert!(st.broken && st.mode == Some(FailureMode::I));
    assert_eq!(st.damage, [1.0; 3]);
    // Broken forever: even closing gives no force.
    let (s, t, out) = traction(-dp, 0.0, &law, &mut st);
    assert_eq!(
        (s, t, out.dissipated, out.newly_broken),
        (0.0, 0.0, 0.0, false)
    );
}

fn shear_test(o: f64, law: &JointLaw) -> (f64, f64, f64, f64, JointState) {
    let sigma0 = if o < 0.0 { law.penalty / H * o } else { 0.0 };
    let fs = law.cohesion - law.mu_i * sigma0.min(0.0);
    let sp = 2.0 * H * fs / law.penalty;
    let sc = (law.gii - 2.0 / 3.0 * fs * sp) / (Z_INTEGRAL * fs);
    let mut ss: Vec<f64> = (0..=2000).map(|i| sp * i as f64 / 2000.0).collect();
    let end = 1.02 * (sp + sc);
    ss.extend((1..=40_000).map(|i| sp + (end - sp) * i as f64 / 40_000.0));
    let mut st = JointState::default();
    let (mut w, mut diss, mut prev_s, mut prev_t, mut peak) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &s in &ss {
        let (sig, tau, out) = traction(o, s, law, &mut st);
        if !st.broken {
            assert!((sig - sigma0).abs() <= 1e-9 * (1.0 + sigma0.abs()));
        }
        w += 0.5 * (tau + prev_t) * (s - prev_s);
        diss += out.dissipated;
        peak = f64::max(peak, tau);
        (prev_s, prev_t) = (s, tau);
    }
    // Peak exactly at s_p on a fresh joint.
    let (_, tau_p, _) = traction(o, sp, law, &mut JointState::default());
    assert!((tau_p - fs).abs() < 1e-9 * fs);
    println!(
        "mode II at σ = {sigma0:.3e}: f_s {fs:.4e} s_p {sp:.4e} s_c {sc:.4e} peak {peak:.6e}; \
         ∫τds {w:.6}, Σdissipated/h {:.9} (G_II {}), mode {:?}",
        diss / H,
        law.gii,
        st.mode
    );
    (fs, peak, w, diss / H, st)
}

#[test]
fn fracture_mode_two_peak_energy_break() {
    let law = law();
    let (fs, peak, w, diss, st) = shear_test(0.0, &law);
    assert_eq!(fs, law.cohesion);
    assert!((peak - fs).abs() < 1e-3 * fs);
    assert!((w - law.gii).abs() < 0.01 * law.gii);
    assert!((diss - law.gii).abs() < 1e-9 * law.gii);
    assert!(st.broken && st.mode == Some(FailureMode::II));
    // Shear is odd in the slip.
    let sp = 2.0 * H * fs / law.penalty;
    let (_, tp, _) = traction(0.0, 0.5 * sp, &law, &mut JointState::default());
    let (_, tm, _) = traction(0.0, -0.5 * sp, &law, &mut JointState::default());
    assert!(tp > 0.0 && (tp + tm).abs() < 1e-9 * tp);
    assert!((tp - 0.75 * fs).abs() < 1e-9 * fs);
}

#[test]
fn fracture_mode_two_under_compression_mohr_coulomb() {
    let law = law();
    let o = -(2e6 * H / law.penalty); // σ = −2 MPa
    let (fs, peak, w, diss, st) = shear_test(o, &law);
    let expect = law.cohesion + law.mu_i * 2e6;
    assert!((fs - expect).abs() < 1e-6 * expect);
    assert!((peak - expect).abs() < 1e-3 * expect);
    assert!((w - law.gii).abs() < 0.01 * law.gii);
    assert!((diss - law.gii).abs() < 1e-9 * law.gii);
    assert!(st.broken && st.mode == Some(FailureMode::II));
}

#[test]
fn fracture_compression_linear_penalty_no_damage() {
    let law = law();
    let dp = delta_p(&law);
    let mut st = JointState::default();
    for i in 0..=1000 {
        let o = -50.0 * dp * i as f64 / 1000.0;
        let (s, t, out) = traction(o, 0.0, &law, &mut st);
        let expect = law.penalty / H * o;
        assert!(
            (s - expect).abs() <= 1e-9 * expect.abs().max(1.0),
            "{s} vs {expect}"
        );
        assert_eq!(t, 0.0);
        assert_eq!(out.dissipated, 0.0);
        assert_eq!(out.max_damage, 0.0);
    }
    assert_eq!(st, JointState::default());
}

fn rotate(p: Vec2, c: Vec2, th: f64) -> Vec2 {
    let (sn, cs) = th.sin_cos();
    let d = sub(p, c);
    [c[0] + cs * d[0] - sn * d[1], c[1] + sn * d[0] + cs * d[1]]
}

fn forces(x: &[Vec2; 4], law: &JointLaw) -> [Vec2; 4] {
    let mut f = [[0.0; 2]; 4];
    joint_forces(x, law, &mut JointState::default(), &mut f);
    f
}

#[test]
fn fracture_forces_balance_and_directions() {
    let law = law();
    let dp = delta_p(&law);
    // Assorted (pre-peak, post-peak, compressive, tilted, non-uniform) configurations.
    let cases: [(f64, f64, f64, f64, f64); 6] = [
        (0.3, 0.1, 0.5, -0.2, 0.4),
        (0.9, -0.4, 3.0, 0.7, 1.1),
        (-2.0, 0.5, -1.0, 0.2, -0.7),
        (5.0, 2.0, 0.5, -3.0, 2.5),
        (-0.5, -0.8, 0.8, 0.3, 3.9),
        (30.0, 20.0, 25.0, 10.0, 0.0),
    ];
    for (o0, s0, o1, s1, th) in cases {
        let (t, n) = ([th.cos(), th.sin()], [-th.sin(), th.cos()]);
        let x0 = [0.1, -0.2];
        let x1 = [x0[0] + H * t[0], x0[1] + H * t[1]];
        let x3 = [
            x0[0] + dp * (o0 * n[0] + s0 * t[0]),
            x0[1] + dp * (o0 * n[1] + s0 * t[1]),
        ];
        let x2 = [
            x1[0] + dp * (o1 * n[0] + s1 * t[0]),
            x1[1] + dp * (o1 * n[1] + s1 * t[1]),
        ];
        let f = forces(&[x0, x1, x2, x3], &law);
        let scale: f64 = f.iter().map(|v| v[0].abs() + v[1].abs()).sum();
        assert!(scale > 0.0);
        #[allow(clippy::needless_range_loop)]
        for c in 0..2 {
            let sum = f[0][c] + f[1][c] + f[2][c] + f[3][c];
            assert!(
                sum.abs() <= 1e-12 * scale,
                "force sum {sum} (scale {scale})"
            );
            assert!((f[0][c] + f[3][c]).abs() <= 1e-12 * scale);
            assert!((f[1][c] + f[2][c]).abs() <= 1e-12 * scale);
        }
    }
    // Directions on the x-axis joint: opening pulls faces together, compression pushes apart,
    // slip of B along +ê is resisted.
    let f = forces(&uniform(H, 0.5 * dp, 0.0), &law);
    assert!(f[2][1] < 0.0 && f[3][1] < 0.0 && f[0][1] > 0.0 && f[1][1] > 0.0);
    let f = forces(&uniform(H, -0.5 * dp, 0.0), &law);
    assert!(f[2][1] > 0.0 && f[3][1] > 0.0 && f[0][1] < 0.0 && f[1][1] < 0.0);
    let f = forces(&uniform(H, 0.0, 0.5 * dp), &law);
    assert!(f[2][0] < 0.0 && f[3][0] < 0.0 && f[0][0] > 0.0 && f[1][0] > 0.0);
    // Simpson distribution: only end 1 opened by u → end forces p u/3 and p u/6.
    let u = 0.2 * dp;
    let x = [[0.0, 0.0], [H, 0.0], [H, u], [0.0, 0.0]];
    let f = forces(&x, &law);
    let sig = |o: f64| law.ft * (o / dp) * (2.0 - o / dp);
    let e0 = H / 3.0 * sig(0.5 * u);
    let e1 = H / 6.0 * sig(u) + H / 3.0 * sig(0.5 * u);
    // The tangent tilts by u/(2h); compare magnitudes along the joint normal.
    let fn3 = norm(f[3]);
    let fn2 = norm(f[2]);
    assert!(
        (fn3 - e0).abs() < 1e-6 * e0 && (fn2 - e1).abs() < 1e-6 * e1,
        "{fn3} {e0} {fn2} {e1}"
    );
}

#[test]
fn fracture_rigid_motion_objectivity() {
    let law = law();
    let dp = delta_p(&law);
    // Closed intact joint, tilted: any rigid translation + rotation gives exactly zero force.
    let closed = [[0.1, 0.2], [0.107, 0.2071], [0.107, 0.2071], [0.1, 0.2]];
    for th in [1e-4, 1e-2, 0.3, 2.0, -2.5] {
        let c = [0.05, -0.3];
        let mut x = closed;
        for p in x.iter_mut() {
            *p = rotate(*p, c, th);
            p[0] += 0.013;
            p[1] -= 0.4;
        }
        let f = forces(&x, &law);
        assert!(f.iter().all(|v| v[0] == 0.0 && v[1] == 0.0), "{f:?}");
    }
    // Loaded joint (opened + slipped, pre-peak, non-uniform): finite rigid rotation rotates
    // the forces exactly (objectivity)…
    let x: [Vec2; 4] = [
        [0.0, 0.0],
        [H, 0.0],
        [H + 0.3 * dp, 0.6 * dp],
        [0.2 * dp, 0.3 * dp],
    ];
    let f = forces(&x, &law);
    let fscale: f64 = f.iter().map(|v| norm(*v)).sum();
    let c = [0.5 * H, 0.0];
    for th in [0.3, 2.0] {
        let xr = x.map(|p| rotate(p, c, th));
        let fr = forces(&xr, &law);
        for k in 0..4 {
            let e = sub(fr[k], rotate(f[k], [0.0, 0.0], th));
            assert!(norm(e) < 1e-9 * fscale);
        }
    }
    // …and an infinitesimal rotation u = θ k × (x − c) changes them (beyond the rotation of
    // the frame) only to second order in θ.
    let err = |th: f64| {
        let xr = x.map(|p| [p[0] - th * (p[1] - c[1]), p[1] + th * (p[0] - c[0])]);
        let fr = forces(&xr, &law);
        (0..4)
            .map(|k| norm(sub(fr[k], rotate(f[k], [0.0, 0.0], th))))
            .sum::<f64>()
            / fscale
    };
    let (e1, e2) = (err(1e-3), err(5e-4));
    println!("linearised rotation: rel. force error {e1:.3e} (θ=1e-3), {e2:.3e} (θ=5e-4)");
    assert!(e1 < 1e-5 && (e1 / e2 - 4.0).abs() < 0.5, "{e1} {e2}");
}

#[test]
fn fracture_mixed_mode_breaks_and_energy_balance() {
    let law = law();
    let dp = delta_p(&law);
    let sp = 2.0 * H * law.cohesion / law.penalty;
    // Proportional opening + slip, both past their peaks; work from nodal forces.
    let x_at = |t: f64| uniform(H, t * 0.8 * dp, t * sp);
    run_path(&law, x_at, 400.0, "mixed", Some(FailureMode::Mixed));
    // Hinge-like opening (end 1 opens five times as fast as end 0): non-uniform damage.
    let x_at = |t: f64| [[0.0, 0.0], [H, 0.0], [H, t * dp], [0.0, 0.2 * t * dp]];
    run_path(&law, x_at, 600.0, "hinge", Some(FailureMode::I));
}

fn run_path(
    law: &JointLaw,
    x_at: impl Fn(f64) -> [Vec2; 4],
    t_end: f64,
    name: &str,
    mode: Option<FailureMode>,
) {
    let n = 200_000;
    let mut st = JointState::default();
    let (mut w, mut diss) = (0.0, 0.0);
    let mut x_prev = x_at(0.0);
    let mut f_prev = [[0.0; 2]; 4];
    for i in 1..=n {
        let x = x_at(t_end * i as f64 / n as f64);
        let mut f = [[0.0; 2]; 4];
        let out = joint_forces(&x, law, &mut st, &mut f);
        diss += out.dissipated;
        for k in 0..4 {
            for c in 0..2 {
                // Work done ON the joint = −∫ f_joint · dx.
                w -= 0.5 * (f[k][c] + f_prev[k][c]) * (x[k][c] - x_prev[k][c]);
            }
        }
        (x_prev, f_prev) = (x, f);
        if st.broken {
            break;
        }
    }
    println!(
        "{name}: work {:.6} J/m², Σdissipated/h {:.6} J/m², mode {:?}, damage {:?}",
        w / H,
        diss / H,
        st.mode,
        st.damage
    );
    assert!(st.broken && st.mode == mode);
    assert!((w - diss).abs() < 0.01 * w, "work {w} vs dissipated {diss}");
}

#[test]
fn fracture_small_energy_guard_and_degenerate_inputs() {
    let mut law = law();
    law.gi = 1e-3; // far below the pre-peak area (2/3) f_t δ_p
    let dp = delta_p(&law);
    let mut st = JointState::default();
    let (_, _, out) = traction(1.5 * dp, 0.0, &law, &mut st);
    // δ_c = δ_p: D = 0.5.
    assert!((out.max_damage - 0.5).abs() < 1e-12);
    let (s, _, out) = traction(2.0 * dp, 0.0, &law, &mut st);
    assert!(out.newly_broken && s == 0.0);
    // Degenerate joint: zero length, NaN positions — no force, no panic.
    let mut f = [[0.0; 2]; 4];
    let mut st = JointState::default();
    let out = joint_forces(&[[1.0, 1.0]; 4], &law, &mut st, &mut f);
    assert_eq!((out.dissipated, f), (0.0, [[0.0; 2]; 4]));
    let out = joint_forces(&[[f64::NAN, 0.0]; 4], &law, &mut st, &mut f);
    assert_eq!((out.dissipated, f), (0.0, [[0.0; 2]; 4]));
    // Zero cohesion in tension: no shear, no shear damage.
    law.cohesion = 0.0;
    law.gi = 50.0;
    let (_, t, out) = traction(0.0, 10.0 * dp, &law, &mut JointState::default());
    assert_eq!((t, out.max_damage), (0.0, 0.0));
}

#[test]
fn fracture_critical_dt() {
    let (m, p) = (2.0e-3, 2e11);
    let dt = joint_critical_dt(H, m, p);
    assert!((dt - 2.0 * (m / p).sqrt()).abs() < 1e-18);
    assert_eq!(joint_critical_dt(2.0 * H, m, p), dt);
    assert_eq!(joint_critical_dt(0.0, m, p), f64::INFINITY);
    assert_eq!(joint_critical_dt(H, 0.0, p), 0.0);
    // Check against the largest eigenvalue of the actual joint: uniform opening u of both
    // B nodes gives a node force p u / 2 each = relative stiffness p/2 per pair, i.e. the
    // 4-node eigenvalue p; ω² = p/m.
    let law = law();
    let u = 1e-3 * delta_p(&law);
    let f = forces(&uniform(H, u, 0.0), &law);
    let k_pair = -f[2][1] / u; // force per relative displacement on one pair
    let omega = (2.0 * k_pair / m).sqrt();
    assert!(
        (2.0 / omega - dt).abs() < 1e-3 * dt,
        "{} vs {dt}",
        2.0 / omega
    );
}
