//! The critical time step of the current model (theory §5.2): the smallest of the element limit
//! (the exact stability limit of each damped lumped-mass triangle,
//! [`crate::fem::element_limit`]) over the free bodies' triangles and the contact limit
//! $h\sqrt{ρ/p_n}$ over their surface triangles; ρ includes the stage's inertial mass scaling, uniform and selective ([`super::inertia`]). With `[fracture]`, also the joint limit $2\sqrt{m/p}/\sqrt{2}$
//! over the intact joints of free bodies (m the smallest of the four nodal masses; a split node
//! lies on at most two joints, which doubles its stiffness: see
//! [`crate::fracture::joint_critical_dt`]).

use super::Solver;
use crate::fem::timestep as ts;
use crate::geom;

#[derive(Debug, Clone, Copy)]
pub struct Critical {
    pub element: f64,
    pub contact: f64,
    /// Joint limit (infinite without joints).
    pub joint: f64,
    /// Triangle that sets the element limit.
    pub element_tri: Option<u32>,
}

impl Critical {
    pub fn min(&self) -> f64 {
        self.element.min(self.contact).min(self.joint)
    }
}

pub fn critical(s: &Solver) -> Critical {
    let m = &s.model;
    let mut c = Critical {
        element: f64::INFINITY,
        contact: f64::INFINITY,
        joint: f64::INFINITY,
        element_tri: None,
    };
    if let Some(fr) = &m.fracture {
        for (j, n) in fr.nodes.iter().enumerate() {
            if fr.state[j].broken || s.kinematic[fr.body[j] as usize] {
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
    for &t in &s.active_tris {
        let (element, contact) = triangle_limits(s, t as usize);
        if element < c.element {
            c.element = element;
            c.element_tri = Some(t);
        }
        c.contact = c.contact.min(contact);
    }
    c
}

/// A triangle's element limit (damped) and contact limit (infinite off the surface), with the
/// stage's uniform mass scaling and the triangle's selective density factor.
pub fn triangle_limits(s: &Solver, t: usize) -> (f64, f64) {
    let m = &s.model;
    let mat = &m.materials[m.tri_mat[t] as usize];
    let rho = mat.density * s.mass_scale * s.tri_mass_factor.get(t).copied().unwrap_or(1.0);
    let x = m.tri_x(t);
    let h = geom::min_altitude(x[0], x[1], x[2]);
    let element = ts::element_limit(&x, mat.lame, mat.eta * s.viscosity_factor(), rho);
    let contact = if m.surface_edges[t] != 0 {
        ts::contact_critical_dt(h, rho, s.law.pn)
    } else {
        f64::INFINITY
    };
    (element, contact)
}
