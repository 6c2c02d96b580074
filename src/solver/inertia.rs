//! Inertial mass scaling for quasi-static stages: uniform and selective. Both lengthen the
//! critical time step of an explicit scheme by adding inertia that a quasi-static result does
//! not depend on; gravity keeps acting on the true masses, so weights stay true.
//!
//! * **Uniform** (`stage.mass_scaling` = κ): every nodal mass × κ, the step × √κ (docs/theory.md §5.2:
//!   $Δt \propto h\sqrt{ρ}$). The stage passes gravity as g/κ.
//! * **Selective** (`stage.selective_mass_scaling` = q): the stage's step is set by the triangle
//!   at quantile q of the triangles' own limits, $Δt_q$, instead of by the smallest one. Every
//!   triangle whose limit $Δt_e$ (element, damped, and contact; [`super::timestep::triangle_limits`])
//!   is below gets its density raised by $f_e = (Δt_q/Δt_e)^2$, which makes it stable at $Δt_q$:
//!   both limits grow as $\sqrt{f_e}$, the damped one faster (the damping ratio falls as
//!   $1/\sqrt{f_e}$). The extra mass $(f_e-1)\,κρA_0/3$ goes to each of the triangle's nodes.
//!   Such triangles are the fines' slivers: on the paper's sample q = 0.1 lengthens the step
//!   5.1× and adds 0.6 % to the mass (`docs/decisions.md`).

use super::timestep::triangle_limits;
use super::Solver;
use serde::{Deserialize, Serialize};

/// What selective mass scaling did to a stage (`summary.json`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Selective {
    /// The quantile asked for.
    pub quantile: f64,
    /// Triangles made heavier.
    pub triangles: usize,
    /// Added mass / true mass of the free bodies.
    pub added_mass_fraction: f64,
    /// Largest density factor given to a triangle.
    pub max_factor: f64,
}

impl Solver {
    /// The factor √κ on the materials' viscosity η under uniform mass scaling κ.
    ///
    /// With masses κM, the equation of motion κM ẍ + C ẋ + K x = f in the time τ = t/√κ reads
    /// M x'' + (C/√κ) x' + K x = f: mass scaling alone is the true-mass problem run √κ times
    /// faster *and with √κ less damping* (every element's damping ratio η/(2h√(Eρκ)) drops by √κ).
    /// Scaling η by √κ keeps the damping ratios, so that mass scaling is exactly a faster loading
    /// (the platen at V under κ is the true-mass test at V√κ; gravity keeps the true weight) and
    /// the quasi-static check on the speed covers it. On one packing of the small example κ = 16
    /// without it gave 7.6 % less modulus than true masses; with it, what remains is the rate
    /// effect of the 4× faster platen, +3.3 % ± 1.1 % over twelve packings (`docs/validation/quasi_static.md`,
    /// quasi-static check).
    pub fn viscosity_factor(&self) -> f64 {
        self.state.mass_scale.sqrt()
    }

    /// Sets the uniform inertial mass scaling κ: every nodal mass becomes κ × its true value
    /// (selective additions included), and the viscosity √κ × its own
    /// ([`Solver::viscosity_factor`]). Quasi-static stages use it to lengthen the critical time
    /// step by √κ; the caller passes gravity as g/κ so that weights stay true. Kinetic energy is
    /// then that of the scaled inertia.
    pub(crate) fn set_mass_scale(&mut self, kappa: f64) {
        let r = kappa / self.state.mass_scale;
        for m in &mut self.model.mass {
            *m *= r;
        }
        if let Some(w) = self.state.weight_mass.as_mut() {
            for m in w {
                *m *= r;
            }
        }
        self.state.mass_scale = kappa;
    }

    /// Selective mass scaling at quantile `q` of the free triangles' time-step limits (see the
    /// module doc), on top of the current uniform scaling; `q = 0` removes it. Deterministic:
    /// the limits are ordered by value, then by triangle.
    pub(crate) fn set_selective_mass(&mut self, q: f64) -> Option<Selective> {
        self.clear_selective_mass();
        if q <= 0.0 || self.derived.active_tris.is_empty() {
            return None;
        }
        let mut limits: Vec<(f64, u32)> = self
            .derived
            .active_tris
            .iter()
            .map(|&t| {
                let (e, c) = triangle_limits(self, t as usize);
                (super::timestep::combined(e, c), t)
            })
            .collect();
        limits.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let target = limits[((limits.len() - 1) as f64 * q).floor() as usize].0;
        let m = &mut self.model;
        let weight = m.mass.clone();
        let mut factor = vec![1.0; m.tri.len()];
        let (mut added, mut count, mut max_factor) = (0.0, 0, 1.0f64);
        for &(dt, t) in limits.iter().take_while(|l| l.0 < target) {
            if dt <= 0.0 {
                continue; // degenerate: the critical step reports it
            }
            let t = t as usize;
            let f = (target / dt).powi(2);
            let rho = m.materials[m.tri_mat[t] as usize].density * self.state.mass_scale;
            let extra = (f - 1.0) * rho * m.a0[t] / 3.0;
            for &n in &m.tri[t] {
                m.mass[n as usize] += extra;
            }
            factor[t] = f;
            added += 3.0 * extra;
            count += 1;
            max_factor = max_factor.max(f);
        }
        let total: f64 = self
            .derived
            .free_nodes
            .iter()
            .map(|&n| weight[n as usize])
            .sum();
        self.state.tri_mass_factor = factor;
        self.state.weight_mass = Some(weight);
        Some(Selective {
            quantile: q,
            triangles: count,
            added_mass_fraction: if total > 0.0 { added / total } else { 0.0 },
            max_factor,
        })
    }

    /// The mass of the free bodies' nodes without selective additions: κ × the true mass (the
    /// weights are this over κ times gravity).
    pub(crate) fn free_mass(&self) -> f64 {
        let w = self
            .state
            .weight_mass
            .as_deref()
            .unwrap_or(&self.model.mass);
        self.derived.free_nodes.iter().map(|&n| w[n as usize]).sum()
    }

    /// Removes selective mass scaling: the nodal masses return to (κ ×) the true ones.
    pub(crate) fn clear_selective_mass(&mut self) {
        if let Some(w) = self.state.weight_mass.take() {
            self.model.mass = w;
        }
        self.state.tri_mass_factor.clear();
    }

    /// The stage's inertia: uniform κ, then selective scaling at quantile `q` (replacing any
    /// earlier one).
    pub(crate) fn set_inertia(&mut self, kappa: f64, q: f64) -> Option<Selective> {
        self.set_mass_scale(kappa);
        self.set_selective_mass(q)
    }
}

#[cfg(test)]
mod tests;
