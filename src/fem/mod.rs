//! Finite-strain constant-strain triangles (CST), the deformable part of FEM/DEM.
//!
//! * `element`: reference data, Cauchy stress, nodal internal forces, strain energy and viscous
//!   power of one triangle (docs/theory.md §1).
//! * `timestep`: the exact stability limit of an element and the contact penalty estimate (docs/theory.md §5.2).
//!
//! All kernels are pure functions over small fixed arrays: no allocation, no panics.

pub(crate) mod element;
pub(crate) mod timestep;

pub use element::{internal_forces, internal_forces_x2, Inverted};

/// Lamé constants $\lambda$, $\mu$ (Pa) fed to the constitutive law of docs/theory.md §1.2(a).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Lame {
    /// First Lamé constant λ (Pa).
    pub lambda: f64,
    /// Shear modulus μ (Pa).
    pub mu: f64,
}

impl Lame {
    /// Plane strain: $\lambda = E\nu/((1+\nu)(1-2\nu))$, $\mu = E/(2(1+\nu))$ (docs/theory.md §1.2(a)).
    ///
    /// With $E = 20$ GPa, $\nu = 0.2$: $\lambda = 5.556$ GPa, $\mu = 8.333$ GPa.
    pub fn plane_strain(young: f64, poisson: f64) -> Self {
        Lame {
            lambda: young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson)),
            mu: young / (2.0 * (1.0 + poisson)),
        }
    }

    /// Plane stress: $\lambda^* = E\nu/(1-\nu^2) = 2\lambda\mu/(\lambda+2\mu)$, $\mu = E/(2(1+\nu))$
    /// (docs/theory.md §1.2): the same 2-D law with σ_zz = 0 instead of ε_zz = 0, so that
    /// uniaxial stress gives E and ν and a confined block E/(1−ν²) and K0 = ν.
    pub fn plane_stress(young: f64, poisson: f64) -> Self {
        Lame {
            lambda: young * poisson / (1.0 - poisson * poisson),
            mu: young / (2.0 * (1.0 + poisson)),
        }
    }

    /// P-wave modulus $\lambda + 2\mu$ (Pa), the stiffness behind the dilatational wave speed.
    #[inline]
    pub fn p_modulus(&self) -> f64 {
        self.lambda + 2.0 * self.mu
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_strain_lame_values() {
        let l = Lame::plane_strain(20e9, 0.2);
        assert!((l.lambda - 5.0e9 / 0.9).abs() < 1.0);
        assert!((l.mu - 20e9 / 2.4).abs() < 1.0);
    }
}
