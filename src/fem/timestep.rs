//! Critical time-step estimates for the explicit central-difference scheme (docs/theory.md §5.2).
//!
//! The solver takes $\Delta t = \gamma \cdot \min(\Delta t_\text{element}, \Delta t_\text{contact})$
//! with a safety factor $\gamma$. The element limit [`element_limit`] is the exact stability limit
//! of one lumped-mass triangle under the elastic and the viscous law together (within 2 %, always
//! on the safe side); the contact limit [`contact_critical_dt`] is the penalty estimate.

use super::Lame;
use crate::geom::Vec2;

/// Stability limit of one lumped-mass CST with the viscous stress $\eta D$ (docs/theory.md §5.2).
///
/// With $B$ the strain–displacement matrix (rows $\varepsilon_{xx}, \varepsilon_{yy}, \gamma_{xy}$),
/// $K = A B^TDB$ (plane strain $D$), $C = A B^TD_vB$ with $D_v = \mathrm{diag}(\eta, \eta, \eta/2)$
/// (the viscous shear stress is $\eta D_{xy} = \eta\dot\gamma/2$) and $M = \rho A/3$ per node, the
/// highest rates are $\omega^2 = \lambda_\max(M^{-1}K) = (3/\rho)\,\lambda_\max(L^TGL)$ and
/// $c = \lambda_\max(M^{-1}C) = (3/\rho)\,\lambda_\max(L_v^TGL_v)$, where $G = BB^T$ (3×3),
/// $D = LL^T$ and $D_v = L_vL_v^T$: the non-zero spectrum of $B^TDB$ is that of $DG$. The
/// central-difference step with the viscous force taken at the lagging velocity is stable for
/// a mode $(\omega, c)$ iff $\Delta t \le (2/\omega)(\sqrt{1+\xi^2} - \xi)$, $\xi = c/(2\omega)$
/// (Book eq 5.133), i.e.
/// $$\Delta t_e = \frac{4}{\sqrt{4\omega^2 + c^2} + c},$$
/// which falls in both $\omega$ and $c$: taking both at their maxima is on the safe side. Against
/// the spectral radius of the element's amplification matrix (bisection, 900 random triangles
/// with angles ≥ 20°, η from 0 to 4 × the paper's, sizes 0.05–5 mm) it is exact for η = 0 and at
/// most 1.7 % below the true limit otherwise. The assembled mesh is no less stable than its
/// least stable element (the Rayleigh quotient of a sum of element matrices over the sum of their
/// lumped masses is at most the largest element quotient).
///
/// The older estimate $h_\text{min}/c_p \cdot (\sqrt{1+\xi_h^2} - \xi_h)$ with $\xi_h =
/// \eta/(2h\sqrt{E\rho})$ was 1.06–1.19× the true limit without damping and up to 2.1× above it
/// for heavily damped slivers ($\xi_h \gtrsim 1$): a safety factor of 0.3 could blow up the
/// paper's fines.
///
/// Returns 0 for a degenerate triangle (so that `min` over elements stays safe).
pub fn element_limit(x: &[Vec2; 3], lame: Lame, eta: f64, density: f64) -> f64 {
    let (omega2, c) = element_rates(x, lame, eta, density);
    if !(omega2.is_finite() && c.is_finite()) || omega2 <= 0.0 {
        return 0.0;
    }
    4.0 / ((4.0 * omega2 + c * c).sqrt() + c)
}

/// $(\omega^2, c)$ of [`element_limit`]: the largest eigenvalues of $M^{-1}K$ and $M^{-1}C$.
fn element_rates(x: &[Vec2; 3], lame: Lame, eta: f64, density: f64) -> (f64, f64) {
    // shape-function gradients × 2A: b_i = y_{i+1} − y_{i+2}, c_i = x_{i+2} − x_{i+1}
    let b = [0, 1, 2].map(|i| x[(i + 1) % 3][1] - x[(i + 2) % 3][1]);
    let c = [0, 1, 2].map(|i| x[(i + 2) % 3][0] - x[(i + 1) % 3][0]);
    let a2 = b[0] * c[1] - b[1] * c[0]; // 2A (signed)
    let k = 1.0 / (a2 * a2);
    let (bb, cc, bc) = (
        k * (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]),
        k * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]),
        k * (b[0] * c[0] + b[1] * c[1] + b[2] * c[2]),
    );
    // G = B Bᵀ = [[bb, 0, bc], [0, cc, bc], [bc, bc, bb + cc]]
    let g = [[bb, 0.0, bc], [0.0, cc, bc], [bc, bc, bb + cc]];
    // D = L Lᵀ, L lower: [[l00, 0, 0], [l10, l11, 0], [0, 0, l22]]
    let p = lame.p_modulus();
    let l00 = p.sqrt();
    let l10 = lame.lambda / l00;
    let l11 = (p - l10 * l10).sqrt();
    let l22 = lame.mu.sqrt();
    // S = Lᵀ G L
    let gl = |r: usize| [g[r][0] * l00 + g[r][1] * l10, g[r][1] * l11, g[r][2] * l22];
    let (g0, g1, g2) = (gl(0), gl(1), gl(2));
    let s00 = l00 * g0[0] + l10 * g1[0];
    let s01 = l00 * g0[1] + l10 * g1[1];
    let s02 = l00 * g0[2] + l10 * g1[2];
    let s11 = l11 * g1[1];
    let s12 = l11 * g1[2];
    let s22 = l22 * g2[2];
    let elastic = max_eigenvalue_sym3([s00, s11, s22, s01, s02, s12]);
    // Lv = diag(1, 1, 1/√2) √η
    let viscous = eta
        * max_eigenvalue_sym3([
            bb,
            cc,
            0.5 * (bb + cc),
            0.0,
            bc * std::f64::consts::FRAC_1_SQRT_2,
            bc * std::f64::consts::FRAC_1_SQRT_2,
        ]);
    (3.0 * elastic / density, 3.0 * viscous / density)
}

/// Largest eigenvalue of the symmetric 3×3 matrix `[a00, a11, a22, a01, a02, a12]`
/// (trigonometric solution of the characteristic cubic; exact for diagonal matrices).
pub fn max_eigenvalue_sym3(a: [f64; 6]) -> f64 {
    let [a00, a11, a22, a01, a02, a12] = a;
    let off = a01 * a01 + a02 * a02 + a12 * a12;
    let q = (a00 + a11 + a22) / 3.0;
    if off == 0.0 {
        return a00.max(a11).max(a22);
    }
    let (d0, d1, d2) = (a00 - q, a11 - q, a22 - q);
    let p = ((d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * off) / 6.0).sqrt();
    if p == 0.0 {
        return q;
    }
    let (b00, b11, b22, b01, b02, b12) = (d0 / p, d1 / p, d2 / p, a01 / p, a02 / p, a12 / p);
    let det = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02)
        + b02 * (b01 * b12 - b11 * b02);
    let r = (0.5 * det).clamp(-1.0, 1.0);
    q + 2.0 * p * (r.acos() / 3.0).cos()
}

/// Contact penalty limit $h\sqrt{\rho/p}$ (docs/theory.md §5.2, from the contact subsystem frequency
/// $\omega = (2/h)\sqrt{p/\rho}$, Book eq 2.61), with $h$ the element size (m), $\rho$ the
/// density and $p$ the penalty (Pa).
#[inline]
pub fn contact_critical_dt(h: f64, density: f64, penalty: f64) -> f64 {
    h * (density / penalty).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    const RHO: f64 = 2180.0;

    fn lame() -> Lame {
        Lame::plane_strain(20e9, 0.2)
    }

    /// Stiffness and viscous matrices (6×6, dofs x0 y0 x1 y1 x2 y2) and the nodal mass, built
    /// the textbook way from B.
    fn matrices(x: &[Vec2; 3], eta: f64) -> (DMatrix<f64>, DMatrix<f64>, f64) {
        let l = lame();
        let a = 0.5
            * ((x[1][0] - x[0][0]) * (x[2][1] - x[0][1])
                - (x[2][0] - x[0][0]) * (x[1][1] - x[0][1]));
        let mut b = DMatrix::zeros(3, 6);
        for i in 0..3 {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let (bi, ci) = (x[j][1] - x[k][1], x[k][0] - x[j][0]);
            b[(0, 2 * i)] = bi / (2.0 * a);
            b[(1, 2 * i + 1)] = ci / (2.0 * a);
            b[(2, 2 * i)] = ci / (2.0 * a);
            b[(2, 2 * i + 1)] = bi / (2.0 * a);
        }
        let p = l.p_modulus();
        let d =
            DMatrix::from_row_slice(3, 3, &[p, l.lambda, 0.0, l.lambda, p, 0.0, 0.0, 0.0, l.mu]);
        let dv = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![eta, eta, eta / 2.0]));
        let k = b.transpose() * d * &b * a.abs();
        let c = b.transpose() * dv * &b * a.abs();
        (k, c, RHO * a.abs() / 3.0)
    }

    /// Spectral radius of one step of the scheme v' = v − Δt M⁻¹(K x + C v), x' = x + Δt v',
    /// on the state (x, Δt v) so that every entry is of order one.
    fn radius(x: &[Vec2; 3], eta: f64, dt: f64) -> f64 {
        let (k, c, m) = matrices(x, eta);
        let i6 = DMatrix::<f64>::identity(6, 6);
        let kx = &k * (-dt * dt / m); // Δt v' = kx x + cv (Δt v)
        let cv = &i6 - &c * (dt / m);
        let mut t = DMatrix::zeros(12, 12);
        t.view_mut((0, 0), (6, 6)).copy_from(&(&i6 + &kx));
        t.view_mut((0, 6), (6, 6)).copy_from(&cv);
        t.view_mut((6, 0), (6, 6)).copy_from(&kx);
        t.view_mut((6, 6), (6, 6)).copy_from(&cv);
        t.complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    }

    /// The closed form against the amplification matrix: stable just below the limit, unstable
    /// 3 % above it (the formula is exact without damping and at most 1.7 % on the safe side
    /// with it), for sizes that take the damping ratio from 0.03 to 7.
    #[test]
    fn element_limit_is_the_stability_limit_of_the_scheme() {
        let shapes: [[Vec2; 3]; 3] = [
            [[0.0, 0.0], [1.0, 0.0], [0.5, 0.866]],
            [[0.0, 0.0], [1.0, 0.0], [0.5, 0.233]],
            [[0.1, 0.2], [1.3, 0.1], [0.2, 0.9]],
        ];
        for eta in [0.0, 4078.0, 16312.0] {
            for size in [1e-2, 1e-3, 1e-4] {
                for shape in &shapes {
                    let x = shape.map(|p| [p[0] * size, p[1] * size]);
                    let dt = element_limit(&x, lame(), eta, RHO);
                    let below = radius(&x, eta, 0.999 * dt);
                    let above = radius(&x, eta, 1.03 * dt);
                    assert!(
                        below <= 1.0 + 1e-6,
                        "eta {eta} size {size} {shape:?}: {below}"
                    );
                    assert!(
                        above > 1.0 + 1e-2,
                        "eta {eta} size {size} {shape:?}: {above}"
                    );
                }
            }
        }
        assert_eq!(element_limit(&[[0.0; 2]; 3], lame(), 4078.0, RHO), 0.0);
    }

    /// Without damping the limit is 2/ω: 0.843 h_min/c_p for the equilateral triangle, 0.929 for
    /// the right isosceles one (the old h_min/c_p estimate was above both).
    #[test]
    fn undamped_limit_against_the_wave_speed_estimate() {
        let cp = (lame().p_modulus() / RHO).sqrt();
        let equi = [[0.0, 0.0], [1.0, 0.0], [0.5, 3f64.sqrt() / 2.0]];
        let r = element_limit(&equi, lame(), 0.0, RHO) / ((3f64.sqrt() / 2.0) / cp);
        assert!((r - 0.8433).abs() < 1e-3, "{r}");
        let right = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let r = element_limit(&right, lame(), 0.0, RHO) / (std::f64::consts::FRAC_1_SQRT_2 / cp);
        assert!((r - 0.9290).abs() < 1e-3, "{r}");
    }

    #[test]
    fn symmetric_3x3_largest_eigenvalue() {
        use nalgebra::Matrix3;
        let cases = [
            [2.0, 3.0, 1.0, 0.0, 0.0, 0.0],
            [4.0, 1.0, 2.5, 0.3, -1.2, 0.7],
            [1e10, 2e10, 3e9, 5e9, -4e9, 1e9],
            [1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
        ];
        for a in cases {
            let m = Matrix3::new(a[0], a[3], a[4], a[3], a[1], a[5], a[4], a[5], a[2]);
            let want = m.symmetric_eigenvalues().max();
            let got = max_eigenvalue_sym3(a);
            assert!(
                (got - want).abs() <= 1e-12 * want.abs(),
                "{a:?}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn contact_dt_is_size_times_root_density_over_penalty() {
        assert!(
            (contact_critical_dt(0.004, 2180.0, 20e9) - 0.004 * (2180.0f64 / 20e9).sqrt()).abs()
                < 1e-20
        );
    }
}
