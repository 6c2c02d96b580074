//! The critical time step of the current model (docs/theory.md §5.2): the smallest over the free bodies'
//! triangles of the element limit $Δt_e$ (the exact stability limit of each damped lumped-mass
//! triangle, `crate::fem::timestep::element_limit`), combined on surface triangles with the contact limit
//! $Δt_c = h\sqrt{ρ/p_n}$ as $1/\sqrt{1/Δt_e^2 + 1/Δt_c^2}$ (`combined`): a surface node feels
//! the element's stiffness and the contact's at once, and the measured limit of a triangle in
//! contact lies below both alone when they are close (0.92–0.995 × the smaller at p_n = E, the
//! `contact step` rows of `fdem verify`); ρ includes the stage's inertial mass scaling, uniform and selective (`super::inertia`). With `[fracture]`, also the joint limit $2\sqrt{m/p}/\sqrt{2}$
//! over the intact joints of free bodies (m the smallest of the four nodal masses; a split node
//! lies on at most two joints, which doubles its stiffness: see
//! `crate::fracture::joint_critical_dt`).

use super::Solver;
use crate::fem::timestep as ts;
use crate::geom;

/// The critical time steps (s) of the current model, per limit (`docs/theory.md §5.2`).
#[derive(Debug, Clone, Copy)]
pub struct Critical {
    /// Smallest element limit.
    pub element: f64,
    /// Smallest contact estimate (infinite without surface triangles).
    pub contact: f64,
    /// Smallest per-triangle combination of the two (`combined`).
    pub combined: f64,
    /// Joint limit (infinite without joints).
    pub joint: f64,
    /// Triangle that sets the element limit.
    pub element_tri: Option<u32>,
}

impl Critical {
    /// The critical step: the combined element–contact limit or the joint limit.
    pub fn min(&self) -> f64 {
        self.combined.min(self.joint)
    }
}

/// The critical time steps of `s` under its current motions and mass scaling.
pub fn critical(s: &Solver) -> Critical {
    let m = &s.model;
    let mut c = Critical {
        element: f64::INFINITY,
        contact: f64::INFINITY,
        combined: f64::INFINITY,
        joint: f64::INFINITY,
        element_tri: None,
    };
    if let Some(fr) = &m.fracture {
        for (j, n) in fr.nodes.iter().enumerate() {
            if fr.state[j].broken || s.derived.kinematic[fr.body[j] as usize] {
                continue;
            }
            let mass = n
                .iter()
                .map(|&i| m.mass[i as usize])
                .fold(f64::INFINITY, f64::min);
            let h = geom::norm(geom::sub(m.x[n[1] as usize], m.x[n[0] as usize]));
            let dt = crate::fracture::joint_critical_dt(h, mass, fr.law.penalty)
                / std::f64::consts::SQRT_2;
            c.joint = c.joint.min(dt);
        }
    }
    for &t in &s.derived.active_tris {
        let (element, contact) = triangle_limits(s, t as usize);
        if element < c.element {
            c.element = element;
            c.element_tri = Some(t);
        }
        c.contact = c.contact.min(contact);
        c.combined = c.combined.min(combined(element, contact));
    }
    c
}

/// The limit of a triangle with element limit `element` and contact limit `contact`:
/// $1/\sqrt{1/Δt_e^2 + 1/Δt_c^2}$ (docs/theory.md §5.2). The highest rate of a node held by both
/// springs is at most $\sqrt{ω_e^2 + ω_c^2}$ (the Rayleigh quotient of a sum), with $ω = 2/Δt$;
/// `element` alone where `contact` is infinite, 0 where `element` is (degenerate).
pub(crate) fn combined(element: f64, contact: f64) -> f64 {
    if element <= 0.0 || contact <= 0.0 {
        return 0.0;
    }
    1.0 / (1.0 / (element * element) + 1.0 / (contact * contact)).sqrt()
}

/// A triangle's element limit (damped) and contact limit (infinite off the surface), with the
/// stage's uniform mass scaling and the triangle's selective density factor.
pub(crate) fn triangle_limits(s: &Solver, t: usize) -> (f64, f64) {
    let m = &s.model;
    let mat = &m.materials[m.tri_mat[t] as usize];
    let rho =
        mat.density * s.state.mass_scale * s.state.tri_mass_factor.get(t).copied().unwrap_or(1.0);
    let x = m.tri_x(t);
    let h = geom::min_altitude(x[0], x[1], x[2]);
    let element = ts::element_limit(&x, mat.lame, mat.eta * s.viscosity_factor(), rho);
    let contact = if m.surface_edges[t] != 0 {
        ts::contact_critical_dt(h, rho, s.config.law.pn)
    } else {
        f64::INFINITY
    };
    (element, contact)
}
