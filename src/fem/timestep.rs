//! Critical time-step estimates for the explicit central-difference scheme (theory.md §5.2).
//!
//! The solver takes $\Delta t = \gamma \cdot \min(\Delta t_\text{element}, \Delta t_\text{contact})$
//! with a safety factor $\gamma$. Viscous damping lowers the undamped limit $2/\omega$ to
//! $(2/\omega)(\sqrt{1+\xi^2} - \xi)$ (theory.md §5.2, Book eq 5.133): multiply an estimate by
//! [`damped_factor`] of the damping ratio [`damping_ratio`] of the smallest element.

use super::Lame;
use crate::geom::{dist, tri_area, Vec2};

/// Element limit $h_\text{min}/c_p$: smallest altitude $h_\text{min} = 2A/\ell_\text{max}$ of
/// the triangle over the dilatational wave speed $c_p = \sqrt{(\lambda+2\mu)/\rho}$.
///
/// Returns 0 for a degenerate triangle (so that `min` over elements stays safe).
pub fn element_critical_dt(x0: &[Vec2; 3], lame: Lame, density: f64) -> f64 {
    let area = tri_area(x0[0], x0[1], x0[2]).abs();
    let lmax = dist(x0[0], x0[1])
        .max(dist(x0[1], x0[2]))
        .max(dist(x0[2], x0[0]));
    if lmax.is_nan() || lmax <= 0.0 {
        return 0.0;
    }
    let h_min = 2.0 * area / lmax;
    h_min / (lame.p_modulus() / density).sqrt()
}

/// Contact penalty limit $h\sqrt{\rho/p}$ (theory.md §5.2, from the contact subsystem frequency
/// $\omega = (2/h)\sqrt{p/\rho}$, Book eq 2.61), with $h$ the element size (m), $\rho$ the
/// density and $p$ the penalty (Pa).
#[inline]
pub fn contact_critical_dt(h: f64, density: f64, penalty: f64) -> f64 {
    h * (density / penalty).sqrt()
}

/// Reduction of the stable step by damping: $\sqrt{1+\xi^2} - \xi$ (1 for $\xi = 0$, about
/// $1/(2\xi)$ for large $\xi$). Evaluated as $1/(\sqrt{1+\xi^2} + \xi)$, free of cancellation.
#[inline]
pub fn damped_factor(xi: f64) -> f64 {
    1.0 / ((1.0 + xi * xi).sqrt() + xi)
}

/// Damping ratio of an element of size $h$ under the viscosity $\eta$ of the constitutive law:
/// $\xi = \eta/(2h\sqrt{E\rho})$ (theory.md §1.2(c): $\eta = 2h\sqrt{E\rho}$ damps elements of size
/// $h$ critically).
#[inline]
pub fn damping_ratio(eta: f64, h: f64, young: f64, density: f64) -> f64 {
    eta / (2.0 * h * (young * density).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn element_dt_is_smallest_altitude_over_wave_speed() {
        // right isosceles triangle, legs 1: altitudes 1, 1, 1/√2
        let x = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let l = Lame::plane_strain(20e9, 0.2);
        let rho = 2180.0;
        let cp = ((l.lambda + 2.0 * l.mu) / rho).sqrt();
        let dt = element_critical_dt(&x, l, rho);
        assert!((dt - std::f64::consts::FRAC_1_SQRT_2 / cp).abs() < 1e-15 * dt.abs().max(1.0));
        assert_eq!(element_critical_dt(&[[0.0; 2]; 3], l, rho), 0.0);
    }

    #[test]
    fn contact_dt_and_damping() {
        assert!(
            (contact_critical_dt(0.004, 2180.0, 20e9) - 0.004 * (2180.0f64 / 20e9).sqrt()).abs()
                < 1e-20
        );
        assert_eq!(damped_factor(0.0), 1.0);
        let xi: f64 = 0.3;
        assert!((damped_factor(xi) - ((1.0 + xi * xi).sqrt() - xi)).abs() < 1e-15);
        assert!((damped_factor(1e8) - 0.5e-8).abs() < 1e-20);
        // the paper's η = 4078 Pa·s is ≈ 8 % of critical for 4 mm elements (method.md §5)
        let r = damping_ratio(4078.0, 0.004, 20e9, 2180.0);
        assert!((r - 0.0772).abs() < 1e-3, "{r}");
        assert!(
            (damping_ratio(2.0 * 0.004 * (20e9f64 * 2180.0).sqrt(), 0.004, 20e9, 2180.0) - 1.0)
                .abs()
                < 1e-12
        );
    }
}
