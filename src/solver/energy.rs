//! Energy terms for `energy.csv` (J per m of thickness). Sums run serially in a fixed order.
//!
//! Balance: kinetic + strain + contact + dissipated − work = constant (the initial total), where
//! contact is the normal potential $p_n∫_Ω(φ_a+φ_b)\,dA$ of every overlap plus the elastic energy
//! stored in the tangential springs. With `[fracture]`, strain includes the joints' elastic
//! energy and dissipated their fracture energy (and what a joint still stored when it broke).

use super::{Modes, Solver};
use crate::contact as potential;
use crate::fem::element;

/// ½ Σ m v² over the free nodes.
pub fn kinetic(s: &Solver) -> f64 {
    let m = &s.model;
    s.derived
        .free_nodes
        .iter()
        .map(|&n| {
            let (v, mass) = (m.v[n as usize], m.mass[n as usize]);
            0.5 * mass * (v[0] * v[0] + v[1] * v[1])
        })
        .sum()
}

/// Σ A₀ψ over the free bodies' triangles, plus the elastic energy of the intact joints
/// ([`crate::fracture::joint_energy`] under the joint law of `modes`; their fracture energy is
/// in `dissipated`).
pub fn strain(s: &Solver, modes: Modes) -> f64 {
    let m = &s.model;
    let (Some(fr), Some(law)) = (m.fracture.as_ref(), s.joint_law(modes)) else {
        return elements(s);
    };
    let joints: f64 = fr
        .nodes
        .iter()
        .zip(&fr.state)
        .zip(&fr.body)
        .filter(|((_, st), &b)| !st.broken && !s.derived.kinematic[b as usize])
        .map(|((n, st), _)| {
            let xs = n.map(|i| m.x[i as usize]);
            crate::fracture::joint_energy(&xs, &law, st)
        })
        .sum();
    joints + elements(s)
}

fn elements(s: &Solver) -> f64 {
    let m = &s.model;
    s.derived
        .active_tris
        .iter()
        .map(|&t| {
            let t = t as usize;
            let mat = &m.materials[m.tri_mat[t] as usize];
            element::strain_energy(&m.tri_x(t), &m.inv_x0[t], m.a0[t], mat.lame)
        })
        .sum()
}

/// Normal contact potential of every candidate pair (the potential of `modes`), plus the
/// tangential springs' energy of the last step.
pub fn contact(s: &Solver, modes: Modes) -> f64 {
    let m = &s.model;
    let normal: f64 = s
        .state
        .pairs
        .iter()
        .map(|p| {
            let (a, b) = (p.a as usize, p.b as usize);
            if modes.surface_potential {
                potential::pair_energy_masked(
                    &m.tri_x(a),
                    m.potential_mask(a),
                    &m.tri_x(b),
                    m.potential_mask(b),
                    s.config.law.pn,
                )
            } else {
                potential::pair_energy(&m.tri_x(a), &m.tri_x(b), s.config.law.pn)
            }
        })
        .sum();
    let tangential: f64 = s.pair_out.iter().map(|r| r.tangential_energy).sum();
    normal + tangential
}

/// One row of energy.csv.
#[derive(Debug, Clone, Copy, Default)]
pub struct EnergyRow {
    pub kinetic: f64,
    pub strain: f64,
    pub contact: f64,
    pub work: f64,
    pub dissipated: f64,
}

impl EnergyRow {
    /// The energy terms of the solver now, under `modes`.
    pub fn of(s: &Solver, modes: Modes) -> EnergyRow {
        EnergyRow {
            kinetic: kinetic(s),
            strain: strain(s, modes),
            contact: contact(s, modes),
            work: s.state.ledger.work,
            dissipated: s.state.ledger.dissipated,
        }
    }
    /// kinetic + strain + contact + dissipated − work
    pub fn balance(&self) -> f64 {
        self.kinetic + self.strain + self.contact + self.dissipated - self.work
    }
}
