//! Element-level and quasi-static elastic problems: patch test, rigid rotation, uniaxial stress,
//! confined block (docs/theory.md §6 problems 1–3 and 12).

use super::{auto_dt, settings, setup, timed, Row};
use crate::fem::{element, Lame};
use crate::geom::Vec2;
use crate::mesh::mesh_polygon;
use crate::solver::{energy, Modes, Solver};

const E: f64 = 20e9;
const NU: f64 = 0.2;

fn lame() -> Lame {
    Lame::plane_strain(E, NU)
}

fn square_mesh() -> crate::mesh::TriMesh {
    mesh_polygon(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], 0.3, 25.0)
        .expect("square meshes")
}

/// Patch test (problem 1): nodes moved by u = ε₀x on an irregular mesh. Every element's stress
/// must equal the finite-strain closed form for F = diag(1+ε₀, 1) to round-off (tolerance 1e-10),
/// and agree with Hooke's law (λ+2μ)ε₀, λε₀ to O(ε₀) (tolerance 1e-3 for ε₀ = 1e-4); the
/// assembled force on interior nodes must vanish (relative 1e-9).
pub fn patch_test() -> Vec<Row> {
    timed(|| {
        let eps = 1e-4;
        let l = lame();
        let m = square_mesh();
        let j = 1.0 + eps;
        let sxx_exact =
            l.mu / j * ((1.0 + eps) * (1.0 + eps) - 1.0) + 0.5 * l.lambda * (j - 1.0 / j);
        let syy_exact = 0.5 * l.lambda * (j - 1.0 / j);
        let (mut worst_xx, mut worst_yy) = (sxx_exact, syy_exact);
        let mut f = vec![[0.0f64; 2]; m.nodes.len()];
        let mut fscale: f64 = 0.0;
        for t in &m.tris {
            let x0: [Vec2; 3] = [
                m.nodes[t[0] as usize],
                m.nodes[t[1] as usize],
                m.nodes[t[2] as usize],
            ];
            let (inv, _) = element::reference(&x0).unwrap();
            let x = x0.map(|p| [p[0] * (1.0 + eps), p[1]]);
            let (s, _) = element::stress(&x, &[[0.0; 2]; 3], &inv, l, 0.0).unwrap();
            if (s[0] - sxx_exact).abs() > (worst_xx - sxx_exact).abs() {
                worst_xx = s[0];
            }
            if (s[1] - syy_exact).abs() > (worst_yy - syy_exact).abs() {
                worst_yy = s[1];
            }
            let g = element::nodal_forces(&x, &s);
            for k in 0..3 {
                f[t[k] as usize][0] += g[k][0];
                f[t[k] as usize][1] += g[k][1];
                fscale = fscale.max(g[k][0].abs().max(g[k][1].abs()));
            }
        }
        let on_boundary =
            |p: Vec2| p[0] < 1e-12 || p[1] < 1e-12 || p[0] > 1.0 - 1e-12 || p[1] > 1.0 - 1e-12;
        let interior = (0..m.nodes.len())
            .filter(|&n| !on_boundary(m.nodes[n]))
            .map(|n| f[n][0].abs().max(f[n][1].abs()))
            .fold(0.0, f64::max);
        vec![
            row(
                "patch test",
                "sigma_xx vs finite-strain exact",
                sxx_exact,
                worst_xx,
                1e-10,
            ),
            row(
                "patch test",
                "sigma_yy vs finite-strain exact",
                syy_exact,
                worst_yy,
                1e-10,
            ),
            row(
                "patch test",
                "sigma_xx vs (lambda+2mu)eps0",
                (l.lambda + 2.0 * l.mu) * eps,
                worst_xx,
                1e-3,
            ),
            row(
                "patch test",
                "sigma_yy vs lambda eps0",
                l.lambda * eps,
                worst_yy,
                1e-3,
            ),
            row(
                "patch test",
                "interior node force / element force",
                0.0,
                interior / fscale,
                1e-9,
            ),
        ]
    })
}

pub(crate) fn row(
    problem: &str,
    quantity: &str,
    expected: f64,
    computed: f64,
    tolerance: f64,
) -> Row {
    Row {
        problem: problem.into(),
        quantity: quantity.into(),
        expected,
        computed,
        tolerance,
        seconds: 0.0,
    }
}

/// Rigid rotation (problem 2): a stress-free mesh rotated by 90° and 37° has zero stress to
/// round-off (|σ|/E below 1e-12); a free block spinning without damping keeps its kinetic energy
/// (relative drift below 1e-3 over the run; the centrifugal stretch stores ~1e-5 of it).
pub fn rigid_rotation(quick: bool) -> Vec<Row> {
    let mut rows = timed(|| {
        let m = square_mesh();
        let mut worst: f64 = 0.0;
        for deg in [90.0f64, 37.0] {
            let (s, c) = deg.to_radians().sin_cos();
            for t in &m.tris {
                let x0: [Vec2; 3] = [
                    m.nodes[t[0] as usize],
                    m.nodes[t[1] as usize],
                    m.nodes[t[2] as usize],
                ];
                let (inv, _) = element::reference(&x0).unwrap();
                let x = x0.map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1]]);
                let (sig, _) = element::stress(&x, &[[0.0; 2]; 3], &inv, lame(), 0.0).unwrap();
                worst = worst.max(sig.iter().map(|v| v.abs()).fold(0.0, f64::max) / E);
            }
        }
        vec![row(
            "rigid rotation",
            "max |stress| / E at 90 and 37 deg",
            0.0,
            worst,
            1e-12,
        )]
    });
    rows.extend(timed(|| {
        let (_c, mut s) = setup(
            "[materials.rock]\ndamping = 0.0\n[[body]]\nname = \"b\"\npolygon = [[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]]\nelement_size = 0.025\n",
        );
        let omega = 50.0;
        for n in 0..s.model.x.len() {
            let p = s.model.x[n];
            s.model.v[n] = [-omega * p[1], omega * p[0]];
        }
        let ke0 = energy::kinetic(&s);
        let dt = auto_dt(&s, 0.2);
        let turns = if quick { 0.25 } else { 1.0 };
        let steps = (turns * 2.0 * std::f64::consts::PI / omega / dt) as usize;
        let set = settings(dt, [0.0, 0.0]);
        let mut drift: f64 = 0.0;
        for _ in 0..steps {
            s.step(&set);
            drift = drift.max((energy::kinetic(&s) + energy::strain(&s, Modes::DEFAULT) - ke0).abs() / ke0);
        }
        vec![row("rigid rotation", &format!("spinning block: energy drift ({turns} turn)"), 0.0, drift, 1e-3)]
    }));
    rows
}

/// Mean y (axis 1) or x (axis 0) of the nodes of `body` whose initial coordinate on `axis` is
/// within `tol` of `at`.
fn face_mean(s: &Solver, body: usize, axis: usize, at: f64, tol: f64) -> f64 {
    let b = &s.model.bodies[body];
    let (mut sum, mut n) = (0.0, 0);
    for i in b.nodes.clone() {
        let i = i as usize;
        if (s.model.x_ref[i][axis] - at).abs() < tol {
            sum += s.model.x[i][axis];
            n += 1;
        }
    }
    sum / n as f64
}

/// A quasi-static compression of a 0.1 m block by a frictionless platen; returns
/// (Δσ_yy/Δε_yy, −Δε_xx/Δε_yy, Δσ_xx/Δσ_yy) between half and full load, strains measured on the
/// block's own faces (so the contact layers' compliance does not enter).
fn compress_block(confined: bool, quick: bool, plane_stress: bool) -> (f64, f64, f64) {
    let side = if confined {
        "[[body]]\nname = \"left\"\npolygon = [[-0.02, 0.0], [0.0, 0.0], [0.0, 0.1], [-0.02, 0.1]]\nmotion = \"fixed\"\nelement_size = 0.02\n\
         [[body]]\nname = \"right\"\npolygon = [[0.1, 0.0], [0.12, 0.0], [0.12, 0.1], [0.1, 0.1]]\nmotion = \"fixed\"\nelement_size = 0.02\n"
    } else {
        ""
    };
    let h = if quick { 0.025 } else { 0.0125 };
    let plane = if plane_stress {
        "plane = \"stress\"\n"
    } else {
        ""
    };
    let text = format!(
        "[materials.rock]\ndamping = 80000.0\n{plane}[contact]\nfriction_angle = 0.0\nnormal_penalty = 200e9\n\
         [[body]]\nname = \"block\"\npolygon = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]\nelement_size = {h}\n\
         [[body]]\nname = \"bottom\"\npolygon = [[-0.02, -0.02], [0.12, -0.02], [0.12, 0.0], [-0.02, 0.0]]\nmotion = \"fixed\"\nelement_size = 0.02\n\
         [[body]]\nname = \"top\"\npolygon = [[-0.02, 0.1], [0.12, 0.1], [0.12, 0.12], [-0.02, 0.12]]\nmotion = \"fixed\"\nelement_size = 0.02\n{side}"
    );
    let (_case, mut s) = setup(&text);
    let top = s.model.body_index("top").unwrap();
    let (left, right) = (s.model.body_index("left"), s.model.body_index("right"));
    let strain_target = 2e-4;
    let duration = 4e-3; // about 130 wave transits of the block
    let v = strain_target * 0.1 / duration;
    let mut motion = s.state.motion.clone();
    motion[top] = crate::case::Motion::Velocity([0.0, -v]);
    s.set_motion(motion);
    let dt = auto_dt(&s, 0.2);
    let steps = (duration / dt) as usize;
    let set = settings(dt, [0.0, 0.0]);
    let measure = |s: &Solver| {
        let ey = (face_mean(s, 0, 1, 0.1, 1e-9) - face_mean(s, 0, 1, 0.0, 1e-9)) / 0.1 - 1.0;
        let ex = (face_mean(s, 0, 0, 0.1, 1e-9) - face_mean(s, 0, 0, 0.0, 1e-9)) / 0.1 - 1.0;
        let f = s.body_forces();
        let sy = f[top][1] / 0.1;
        let sx = match (left, right) {
            (Some(l), Some(r)) => 0.5 * (f[r][0] - f[l][0]) / 0.1,
            _ => 0.0,
        };
        (ey, ex, sy, sx)
    };
    let mut half = None;
    for i in 0..steps {
        s.step(&set);
        if i == steps / 2 {
            half = Some(measure(&s));
        }
    }
    let (ey1, ex1, sy1, sx1) = half.unwrap();
    let (ey2, ex2, sy2, sx2) = measure(&s);
    // compression: ey < 0, sy > 0 (force of the block on the top platen is upward)
    let modulus = (sy2 - sy1) / -(ey2 - ey1);
    let poisson = -(ex2 - ex1) / (ey2 - ey1);
    let k0 = (sx2 - sx1) / (sy2 - sy1);
    (modulus, poisson, k0)
}

/// Uniaxial stress (problem 3): plane strain gives E/(1−ν²) = 20.83 GPa and ν/(1−ν) = 0.25.
/// Tolerance 1 %: the residual dynamics of the slow (130 transits) loading and the viscous stress
/// ηε̇ (~0.1 %) are the error sources.
pub fn uniaxial_stress(quick: bool) -> Vec<Row> {
    timed(|| {
        let (m, nu, _) = compress_block(false, quick, false);
        vec![
            row(
                "uniaxial stress",
                "apparent E (plane strain) Pa",
                E / (1.0 - NU * NU),
                m,
                1e-2,
            ),
            row(
                "uniaxial stress",
                "apparent nu (plane strain)",
                NU / (1.0 - NU),
                nu,
                1e-2,
            ),
        ]
    })
}

/// Confined block (problem 12): a solid block in a frictionless rigid box gives the constrained
/// modulus λ+2μ = 22.22 GPa and K0 = ν/(1−ν) = 0.25. Tolerance 1 %, as for uniaxial stress.
pub fn confined_block(quick: bool) -> Vec<Row> {
    timed(|| {
        let (m, _, k0) = compress_block(true, quick, false);
        let l = lame();
        vec![
            row(
                "confined block",
                "constrained modulus Pa",
                l.lambda + 2.0 * l.mu,
                m,
                1e-2,
            ),
            row(
                "confined block",
                "K0 = lateral/vertical stress",
                NU / (1.0 - NU),
                k0,
                1e-2,
            ),
        ]
    })
}

/// Plane stress (`materials.NAME.plane = "stress"`, λ* = Eν/(1−ν²)): uniaxial stress gives E and
/// ν themselves, a confined block M = E/(1−ν²) = 20.83 GPa and K0 = ν = 0.2. Tolerance 1 %, as
/// for plane strain.
pub fn plane_stress(quick: bool) -> Vec<Row> {
    timed(|| {
        let (e, nu, _) = compress_block(false, quick, true);
        let (m, _, k0) = compress_block(true, quick, true);
        vec![
            row("plane stress", "uniaxial apparent E Pa", E, e, 1e-2),
            row("plane stress", "uniaxial apparent nu", NU, nu, 1e-2),
            row(
                "plane stress",
                "confined modulus E/(1-nu^2) Pa",
                E / (1.0 - NU * NU),
                m,
                1e-2,
            ),
            row("plane stress", "confined K0 = nu", NU, k0, 1e-2),
        ]
    })
}
