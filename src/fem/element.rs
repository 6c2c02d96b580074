//! The finite-strain constant-strain triangle (docs/theory.md §1).
//!
//! Nodes 0, 1, 2 counter-clockwise. With edge matrices whose **columns** are edge vectors from
//! node 0 — initial $\hat X = [X_1-X_0,\ X_2-X_0]$, current $\hat x = [x_1-x_0,\ x_2-x_0]$,
//! velocity $\hat v = [v_1-v_0,\ v_2-v_0]$ — (docs/theory.md §1.1):
//!
//! * deformation gradient $F = \hat x \hat X^{-1}$, $J = \det F$ (current / initial area),
//! * left Cauchy–Green tensor $B = F F^\mathsf{T}$,
//! * velocity gradient $L = \hat v\,\hat x^{-1}$, rate of deformation $D = \tfrac12(L + L^\mathsf{T})$.
//!
//! Cauchy stress (docs/theory.md §1.2(a), tension positive)
//! $$\sigma = \frac{\mu}{J}(B - I) + \tfrac12\lambda\Big(J - \frac1J\Big) I + \eta D ,$$
//! whose elastic part derives from the compressible neo-Hookean potential (per unit initial area)
//! $$\psi = \frac\mu2(\operatorname{tr}B - 2 - 2\ln J) + \frac\lambda4(J^2 - 1 - 2\ln J):$$
//! the Kirchhoff stress is $\tau = 2B\,\partial\psi/\partial B = \mu(B-I) + \tfrac12\lambda(J^2-1)I$
//! and $\sigma = \tau/J$. Rigid rotations give $B = I$, $J = 1$ and hence exactly zero stress.
//!
//! Nodal internal forces (docs/theory.md §1.3): $f_i = \tfrac12\sigma n_i$ with $n_i$ the outward normal
//! of the edge opposite node $i$, scaled by that edge's length; this equals
//! $f_i = -A\,\sigma\nabla N_i = -\partial(A_0\psi)/\partial x_i$ for the elastic part.
//!
//! Tensors are stored row-major `[a, b, c, d]` for $\begin{pmatrix}a&b\\c&d\end{pmatrix}$ and
//! symmetric stresses as `[σxx, σyy, σxy]`.

use super::Lame;
use crate::geom::Vec2;

/// An element whose Jacobian $J = \det F$ is not positive (inverted or degenerate) or not finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inverted {
    /// The offending Jacobian $J = \det F$ (–).
    pub jacobian: f64,
}

/// Edge matrix $[p_1 - p_0,\ p_2 - p_0]$ (columns), row-major.
#[inline]
fn edge_matrix(p: &[Vec2; 3]) -> [f64; 4] {
    [
        p[1][0] - p[0][0],
        p[2][0] - p[0][0],
        p[1][1] - p[0][1],
        p[2][1] - p[0][1],
    ]
}

#[inline]
fn mat_mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] + a[1] * b[2],
        a[0] * b[1] + a[1] * b[3],
        a[2] * b[0] + a[3] * b[2],
        a[2] * b[1] + a[3] * b[3],
    ]
}

#[inline]
fn det(a: &[f64; 4]) -> f64 {
    a[0] * a[3] - a[1] * a[2]
}

#[inline]
fn valid_jacobian(j: f64) -> bool {
    // false for NaN, zero, negative and +inf
    j > 0.0 && j < f64::INFINITY
}

/// Reference data of a CST: the inverse of the initial edge matrix
/// $\hat X = [X_1-X_0,\ X_2-X_0]$ (columns), row-major `[a, b, c, d]`, and the initial area
/// $A_0 = \tfrac12\det\hat X > 0$.
///
/// `None` if the initial area is not positive (clockwise or degenerate triangle) or the inverse
/// is not finite.
pub fn reference(x0: &[Vec2; 3]) -> Option<([f64; 4], f64)> {
    let m = edge_matrix(x0);
    let d = det(&m);
    if !valid_jacobian(d) {
        return None;
    }
    let r = 1.0 / d;
    let inv = [m[3] * r, -m[1] * r, -m[2] * r, m[0] * r];
    if inv.iter().all(|v| v.is_finite()) {
        Some((inv, 0.5 * d))
    } else {
        None
    }
}

/// Deformation gradient $F = \hat x \hat X^{-1}$ and the current edge matrix $\hat x$.
#[inline]
fn deformation(x: &[Vec2; 3], inv_x0: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
    let xh = edge_matrix(x);
    (mat_mul(&xh, inv_x0), xh)
}

/// Rate of deformation $D = \operatorname{sym}(\hat v\,\hat x^{-1})$ as `[Dxx, Dyy, Dxy]`.
#[inline]
fn rate_of_deformation(v: &[Vec2; 3], xh: &[f64; 4]) -> [f64; 3] {
    let vh = edge_matrix(v);
    let r = 1.0 / det(xh);
    let xinv = [xh[3] * r, -xh[1] * r, -xh[2] * r, xh[0] * r];
    let l = mat_mul(&vh, &xinv);
    [l[0], l[3], 0.5 * (l[1] + l[2])]
}

/// Elastic + viscous Cauchy stress from $F$, $J$ and $D$.
#[inline]
fn cauchy(f: &[f64; 4], j: f64, d: &[f64; 3], lame: Lame, eta: f64) -> [f64; 3] {
    let bxx = f[0] * f[0] + f[1] * f[1];
    let byy = f[2] * f[2] + f[3] * f[3];
    let bxy = f[0] * f[2] + f[1] * f[3];
    let mj = lame.mu / j;
    let vol = 0.5 * lame.lambda * (j - 1.0 / j);
    [
        mj * (bxx - 1.0) + vol + eta * d[0],
        mj * (byy - 1.0) + vol + eta * d[1],
        mj * bxy + eta * d[2],
    ]
}

/// Cauchy stress `[σxx, σyy, σxy]` (Pa, tension positive) and $J$ (docs/theory.md §1.2(a)):
/// $\sigma = (\mu/J)(B - I) + \tfrac12\lambda(J - 1/J)I + \eta D$ with $F = \hat x\hat X^{-1}$,
/// $B = FF^\mathsf{T}$, $L = \hat v\hat x^{-1}$, $D = \tfrac12(L + L^\mathsf{T})$, $J = \det F$.
///
/// `Err(Inverted)` if $J \le 0$ or $J$ is not finite.
#[inline]
pub fn stress(
    x: &[Vec2; 3],
    v: &[Vec2; 3],
    inv_x0: &[f64; 4],
    lame: Lame,
    eta: f64,
) -> Result<([f64; 3], f64), Inverted> {
    let (f, xh) = deformation(x, inv_x0);
    let j = det(&f);
    if !valid_jacobian(j) {
        return Err(Inverted { jacobian: j });
    }
    let d = rate_of_deformation(v, &xh);
    Ok((cauchy(&f, j, &d, lame, eta), j))
}

/// Nodal internal forces to **add** to the nodes' force accumulators (docs/theory.md §1.3):
/// $f_i = \tfrac12\sigma n_i$, $n_i = (y_k - y_j,\ x_j - x_k)$ for the edge $j \to k$ opposite
/// node $i$ ($j = i+1$, $k = i+2$ mod 3, counter-clockwise nodes), i.e. the outward normal scaled
/// by the edge length. $f_2$ is formed as $-(f_0 + f_1)$ so the sum vanishes up to one rounding.
#[inline]
pub fn nodal_forces(x: &[Vec2; 3], sigma: &[f64; 3]) -> [Vec2; 3] {
    let n0 = [x[2][1] - x[1][1], x[1][0] - x[2][0]];
    let n1 = [x[0][1] - x[2][1], x[2][0] - x[0][0]];
    let [sxx, syy, sxy] = *sigma;
    let f0 = [
        0.5 * (sxx * n0[0] + sxy * n0[1]),
        0.5 * (sxy * n0[0] + syy * n0[1]),
    ];
    let f1 = [
        0.5 * (sxx * n1[0] + sxy * n1[1]),
        0.5 * (sxy * n1[0] + syy * n1[1]),
    ];
    [f0, f1, [-(f0[0] + f1[0]), -(f0[1] + f1[1])]]
}

/// Fused per-step kernel: `stress` followed by `nodal_forces`, the forces to **add** to the
/// nodes' accumulators. `Err(Inverted)` if $J \le 0$ or not finite.
#[inline]
pub fn internal_forces(
    x: &[Vec2; 3],
    v: &[Vec2; 3],
    inv_x0: &[f64; 4],
    lame: Lame,
    eta: f64,
) -> Result<[Vec2; 3], Inverted> {
    let (sigma, _) = stress(x, v, inv_x0, lame, eta)?;
    Ok(nodal_forces(x, &sigma))
}

/// [`internal_forces`] plus the element's viscous dissipation rate $A\,\eta\,D{:}D$ (W per m),
/// from the same $D$ — the solver's per-step kernel when energy is tracked.
#[inline]
pub fn internal_forces_power(
    x: &[Vec2; 3],
    v: &[Vec2; 3],
    inv_x0: &[f64; 4],
    lame: Lame,
    eta: f64,
) -> Result<([Vec2; 3], f64), Inverted> {
    let (f, xh) = deformation(x, inv_x0);
    let j = det(&f);
    if !valid_jacobian(j) {
        return Err(Inverted { jacobian: j });
    }
    let d = rate_of_deformation(v, &xh);
    let sigma = cauchy(&f, j, &d, lame, eta);
    let area = 0.5 * det(&xh);
    let power = area * eta * (d[0] * d[0] + d[1] * d[1] + 2.0 * d[2] * d[2]);
    Ok((nodal_forces(x, &sigma), power))
}

/// Two elements' `internal_forces_power` at once, lane by lane in `f64x2` (SSE2): the very
/// operations of the scalar kernel in the same order (IEEE add, sub, mul, div and sign flips are
/// exact per lane), so each lane's forces and power are bit for bit the scalar ones; twice the
/// work per instruction, and the three divisions of two elements share the divider.
///
/// Returns per lane the forces, the viscous power and $J$; a lane whose $J$ fails the check of
/// [`internal_forces`] (not positive or not finite) is to be treated as inverted by the caller
/// (its forces are then meaningless).
#[inline]
pub fn internal_forces_x2(
    x: [&[Vec2; 3]; 2],
    v: [&[Vec2; 3]; 2],
    inv_x0: [&[f64; 4]; 2],
    lame: [Lame; 2],
    eta: [f64; 2],
) -> ([[Vec2; 3]; 2], [f64; 2], [f64; 2]) {
    use wide::f64x2;
    let w = |a: f64, b: f64| f64x2::new([a, b]);
    let node =
        |p: [&[Vec2; 3]; 2], n: usize| [w(p[0][n][0], p[1][n][0]), w(p[0][n][1], p[1][n][1])];
    let inv = |k: usize| w(inv_x0[0][k], inv_x0[1][k]);
    let (f, power, j) = cst_lanes(
        [node(x, 0), node(x, 1), node(x, 2)],
        [node(v, 0), node(v, 1), node(v, 2)],
        [inv(0), inv(1), inv(2), inv(3)],
        [
            w(lame[0].mu, lame[1].mu),
            w(lame[0].lambda, lame[1].lambda),
            w(eta[0], eta[1]),
        ],
        [f64x2::splat(0.5), f64x2::splat(1.0), f64x2::splat(2.0)],
    );
    let lanes = |q: [f64x2; 2]| {
        let (a, b) = (q[0].to_array(), q[1].to_array());
        [[a[0], b[0]], [a[1], b[1]]]
    };
    let (g0, g1, g2) = (lanes(f[0]), lanes(f[1]), lanes(f[2]));
    (
        [[g0[0], g1[0], g2[0]], [g0[1], g1[1], g2[1]]],
        power.to_array(),
        j.to_array(),
    )
}

/// Four elements' `internal_forces_power` at once in `f64x4` (one AVX register where the build
/// has AVX), as [`internal_forces_x2`]: bit for bit the scalar kernel on each lane. The nodes
/// are read straight from the node arrays `x`, `v` by the elements' node lists `tri`.
#[inline]
pub fn internal_forces_x4(
    x: &[Vec2],
    v: &[Vec2],
    tri: [[u32; 3]; 4],
    inv_x0: [&[f64; 4]; 4],
    lame: [Lame; 4],
    eta: [f64; 4],
) -> ([[Vec2; 3]; 4], [f64; 4], [f64; 4]) {
    use wide::f64x4;
    let node = |p: &[Vec2], n: usize| {
        let (a, b, c, d) = (
            p[tri[0][n] as usize],
            p[tri[1][n] as usize],
            p[tri[2][n] as usize],
            p[tri[3][n] as usize],
        );
        [
            f64x4::new([a[0], b[0], c[0], d[0]]),
            f64x4::new([a[1], b[1], c[1], d[1]]),
        ]
    };
    // lanes from a per-lane value, statically dispatched (no `dyn` call per value)
    fn four(g: impl Fn(usize) -> f64) -> wide::f64x4 {
        wide::f64x4::new([g(0), g(1), g(2), g(3)])
    }
    let inv = |k: usize| four(|l| inv_x0[l][k]);
    let (f, power, j) = cst_lanes(
        [node(x, 0), node(x, 1), node(x, 2)],
        [node(v, 0), node(v, 1), node(v, 2)],
        [inv(0), inv(1), inv(2), inv(3)],
        [
            four(|l| lame[l].mu),
            four(|l| lame[l].lambda),
            f64x4::new(eta),
        ],
        [f64x4::splat(0.5), f64x4::splat(1.0), f64x4::splat(2.0)],
    );
    let mut out = [[[0.0; 2]; 3]; 4];
    for (n, fnode) in f.iter().enumerate() {
        let (a, b) = (fnode[0].to_array(), fnode[1].to_array());
        for l in 0..4 {
            out[l][n] = [a[l], b[l]];
        }
    }
    (out, power.to_array(), j.to_array())
}

/// The CST kernel on lanes of any width (`f64x2`, `f64x4`): nodes `p`, velocities `vel`, the
/// reference inverse `b` ($\hat X^{-1}$ row by row), `mat` = $(\mu, \lambda, \eta)$ and the
/// constants `c` = (0.5, 1, 2). The operations and their order are the scalar kernel's.
/// Returns the nodal forces, the viscous power and $J$ per lane.
#[inline(always)]
#[allow(clippy::type_complexity)]
fn cst_lanes<T>(
    p: [[T; 2]; 3],
    vel: [[T; 2]; 3],
    b: [T; 4],
    mat: [T; 3],
    c: [T; 3],
) -> ([[T; 2]; 3], T, T)
where
    T: Copy
        + std::ops::Add<Output = T>
        + std::ops::Sub<Output = T>
        + std::ops::Mul<Output = T>
        + std::ops::Div<Output = T>
        + std::ops::Neg<Output = T>,
{
    let [[x0, y0], [x1, y1], [x2, y2]] = p;
    let [mu, lambda, eta] = mat;
    let [half, one, two] = c;
    let xh = [x1 - x0, x2 - x0, y1 - y0, y2 - y0];
    // F = x̂ X̂⁻¹, J = det F
    let f = [
        xh[0] * b[0] + xh[1] * b[2],
        xh[0] * b[1] + xh[1] * b[3],
        xh[2] * b[0] + xh[3] * b[2],
        xh[2] * b[1] + xh[3] * b[3],
    ];
    let j = f[0] * f[3] - f[1] * f[2];
    // D = sym(v̂ x̂⁻¹)
    let vh = [
        vel[1][0] - vel[0][0],
        vel[2][0] - vel[0][0],
        vel[1][1] - vel[0][1],
        vel[2][1] - vel[0][1],
    ];
    let det_xh = xh[0] * xh[3] - xh[1] * xh[2];
    let r = one / det_xh;
    let xinv = [xh[3] * r, -xh[1] * r, -xh[2] * r, xh[0] * r];
    let l = [
        vh[0] * xinv[0] + vh[1] * xinv[2],
        vh[0] * xinv[1] + vh[1] * xinv[3],
        vh[2] * xinv[0] + vh[3] * xinv[2],
        vh[2] * xinv[1] + vh[3] * xinv[3],
    ];
    let d = [l[0], l[3], half * (l[1] + l[2])];
    // Cauchy stress
    let bxx = f[0] * f[0] + f[1] * f[1];
    let byy = f[2] * f[2] + f[3] * f[3];
    let bxy = f[0] * f[2] + f[1] * f[3];
    let mj = mu / j;
    let vol = half * lambda * (j - one / j);
    let sxx = mj * (bxx - one) + vol + eta * d[0];
    let syy = mj * (byy - one) + vol + eta * d[1];
    let sxy = mj * bxy + eta * d[2];
    let area = half * det_xh;
    let power = area * eta * (d[0] * d[0] + d[1] * d[1] + two * d[2] * d[2]);
    // nodal forces ½σn
    let n0 = [y2 - y1, x1 - x2];
    let n1 = [y0 - y2, x2 - x0];
    let f0 = [
        half * (sxx * n0[0] + sxy * n0[1]),
        half * (sxy * n0[0] + syy * n0[1]),
    ];
    let f1 = [
        half * (sxx * n1[0] + sxy * n1[1]),
        half * (sxy * n1[0] + syy * n1[1]),
    ];
    let f2 = [-(f0[0] + f1[0]), -(f0[1] + f1[1])];
    ([f0, f1, f2], power, j)
}

/// Whether $J$ passes the check of [`internal_forces`] (positive and finite).
#[inline]
pub fn jacobian_ok(j: f64) -> bool {
    valid_jacobian(j)
}

/// Strain energy of the element (J per m thickness): $A_0\psi$ with
/// $\psi = \frac\mu2(\operatorname{tr}B - 2 - 2\ln J) + \frac\lambda4(J^2 - 1 - 2\ln J)$,
/// the hyperelastic potential whose Cauchy stress is the elastic part of [`stress`].
///
/// Returns `+∞` for $J \le 0$ (the potential's barrier) and NaN propagates.
#[inline]
pub fn strain_energy(x: &[Vec2; 3], inv_x0: &[f64; 4], a0: f64, lame: Lame) -> f64 {
    let (f, _) = deformation(x, inv_x0);
    let j = det(&f);
    if j <= 0.0 {
        return f64::INFINITY;
    }
    let tr_b = f[0] * f[0] + f[1] * f[1] + f[2] * f[2] + f[3] * f[3];
    let ln_j = j.ln();
    a0 * (0.5 * lame.mu * (tr_b - 2.0 - 2.0 * ln_j)
        + 0.25 * lame.lambda * (j * j - 1.0 - 2.0 * ln_j))
}

/// Viscous dissipation rate of the element (W per m thickness): $A\,\eta\,D{:}D$ with the
/// current area $A = J A_0$ and $D{:}D = D_{xx}^2 + D_{yy}^2 + 2D_{xy}^2$.
///
/// Meaningless (negative area) for an inverted element. The tests' check of the viscous forces.
#[cfg(test)]
pub fn viscous_power(x: &[Vec2; 3], v: &[Vec2; 3], inv_x0: &[f64; 4], a0: f64, eta: f64) -> f64 {
    let (f, xh) = deformation(x, inv_x0);
    let d = rate_of_deformation(v, &xh);
    det(&f) * a0 * eta * (d[0] * d[0] + d[1] * d[1] + 2.0 * d[2] * d[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    const E: f64 = 20e9;
    const NU: f64 = 0.2;

    fn lame() -> Lame {
        Lame::plane_strain(E, NU)
    }

    /// Tiny deterministic generator (splitmix64) so tests need no RNG API.
    struct Mix(u64);
    impl Mix {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Irregular triangulation of the unit square: 4 corners, 4 off-centre edge nodes and 2
    /// interior nodes, 10 counter-clockwise triangles.
    fn square_mesh() -> (Vec<Vec2>, Vec<[usize; 3]>, Vec<usize>) {
        // dyadic coordinates: the stretched positions below are exactly representable
        let nodes = vec![
            [0.0, 0.0],        // 0
            [1.0, 0.0],        // 1
            [1.0, 1.0],        // 2
            [0.0, 1.0],        // 3
            [0.4375, 0.0],     // 4 bottom
            [1.0, 0.5625],     // 5 right
            [0.625, 1.0],      // 6 top
            [0.0, 0.375],      // 7 left
            [0.3125, 0.40625], // 8 interior
            [0.6875, 0.625],   // 9 interior
        ];
        let tris = vec![
            [0, 4, 8],
            [0, 8, 7],
            [4, 1, 5],
            [4, 5, 9],
            [4, 9, 8],
            [5, 2, 6],
            [5, 6, 9],
            [9, 6, 3],
            [9, 3, 8],
            [8, 3, 7],
        ];
        (nodes, tris, vec![8, 9])
    }

    fn tri(nodes: &[Vec2], t: &[usize; 3]) -> [Vec2; 3] {
        [nodes[t[0]], nodes[t[1]], nodes[t[2]]]
    }

    #[test]
    fn square_mesh_is_valid_and_covers_the_square() {
        let (nodes, tris, _) = square_mesh();
        assert!(tris.len() >= 8);
        let mut area = 0.0;
        for t in &tris {
            let (_, a0) = reference(&tri(&nodes, t)).expect("CCW triangle");
            area += a0;
        }
        assert!((area - 1.0).abs() < 1e-14);
    }

    #[test]
    fn patch_test_uniform_stretch() {
        let (nodes, tris, interior) = square_mesh();
        let l = lame();
        // ε0 = 2⁻¹³ ≈ 1.2e-4, so that x(1 + ε0) is exact and only the kernel's round-off remains
        let eps = 1.0 / 8192.0;
        let moved: Vec<Vec2> = nodes.iter().map(|p| [p[0] * (1.0 + eps), p[1]]).collect();
        let zero = [[0.0; 2]; 3];
        let mut f = vec![[0.0; 2]; nodes.len()];
        let mut first: Option<[f64; 3]> = None;
        let mut fscale: f64 = 0.0;
        for t in &tris {
            let (inv, _) = reference(&tri(&nodes, t)).unwrap();
            let x = tri(&moved, t);
            let (s, j) = stress(&x, &zero, &inv, l, 1e5).unwrap();
            assert!((j - (1.0 + eps)).abs() < 1e-14);
            // Hooke to O(ε0) relative: (λ+2μ)ε0 = 2.222 MPa, λε0 = 0.556 MPa
            let sxx = (l.lambda + 2.0 * l.mu) * eps;
            let syy = l.lambda * eps;
            assert!((s[0] - sxx).abs() < 3.0 * eps * sxx, "{s:?}");
            assert!((s[1] - syy).abs() < 3.0 * eps * sxx, "{s:?}");
            assert!((sxx / eps - 2.2222e10).abs() < 1e6 && (syy / eps - 0.5556e10).abs() < 1e6);
            assert!(s[2].abs() < 1e-12 * sxx);
            // identical in every element up to round-off: F = x̂X̂⁻¹ carries a few ulp of error,
            // so B − I ≈ 2ε0 is known to ~ε_mach/ε0 ≈ 2e-12 relative (that is the floor here)
            let r = *first.get_or_insert(s);
            for c in 0..3 {
                assert!((s[c] - r[c]).abs() <= 1e-11 * sxx, "{s:?} vs {r:?}");
            }
            let fe = nodal_forces(&x, &s);
            for (k, &n) in t.iter().enumerate() {
                f[n][0] += fe[k][0];
                f[n][1] += fe[k][1];
                fscale = fscale.max(fe[k][0].abs()).max(fe[k][1].abs());
            }
        }
        for &n in &interior {
            assert!(f[n][0].abs() < 1e-10 * fscale && f[n][1].abs() < 1e-10 * fscale);
        }
        // boundary: total force on the right edge (x = 1) is σxx · height = σxx, pulling inwards
        let right: f64 = (0..nodes.len())
            .filter(|&n| nodes[n][0] == 1.0)
            .map(|n| f[n][0])
            .sum();
        let sxx = first.unwrap()[0];
        assert!((right + sxx).abs() < 1e-10 * sxx);
    }

    fn rotate(p: Vec2, c: f64, s: f64) -> Vec2 {
        [c * p[0] - s * p[1] + 0.3, s * p[0] + c * p[1] - 1.7]
    }

    #[test]
    fn rigid_rotation_is_stress_free() {
        let (nodes, tris, _) = square_mesh();
        let l = lame();
        for deg in [90.0f64, 37.0, -143.0] {
            let (s, c) = deg.to_radians().sin_cos();
            for t in &tris {
                let x0 = tri(&nodes, t);
                let (inv, a0) = reference(&x0).unwrap();
                let x = x0.map(|p| rotate(p, c, s));
                let (sig, j) = stress(&x, &[[0.0; 2]; 3], &inv, l, 1e4).unwrap();
                assert!((j - 1.0).abs() < 1e-14);
                // round-off only: |σ| < 1e-14 E (= 2e-4 Pa)
                for v in sig {
                    assert!(v.abs() < 1e-14 * E, "{deg}: {sig:?}");
                }
                assert!(strain_energy(&x, &inv, a0, l).abs() < 1e-4);
            }
        }
        // exactly representable 90° rotation: zero up to the round-off of F = x̂X̂⁻¹
        for t in &tris {
            let x0 = tri(&nodes, t);
            let (inv, _) = reference(&x0).unwrap();
            let x = x0.map(|p| [-p[1], p[0]]);
            let (sig, _) = stress(&x, &[[0.0; 2]; 3], &inv, l, 0.0).unwrap();
            for v in sig {
                assert!(v.abs() < 1e-14 * E, "{sig:?}");
            }
        }
    }

    #[test]
    fn rigid_rotation_rate_gives_no_viscous_stress() {
        let x0 = [[0.1, 0.2], [1.3, 0.1], [0.4, 0.9]];
        let (inv, a0) = reference(&x0).unwrap();
        let w = 3.0;
        let v = x0.map(|p| [-w * p[1], w * p[0]]);
        let none = Lame {
            lambda: 0.0,
            mu: 0.0,
        };
        let (sig, _) = stress(&x0, &v, &inv, none, 1e3).unwrap();
        for c in sig {
            assert!(c.abs() < 1e-9);
        }
        assert!(viscous_power(&x0, &v, &inv, a0, 1e3).abs() < 1e-9);
    }

    #[test]
    fn uniaxial_stress_gives_plane_strain_apparent_constants() {
        // small-strain tangent C from two strain states, then impose σyy = 0
        let x0 = [[0.0, 0.0], [1.0, 0.1], [0.2, 0.9]];
        let (inv, _) = reference(&x0).unwrap();
        let l = lame();
        let e = 1e-8;
        let zero = [[0.0; 2]; 3];
        let sx = stress(&x0.map(|p| [p[0] * (1.0 + e), p[1]]), &zero, &inv, l, 0.0)
            .unwrap()
            .0;
        let sy = stress(&x0.map(|p| [p[0], p[1] * (1.0 + e)]), &zero, &inv, l, 0.0)
            .unwrap()
            .0;
        let (c11, c21) = (sx[0] / e, sx[1] / e);
        let (c12, c22) = (sy[0] / e, sy[1] / e);
        // σyy = c21 εx + c22 εy = 0 → εy = −c21/c22 εx
        let nu_app = c21 / c22;
        let e_app = c11 - c12 * c21 / c22;
        let e_expect = E / (1.0 - NU * NU);
        let nu_expect = NU / (1.0 - NU);
        assert!((e_app / e_expect - 1.0).abs() < 1e-6, "{e_app}");
        assert!((nu_app / nu_expect - 1.0).abs() < 1e-6, "{nu_app}");
        assert!((e_app - 20.833e9).abs() < 1e6 && (nu_app - 0.25).abs() < 1e-6);
    }

    #[test]
    fn nodal_forces_are_minus_energy_gradient() {
        let mut rng = Mix(7);
        let l = lame();
        for _ in 0..20 {
            let x0 = [[0.0, 0.0], [0.01, 0.001], [0.003, 0.009]];
            let (inv, a0) = reference(&x0).unwrap();
            // random finite deformation: stretch, shear and rotation of order 10–20 %
            let mut x = x0;
            for p in x.iter_mut() {
                p[0] += 0.002 * (rng.next() - 0.5);
                p[1] += 0.002 * (rng.next() - 0.5);
            }
            let (sig, _) = stress(&x, &[[0.0; 2]; 3], &inv, l, 0.0).unwrap();
            let f = nodal_forces(&x, &sig);
            let fmax = f.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            let h = 1e-8;
            for i in 0..3 {
                for c in 0..2 {
                    let (mut xp, mut xm) = (x, x);
                    xp[i][c] += h;
                    xm[i][c] -= h;
                    let g = (strain_energy(&xp, &inv, a0, l) - strain_energy(&xm, &inv, a0, l))
                        / (2.0 * h);
                    assert!(
                        (f[i][c] + g).abs() < 1e-6 * fmax,
                        "node {i} comp {c}: f = {} , -dW/dx = {}",
                        f[i][c],
                        -g
                    );
                }
            }
            let sum = [f[0][0] + f[1][0] + f[2][0], f[0][1] + f[1][1] + f[2][1]];
            assert!(sum[0].abs() <= 1e-15 * fmax && sum[1].abs() <= 1e-15 * fmax);
        }
    }

    #[test]
    fn fused_forces_and_power_match() {
        let x0 = [[0.0, 0.0], [1.0, 0.1], [0.2, 0.9]];
        let (inv, a0) = reference(&x0).unwrap();
        let x = [[0.01, 0.0], [1.02, 0.12], [0.19, 0.93]];
        let v = [[0.1, -0.2], [0.3, 0.05], [-0.1, 0.2]];
        let l = Lame::plane_strain(20e9, 0.2);
        let (f, p) = internal_forces_power(&x, &v, &inv, l, 4078.0).unwrap();
        assert_eq!(f, internal_forces(&x, &v, &inv, l, 4078.0).unwrap());
        let p_ref = viscous_power(&x, &v, &inv, a0, 4078.0);
        assert!((p - p_ref).abs() <= 1e-12 * p_ref.abs(), "{p} {p_ref}");
    }

    #[test]
    fn fused_internal_forces_match() {
        let x0 = [[0.0, 0.0], [1.0, 0.1], [0.2, 0.9]];
        let (inv, _) = reference(&x0).unwrap();
        let x = [[0.01, -0.02], [1.05, 0.12], [0.18, 0.93]];
        let v = [[0.1, 0.0], [0.0, -0.2], [0.3, 0.1]];
        let (s, _) = stress(&x, &v, &inv, lame(), 2e4).unwrap();
        let a = nodal_forces(&x, &s);
        let b = internal_forces(&x, &v, &inv, lame(), 2e4).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn viscous_pure_shear_rate() {
        // v = (γ̇ y, 0): L = [[0, γ̇], [0, 0]], D_xy = γ̇/2, σ_xy = η γ̇/2, D:D = γ̇²/2
        let x0 = [[0.0, 0.0], [1.0, 0.1], [0.2, 0.9]];
        let (inv, a0) = reference(&x0).unwrap();
        let (eta, g) = (4078.0, 0.37);
        let none = Lame {
            lambda: 0.0,
            mu: 0.0,
        };
        let v = x0.map(|p| [g * p[1], 0.0]);
        let (s, _) = stress(&x0, &v, &inv, none, eta).unwrap();
        assert!(s[0].abs() < 1e-9 && s[1].abs() < 1e-9);
        assert!((s[2] - eta * g / 2.0).abs() < 1e-9 * eta);
        let p = viscous_power(&x0, &v, &inv, a0, eta);
        assert!((p - a0 * eta * g * g / 2.0).abs() < 1e-9 * p);
        // volumetric rate v = ε̇ x: D_xx = ε̇, σ_xx = η ε̇
        let v = x0.map(|p| [g * p[0], 0.0]);
        let (s, _) = stress(&x0, &v, &inv, none, eta).unwrap();
        assert!((s[0] - eta * g).abs() < 1e-9 * eta && s[1].abs() < 1e-9 && s[2].abs() < 1e-9);
    }

    #[test]
    fn inverted_element_is_an_error() {
        let x0 = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let (inv, a0) = reference(&x0).unwrap();
        assert_eq!(a0, 0.5);
        let zero = [[0.0; 2]; 3];
        let flipped = [[0.0, 0.0], [1.0, 0.0], [0.0, -1.0]];
        let e = stress(&flipped, &zero, &inv, lame(), 0.0).unwrap_err();
        assert_eq!(e, Inverted { jacobian: -1.0 });
        assert!(internal_forces(&flipped, &zero, &inv, lame(), 0.0).is_err());
        let flat = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        assert!(stress(&flat, &zero, &inv, lame(), 0.0).is_err());
        let nan = [[f64::NAN, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(stress(&nan, &zero, &inv, lame(), 0.0).is_err());
        assert_eq!(strain_energy(&flipped, &inv, a0, lame()), f64::INFINITY);
        // reference rejects clockwise / degenerate input
        assert!(reference(&flipped).is_none());
        assert!(reference(&flat).is_none());
    }

    /// The two- and four-lane kernels are the scalar kernel bit for bit in each lane, for random
    /// distorted elements with random velocities and materials, and flag the same elements as
    /// inverted (flipped, flat, NaN) with the same J.
    #[test]
    fn lane_kernels_are_the_scalar_kernel_bit_for_bit() {
        let mut r = Mix(11);
        let mut rnd = |lo: f64, hi: f64| lo + (hi - lo) * r.next();
        let mut cases = Vec::new();
        for i in 0..400 {
            let x0 = [
                [rnd(-0.1, 0.1), rnd(-0.1, 0.1)],
                [rnd(0.9, 1.1), rnd(-0.1, 0.3)],
                [rnd(-0.2, 0.4), rnd(0.8, 1.2)],
            ];
            let (inv, _) = reference(&x0).unwrap();
            let s = rnd(1e-3, 0.05);
            let mut x = x0.map(|p| [s * p[0] + rnd(-0.1, 0.1) * s, s * p[1] + rnd(-0.1, 0.1) * s]);
            match i % 50 {
                7 => x[2] = [x[1][0], -x[2][1]], // flipped
                13 => x[2] = [2.0 * x[1][0] - x[0][0], 2.0 * x[1][1] - x[0][1]], // flat
                29 => x[0][1] = f64::NAN,
                _ => {}
            }
            let v = [0; 3].map(|_| [rnd(-1.0, 1.0), rnd(-1.0, 1.0)]);
            let l = Lame::plane_strain(rnd(1e9, 50e9), rnd(0.0, 0.45));
            cases.push((x, v, inv, l, rnd(0.0, 1e4)));
        }
        let mut inverted = 0;
        for q in cases.chunks_exact(2) {
            let (a, b) = (&q[0], &q[1]);
            let (f, p, j) = internal_forces_x2(
                [&a.0, &b.0],
                [&a.1, &b.1],
                [&a.2, &b.2],
                [a.3, b.3],
                [a.4, b.4],
            );
            for (k, c) in [a, b].into_iter().enumerate() {
                match internal_forces_power(&c.0, &c.1, &c.2, c.3, c.4) {
                    Ok((g, pw)) => {
                        assert!(jacobian_ok(j[k]));
                        let bits = |f: &[Vec2; 3]| f.map(|n| n.map(f64::to_bits));
                        assert_eq!(bits(&f[k]), bits(&g));
                        assert_eq!(p[k].to_bits(), pw.to_bits());
                        let g2 = internal_forces(&c.0, &c.1, &c.2, c.3, c.4).unwrap();
                        assert_eq!(bits(&f[k]), bits(&g2));
                    }
                    Err(e) => {
                        inverted += 1;
                        assert!(!jacobian_ok(j[k]));
                        assert_eq!(j[k].to_bits(), e.jacobian.to_bits());
                    }
                }
            }
        }
        // the 8 flipped and 8 NaN elements at least (the nearly flat ones may round either way)
        assert!(inverted >= 16, "{inverted}");
        // four lanes, nodes read from node arrays: the two-lane results of the same elements
        let xs: Vec<Vec2> = cases.iter().flat_map(|c| c.0).collect();
        let vs: Vec<Vec2> = cases.iter().flat_map(|c| c.1).collect();
        let bits = |f: &[Vec2; 3]| f.map(|n| n.map(f64::to_bits));
        for (i, q) in cases.chunks_exact(4).enumerate() {
            let tri = [0, 1, 2, 3].map(|l| {
                let b = 3 * (4 * i + l) as u32;
                [b, b + 1, b + 2]
            });
            let (f, p, j) = internal_forces_x4(
                &xs,
                &vs,
                tri,
                [&q[0].2, &q[1].2, &q[2].2, &q[3].2],
                [q[0].3, q[1].3, q[2].3, q[3].3],
                [q[0].4, q[1].4, q[2].4, q[3].4],
            );
            for h in 0..2 {
                let (a, b) = (&q[2 * h], &q[2 * h + 1]);
                let two = internal_forces_x2(
                    [&a.0, &b.0],
                    [&a.1, &b.1],
                    [&a.2, &b.2],
                    [a.3, b.3],
                    [a.4, b.4],
                );
                for k in 0..2 {
                    let l = 2 * h + k;
                    assert_eq!(j[l].to_bits(), two.2[k].to_bits());
                    if jacobian_ok(j[l]) {
                        assert_eq!(bits(&f[l]), bits(&two.0[k]));
                        assert_eq!(p[l].to_bits(), two.1[k].to_bits());
                    }
                }
            }
        }
    }
}
