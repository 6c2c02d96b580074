//! The critical time step of the current model (theory §5.2): the smallest of the element limit
//! $h_{min}/c_p$ (reduced for viscous damping by $\sqrt{1+ξ^2}-ξ$) over the free bodies'
//! triangles and the contact limit $h\sqrt{ρ/p_n}$ over their surface triangles; ρ includes the
//! stage's inertial mass scaling.

use super::Solver;
use crate::fem::timestep as ts;
use crate::geom;

#[derive(Debug, Clone, Copy)]
pub struct Critical {
    pub element: f64,
    pub contact: f64,
    /// Triangle that sets the element limit.
    pub element_tri: Option<u32>,
}

impl Critical {
    pub fn min(&self) -> f64 {
        self.element.min(self.contact)
    }
}

pub fn critical(s: &Solver) -> Critical {
    let m = &s.model;
    let mut c = Critical {
        element: f64::INFINITY,
        contact: f64::INFINITY,
        element_tri: None,
    };
    for &t in &s.active_tris {
        let t = t as usize;
        let mat = &m.materials[m.tri_mat[t] as usize];
        let x = m.tri_x(t);
        let h = geom::min_altitude(x[0], x[1], x[2]);
        let xi = ts::damping_ratio(mat.eta, h, mat.young, mat.density * s.mass_scale);
        let dt = ts::element_critical_dt(&x, mat.lame, mat.density * s.mass_scale)
            * ts::damped_factor(xi);
        if dt < c.element {
            c.element = dt;
            c.element_tri = Some(t as u32);
        }
        if m.surface_edges[t] != 0 {
            c.contact = c.contact.min(ts::contact_critical_dt(
                h,
                mat.density * s.mass_scale,
                s.law.pn,
            ));
        }
    }
    c
}
