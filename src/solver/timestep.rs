//! The critical time step of the current model (docs/theory.md §5.2): the smallest over the free bodies'
//! triangles of the element limit $Δt_e$ (the exact stability limit of each damped lumped-mass
//! triangle, `crate::fem::timestep::element_limit`), combined on surface triangles with the contact limit
//! $Δt_c = h\sqrt{ρ/p_n}$ as $1/\sqrt{1/Δt_e^2 + 1/Δt_c^2}$ (`combined`): a surface node feels
//! the element's stiffness and the contact's at once, and the measured limit of a triangle in
//! contact lies below both alone when they are close (0.92–0.995 × the smaller at p_n = E, the
//! `contact step` rows of `fdem verify`); ρ includes the stage's inertial mass scaling, uniform and selective (`super::inertia`). With `[fracture]`, also the joint limit $2\sqrt{m/p}/\sqrt{2}$
//! over the intact joints of free bodies (m the smallest of the four nodal masses; a split node
//! lies on at most two joints, which doubles its stiffness: see
//! `crate::fracture::joint_critical_dt`), combined on each triangle with its element and contact
//! limits in the same way: the stability map showed the plain minimum of the joint and element
//! limits unstable at 0.9 × itself (`docs/stability.md`).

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
    /// Smallest per-triangle combination (`combined`) of the two and, with `[fracture]`, of the
    /// joints on the triangle's edges.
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
    let joint_dt = joint_limits(s);
    for &t in &s.derived.active_tris {
        let (element, contact) = triangle_limits(s, t as usize);
        if element < c.element {
            c.element = element;
            c.element_tri = Some(t);
        }
        c.contact = c.contact.min(contact);
        let mut limit = combined(element, contact);
        if let Some(fr) = &m.fracture {
            // a node of the triangle feels its element, its contacts and the joints on its
            // edges at once: the same Rayleigh bound combines all three (docs/theory.md §5.2)
            let joint = fr.tri_joints[t as usize]
                .iter()
                .filter_map(|&j| joint_dt.get(j as usize).copied())
                .fold(f64::INFINITY, f64::min);
            if joint < f64::INFINITY {
                limit = combined(limit, joint);
            }
        }
        c.combined = c.combined.min(limit);
    }
    c.joint = joint_dt.iter().copied().fold(f64::INFINITY, f64::min);
    c
}

/// Each joint's limit $2\sqrt{m/p}/\sqrt2$ (`crate::fracture::joint_critical_dt`, m the smallest
/// of its four nodal masses, a split node on at most two joints); infinite for a broken joint
/// or one of a body with prescribed motion. Empty without `[fracture]`.
fn joint_limits(s: &Solver) -> Vec<f64> {
    let m = &s.model;
    let Some(fr) = &m.fracture else {
        return Vec::new();
    };
    fr.nodes
        .iter()
        .enumerate()
        .map(|(j, n)| {
            if fr.state[j].broken || s.derived.kinematic[fr.body[j] as usize] {
                return f64::INFINITY;
            }
            let mass = n
                .iter()
                .map(|&i| m.mass[i as usize])
                .fold(f64::INFINITY, f64::min);
            let h = geom::norm(geom::sub(m.x[n[1] as usize], m.x[n[0] as usize]));
            crate::fracture::joint_critical_dt(h, mass, fr.law.penalty) / std::f64::consts::SQRT_2
        })
        .collect()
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::build;

    /// A jointed block on a fixed floor: every triangle's limit combines its element, contact and
    /// joint limits, so the step lies below the plain minimum of the element–contact and joint
    /// limits, and no lower than the combination of the three global minima.
    #[test]
    fn joints_combine_with_the_element_and_the_contact() {
        let text = "[materials.rock]\ndensity = 2180.0\nyoung = 20e9\npoisson = 0.2\n\
            [[body]]\nname = \"a\"\npolygon = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.02], [0.0, 0.02]]\n\
            element_size = 0.01\n\
            [[body]]\nname = \"floor\"\npolygon = [[0.0, -0.03], [0.3, -0.03], [0.3, -0.01], \
            [0.0, -0.01]]\nmotion = \"fixed\"\nelement_size = 0.02\n[fracture]\n";
        let case = crate::case::from_text("t.toml", text).unwrap();
        let scene = crate::scene::build(&case).unwrap();
        let s = build::for_scene(&case, &scene);
        let c = critical(&s);
        let mut plain = f64::INFINITY;
        for &t in &s.derived.active_tris {
            let (e, k) = triangle_limits(&s, t as usize);
            plain = plain.min(combined(e, k));
        }
        assert!(c.joint.is_finite() && plain.is_finite());
        let old = plain.min(c.joint);
        let floor = combined(combined(c.element, c.contact), c.joint);
        assert!(c.min() < 0.99 * old, "{} vs min {}", c.min(), old);
        assert!(c.min() >= floor, "{} vs {}", c.min(), floor);
        // without [fracture] the limit is the element–contact combination, bit for bit
        let case = crate::case::from_text("t.toml", &text.replace("[fracture]\n", "")).unwrap();
        let scene = crate::scene::build(&case).unwrap();
        let s = build::for_scene(&case, &scene);
        let c = critical(&s);
        assert_eq!(c.joint, f64::INFINITY);
        assert_eq!(c.min(), c.combined);
    }
}
