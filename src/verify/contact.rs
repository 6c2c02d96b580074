//! Contact problems: block on an incline (problem 8), head-on collision (problem 9), penetration
//! under pressure (problem 10), and the tangential stiffness below the Coulomb cap (docs/theory.md §2.4).

use super::elastic::row;
use super::{auto_dt, settings, setup, Row};
use crate::solver::energy::EnergyRow;
use crate::solver::{Modes, Solver};
use std::time::Instant;

const G: f64 = 9.81;

fn centroid_x(s: &Solver, body: usize) -> f64 {
    let b = &s.model.bodies[body];
    let (mut mx, mut mt) = (0.0, 0.0);
    for n in b.nodes.clone() {
        mx += s.model.mass[n as usize] * s.model.x[n as usize][0];
        mt += s.model.mass[n as usize];
    }
    mx / mt
}

/// Least-squares acceleration of x(t) = x0 + v0 t + a t²/2.
fn fit_acceleration(samples: &[(f64, f64)]) -> f64 {
    // normal equations for [1, t, t²/2]
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut r = nalgebra::Vector3::<f64>::zeros();
    for &(t, x) in samples {
        let phi = nalgebra::Vector3::new(1.0, t, 0.5 * t * t);
        m += phi * phi.transpose();
        r += phi * x;
    }
    m.lu().solve(&r).map_or(f64::NAN, |c| c[2])
}

/// A 50 mm block on a fixed floor with gravity tilted by θ (the same as a slope at θ). Sliding:
/// a = g(sin θ − μ cos θ) (θ = 30°, μ = 0.3: 2.356 m/s²), tolerance 2 % (the block's normal
/// oscillation after landing and the tangential spring's elastic stage bias the fit slightly).
/// Sticking (θ = 30°, μ = 1): a/g = 0 within 1e-3. The energy balance (kinetic, strain, contact
/// and dissipated energy less the work) stays within 1 % of the work done by gravity.
///
/// Wall friction: with the particles' μ = 1 (they would stick) and `wall_friction_angle` giving
/// μ_w = 0.3 on the fixed floor, the block slides at g(sin θ − μ_w cos θ), tolerance 2 %.
pub fn incline(quick: bool) -> Vec<Row> {
    let duration = if quick { 0.1 } else { 0.2 };
    let mut rows = Vec::new();
    let cases = [
        (0.3f64, None, 0.4),
        (0.3, None, 0.2),
        (0.3, None, 0.1),
        (1.0, None, 0.2),
        (1.0, Some(0.3f64), 0.2),
    ];
    for (mu_particles, mu_wall, safety) in cases {
        if quick && (safety == 0.4 || safety == 0.1) {
            continue;
        }
        let mu = mu_wall.unwrap_or(mu_particles);
        let t0 = Instant::now();
        let theta = 30f64.to_radians();
        let wall = mu_wall.map_or(String::new(), |m| {
            format!("wall_friction_angle = {}\n", m.atan().to_degrees())
        });
        let text = format!(
            "[materials.rock]\ndamping = 20000.0\n[contact]\nfriction_angle = {}\n{wall}\
             [[body]]\nname = \"block\"\npolygon = [[0.0, 0.0], [0.05, 0.0], [0.05, 0.05], [0.0, 0.05]]\nelement_size = 0.025\n\
             [[body]]\nname = \"floor\"\npolygon = [[-0.1, -0.05], [0.4, -0.05], [0.4, 0.0], [-0.1, 0.0]]\nmotion = \"fixed\"\nelement_size = 0.05\n",
            mu_particles.atan().to_degrees()
        );
        let (_case, mut s) = setup(&text);
        let g = [G * theta.sin(), -G * theta.cos()];
        let dt = auto_dt(&s, safety);
        let set = settings(dt, g);
        let mut samples = Vec::new();
        let steps = (duration / dt) as usize;
        for i in 0..steps {
            s.step(&set);
            if i % 50 == 0 && s.state.time > 0.02 {
                samples.push((s.state.time, centroid_x(&s, 0)));
            }
        }
        let a = fit_acceleration(&samples);
        let secs = t0.elapsed().as_secs_f64();
        let expected = (G * (theta.sin() - mu * theta.cos())).max(0.0);
        let mut r = if expected > 0.0 {
            row(
                "block on incline",
                &match mu_wall {
                    None => format!("sliding a m/s2, mu {mu}, safety {safety}"),
                    Some(_) => format!("sliding a m/s2, wall mu {mu} (particles {mu_particles})"),
                },
                expected,
                a,
                2e-2,
            )
        } else {
            row(
                "block on incline",
                &format!("sticking a/g, mu {mu}"),
                0.0,
                a / G,
                1e-3,
            )
        };
        r.seconds = secs;
        rows.push(r);
        // the balance of the sliding runs; in the sticking run the work is tiny and the bookkeeping
        // of the tangential springs' energy (k_t varies with the contact length) dominates it
        if expected > 0.0 && mu_wall.is_none() {
            let e = EnergyRow::of(&s, Modes::DEFAULT);
            rows.push(row(
                "block on incline",
                &format!("energy balance / work, safety {safety}"),
                0.0,
                e.balance() / e.work.abs().max(1e-30),
                1e-2,
            ));
        }
    }
    rows
}

/// Two equal 0.1 m blocks meet head-on at ±1 m/s, undamped and frictionless. Momentum is exact
/// (|Σmv| / m v₀ below 1e-12) and total energy (kinetic + strain + contact) is conserved within
/// 1 % for any penalty (shown for p_n = E and 10 E).
pub fn collision(quick: bool) -> Vec<Row> {
    let mut rows = Vec::new();
    let penalties: &[f64] = if quick { &[20e9] } else { &[20e9, 200e9] };
    for &pn in penalties {
        let t0 = Instant::now();
        let text = format!(
            "[materials.rock]\ndamping = 0.0\n[contact]\nfriction_angle = 0.0\nnormal_penalty = {pn:e}\n\
             [[body]]\nname = \"a\"\npolygon = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]\nvelocity = [1.0, 0.0]\nelement_size = 0.025\n\
             [[body]]\nname = \"b\"\npolygon = [[0.1, 0.0], [0.2, 0.0], [0.2, 0.1], [0.1, 0.1]]\nvelocity = [-1.0, 0.0]\nelement_size = 0.025\n"
        );
        let (_case, mut s) = setup(&text);
        let e0 = EnergyRow::of(&s, Modes::DEFAULT);
        let mv0 = s.model.bodies[0].mass * 1.0;
        let dt = auto_dt(&s, 0.2);
        let mut set = settings(dt, [0.0, 0.0]);
        let mut worst: f64 = 0.0;
        let mut worst_p: f64 = 0.0;
        let steps = (3e-4 / dt) as usize;
        for i in 0..steps {
            set.measure = i % 10 == 0;
            s.step(&set);
            if let Some((_, e)) = s.last_energy.take() {
                worst = worst.max(
                    ((e.kinetic + e.strain + e.contact) - (e0.kinetic + e0.strain + e0.contact))
                        .abs()
                        / e0.kinetic,
                );
                let p: f64 = (0..s.model.x.len())
                    .map(|n| s.model.mass[n] * s.model.v[n][0])
                    .sum();
                worst_p = worst_p.max(p.abs() / mv0);
            }
        }
        let secs = t0.elapsed().as_secs_f64();
        let mut r = row(
            "head-on collision",
            &format!("energy error, p_n = {pn:.0e} Pa"),
            0.0,
            worst,
            1e-2,
        );
        r.seconds = secs;
        rows.push(r);
        rows.push(row(
            "head-on collision",
            &format!("momentum error, p_n = {pn:.0e} Pa"),
            0.0,
            worst_p,
            1e-12,
        ));
    }
    rows
}

/// A block (0.1 × 0.05 m, two triangles) pressed on a fixed floor (same size) by its own weight
/// with g set so that σ = ρgH = 1 MPa; velocities are reset to reach rest. For edge-parallel
/// overlap both orderings give σ = 3p_nδ(1/h_b + 1/h_f) (docs/theory.md §2.3, problem 10), so
/// δ = σ / (3p_n(1/H_b + 1/H_f)). Tolerance 1 % (finite strain and the corner regions).
pub fn penetration() -> Vec<Row> {
    let t0 = Instant::now();
    let (rho, hb, hf, pn, sigma) = (2180.0, 0.05, 0.05, 20e9, 1e6);
    let text = format!(
        "[materials.rock]\ndensity = {rho}\ndamping = 0.0\n[contact]\nfriction_angle = 0.0\nnormal_penalty = {pn:e}\n\
         [[body]]\nname = \"block\"\npolygon = [[0.0, 0.0], [0.1, 0.0], [0.1, {hb}], [0.0, {hb}]]\nelement_size = 1.0\n\
         [[body]]\nname = \"floor\"\npolygon = [[0.0, -{hf}], [0.1, -{hf}], [0.1, 0.0], [0.0, 0.0]]\nmotion = \"fixed\"\nelement_size = 1.0\n"
    );
    let (_case, mut s) = setup(&text);
    let g = sigma / (rho * hb);
    let dt = auto_dt(&s, 0.2);
    let set = settings(dt, [0.0, -g]);
    // kinetic damping: reset every 3 steps, a quarter of the contact period (~13 steps)
    for i in 0..20000 {
        s.step(&set);
        if i % 3 == 2 {
            s.reset_velocities();
        }
    }
    let bottom: Vec<usize> = s.model.bodies[0]
        .nodes
        .clone()
        .map(|n| n as usize)
        .filter(|&n| s.model.x_ref[n][1].abs() < 1e-12)
        .collect();
    let depth = -bottom.iter().map(|&n| s.model.x[n][1]).sum::<f64>() / bottom.len() as f64;
    let expected = sigma / (3.0 * pn * (1.0 / hb + 1.0 / hf));
    let mut r = row(
        "penetration",
        "depth under 1 MPa (m)",
        expected,
        depth,
        1e-2,
    );
    r.seconds = t0.elapsed().as_secs_f64();
    vec![r]
}

/// Mean x and y displacement of the block's bottom nodes (reference y = 0).
fn bottom_displacement(s: &Solver) -> [f64; 2] {
    let bottom: Vec<usize> = s.model.bodies[0]
        .nodes
        .clone()
        .map(|n| n as usize)
        .filter(|&n| s.model.x_ref[n][1].abs() < 1e-12)
        .collect();
    let n = bottom.len() as f64;
    let mean = |c: usize| {
        bottom
            .iter()
            .map(|&i| s.model.x[i][c] - s.model.x_ref[i][c])
            .sum::<f64>()
            / n
    };
    [mean(0), mean(1)]
}

/// Brings the model to rest under Cundall's local damping α = 0.7 (docs/theory.md §5.3). Not velocity
/// resets: the slip integrates the velocity that moved the nodes in the step before, so a reset
/// after a step drops that step's motion from the slip (docs/theory.md §2.4).
fn relax(s: &mut Solver, dt: f64, gravity: [f64; 2], steps: usize) {
    let mut set = settings(dt, gravity);
    set.local_damping = 0.7;
    for _ in 0..steps {
        s.step(&set);
    }
}

/// The tangential spring below the Coulomb cap (docs/theory.md §2.4). The block and floor of
/// [`penetration`] (0.1 × 0.05 m each, two triangles, σ = 1 MPa by the block's weight, μ =
/// tan 30°) are brought to rest; then a tangential body force F_t = 0.1 μF_n is added and the
/// block relaxed again. Both orderings carry a spring along the whole bottom edge L, so the
/// measured F_t / Δu of the bottom nodes must equal the closed form
/// `fdem`: K = 3p_tL(1/H_b + 1/H_f) (p_t = 10 GPa), `y2d`: K = 2p_tL² (p_t = 6e12 Pa/m², the same
/// K = 1.2e11 N/m per m). Tolerance 1e-4: the slip integrates exactly the velocities that move
/// the nodes, so it equals their mean displacement; what remains is the springs of the corner
/// edges that dip into the other body (ℓ ≈ δ = 4e-7 m, about 2e-6 of K each with fdem's law,
/// their μF_n ∝ p_nδ²/h about 1e-5 of F_t with y2d's), the edge rotation under the load and the
/// relaxation residual (measured: 3.6e-5 fdem, 2.9e-6 y2d). A missing ordering (factor 2), the
/// other model's law (factor 600) or a slip that lags the displacement all fail it.
pub fn tangential_stiffness() -> Vec<Row> {
    let (rho, hb, hf, len, pn, sigma) = (2180.0, 0.05, 0.05, 0.1, 20e9, 1e6);
    let phi = 30f64.to_radians();
    let models = [
        ("fdem", 10e9, 3.0 * 10e9 * len * (1.0 / hb + 1.0 / hf)),
        ("y2d", 6e12, 2.0 * 6e12 * len * len),
    ];
    let mut rows = Vec::new();
    for (model, pt, expected) in models {
        let t0 = Instant::now();
        let text = format!(
            "[materials.rock]\ndensity = {rho}\ndamping = 0.0\n[contact]\nfriction_angle = 30.0\n\
             normal_penalty = {pn:e}\ntangential_penalty = {pt:e}\ntangential_model = \"{model}\"\n\
             [[body]]\nname = \"block\"\npolygon = [[0.0, 0.0], [{len}, 0.0], [{len}, {hb}], [0.0, {hb}]]\nelement_size = 1.0\n\
             [[body]]\nname = \"floor\"\npolygon = [[0.0, -{hf}], [{len}, -{hf}], [{len}, 0.0], [0.0, 0.0]]\nmotion = \"fixed\"\nelement_size = 1.0\n"
        );
        let (_case, mut s) = setup(&text);
        let g = sigma / (rho * hb);
        let dt = auto_dt(&s, 0.2);
        relax(&mut s, dt, [0.0, -g], 20000);
        let u0 = bottom_displacement(&s)[0];
        // F_n = σL = m g; the tangential load is a tenth of the cap μF_n
        let mass = s.model.bodies[0].mass;
        let gx = 0.1 * phi.tan() * g;
        relax(&mut s, dt, [gx, -g], 20000);
        let du = bottom_displacement(&s)[0] - u0;
        let mut r = row(
            "tangential stiffness",
            &format!("F_t/u (N/m2), model {model}"),
            expected,
            mass * gx / du,
            1e-4,
        );
        r.seconds = t0.elapsed().as_secs_f64();
        rows.push(r);
    }
    rows
}

#[cfg(test)]
mod tests {
    #[test]
    fn tangential_stiffness_is_the_closed_form_of_both_models() {
        for r in super::tangential_stiffness() {
            assert!(r.pass(), "{r:?}");
        }
    }
}
