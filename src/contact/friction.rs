//! Coulomb friction with a tangential penalty (docs/theory.md §2.4, with consistent units) and the
//! complete per-pair contact kernel [`pair_forces`].
//!
//! Per ordering and per contactor edge a slip history $s$ (m) is kept. In each call, for an edge
//! with normal force $F_n = p_nLI_0 > 0$ (potential.rs):
//!
//! 1. the relative tangential velocity at the midpoint $s_m = (s_0+s_1)/2$ of the clipped contact
//!    segment, $v_t = \big((1-s_m)v_A + s_mv_B - \sum_k\lambda_k(s_m)v_{t_k}\big)\cdot\hat e$, with
//!    $\hat e = (B-A)/L$ the contactor edge's unit tangent, is integrated: $s \mathrel{+}= v_t\Delta t$;
//! 2. tangential stiffness (N/m per m of slip, per unit thickness)
//!    $$k_t = 3p_t\ell/h_t ,$$
//!    $\ell = (s_1 - s_0)L$ the clipped contact length and $h_t = 2A_t/L_k$ the target's height
//!    over its edge $k$ nearest the midpoint (smallest $\lambda_k$). This is the tangential
//!    analogue of the normal stiffness of an edge-parallel overlap: a contactor edge of length
//!    $\ell$ at depth $\delta$ parallel to target edge $k$ carries $F_n = 3p_n\delta\ell/h_k$, i.e.
//!    $dF_n/d\delta = 3p_n\ell/h_k$; replacing $p_n$ by $p_t$ and the depth by the slip gives
//!    $k_t$. Like the normal stiffness it scales with the contact length and the inverse element
//!    size, so the contact time step $h\sqrt{\rho/p}$ covers it for $p_t \le p_n$;
//!
//!    With [`TangentialModel::Y2d`] the spring is instead $k_t = p_tL^2$ ($L$ the whole contactor
//!    edge, $p_t$ in Pa/m²), the stiffness Y2D / Y-Geo give their slip (docs/theory.md §2.4); the
//!    rest of the kernel is the same;
//! 3. trial force $F_t = -k_ts$ along $\hat e$ on the contactor; if $|F_t| > \mu F_n$ it is capped
//!    to $\mu F_n$ and $s = F_t/(-k_t)$ (return mapping), dissipating $\mu F_n|\Delta s_\text{plastic}|$;
//! 4. the force acts at the midpoint: contactor nodes $A$, $B$ get shares $(1-s_m, s_m)$, target
//!    nodes $-\lambda_k(s_m)$ (equal and opposite, moment-free).
//!
//! An edge with $F_n = 0$ resets its slip to 0. The energy $\tfrac12k_ts^2$ released by the reset
//! cannot be counted here (the previous step's $k_t$ is not stored); it is bounded by
//! $\tfrac12(\mu F_n)^2/k_t$ of the last contact step, which vanishes with the contact since
//! $F_n \to 0$ continuously. Likewise a change of $k_t$ at fixed slip (contact length changes,
//! nearest target edge switches) changes the stored energy without work; both are small
//! bookkeeping residuals of this history model.

use super::potential::{depth_of, edge_lengths, normal_both, EdgeHit, PairGeom, Tri};
use super::{ContactLaw, PairOutcome, TangentialModel};
use crate::geom::{dot, Vec2};

/// Result of the Coulomb return mapping for one slip history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Slide {
    /// Tangential force along the contactor edge's unit tangent (N/m), $-k_ts$ or capped.
    pub force: f64,
    /// Updated slip (m).
    pub slip: f64,
    /// $\mu F_n|\Delta s_\text{plastic}|$ (J/m).
    pub dissipated: f64,
    /// Stored $\tfrac12k_ts^2$ after the update (J/m).
    pub energy: f64,
}

/// Elastic predictor / Coulomb corrector: trial $F = -k_ts$, capped to $|F| \le$ `cap` $= \mu F_n$.
#[inline]
pub(crate) fn coulomb(slip: f64, kt: f64, cap: f64) -> Slide {
    let trial = -kt * slip;
    if trial.abs() > cap {
        let force = cap.copysign(trial);
        let s = -force / kt;
        Slide {
            force,
            slip: s,
            dissipated: cap * (slip - s).abs(),
            energy: 0.5 * kt * s * s,
        }
    } else {
        Slide {
            force: trial,
            slip,
            dissipated: 0.0,
            energy: 0.5 * kt * slip * slip,
        }
    }
}

/// Friction of one ordering, added into `fc`, `ft`; updates the three slips of its edges.
///
/// `sm_t`: the target's potential pieces as a set of barycentric indices (bit `m`: $\lambda_m$
/// enters $\varphi_t = 3\min\lambda_m$; `0b111` for the plain potential, see masked.rs); the
/// target height $h_t$ of $k_t$ is taken over the active piece's edge.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn friction_ordering(
    c: &Tri,
    vc: &[Vec2; 3],
    len_c: &[f64; 3],
    t: &Tri,
    sm_t: u8,
    vt: &[Vec2; 3],
    len_t: &[f64; 3],
    lam: &[[f64; 3]; 3],
    hits: &[EdgeHit; 3],
    law: &ContactLaw,
    dt: f64,
    slip: &mut [f64],
    fc: &mut [Vec2; 3],
    ft: &mut [Vec2; 3],
    out: &mut PairOutcome,
) {
    for i in 0..3 {
        let h = hits[i];
        let l = len_c[(i + 2) % 3];
        let f_n = law.pn * l * h.i0;
        if f_n.is_nan() || f_n <= 0.0 {
            slip[i] = 0.0;
            continue;
        }
        out.touching = true;
        let j = (i + 1) % 3;
        let sm = 0.5 * (h.s0 + h.s1);
        let wa = 1.0 - sm;
        let lm = [
            wa * lam[i][0] + sm * lam[j][0],
            wa * lam[i][1] + sm * lam[j][1],
            wa * lam[i][2] + sm * lam[j][2],
        ];
        let d = c.e[(i + 2) % 3];
        let inv_l = 1.0 / l;
        let et = [d[0] * inv_l, d[1] * inv_l];
        let vrel = [
            wa * vc[i][0] + sm * vc[j][0]
                - (lm[0] * vt[0][0] + lm[1] * vt[1][0] + lm[2] * vt[2][0]),
            wa * vc[i][1] + sm * vc[j][1]
                - (lm[0] * vt[0][1] + lm[1] * vt[1][1] + lm[2] * vt[2][1]),
        ];
        let s = slip[i] + dot(vrel, et) * dt;
        // target edge nearest to the midpoint: the smallest barycentric (among the potential's
        // pieces; ties go to the lower index)
        let mut k = sm_t.trailing_zeros() as usize;
        for q in k + 1..3 {
            if (sm_t >> q) & 1 == 1 && lm[q] < lm[k] {
                k = q;
            }
        }
        let kt = match law.model {
            // k_t = 3 p_t ℓ / h_t with h_t = 2A_t / L_k
            TangentialModel::Fdem => 3.0 * law.pt * h.len() * l * len_t[k] * t.inv_a2,
            // k_t = p_t L², the whole contactor edge (docs/theory.md §2.4)
            TangentialModel::Y2d => law.pt * l * l,
        };
        let r = coulomb(s, kt, law.mu * f_n);
        slip[i] = r.slip;
        out.dissipated += r.dissipated;
        out.tangential_energy += r.energy;
        let f = [r.force * et[0], r.force * et[1]];
        fc[i][0] += wa * f[0];
        fc[i][1] += wa * f[1];
        fc[j][0] += sm * f[0];
        fc[j][1] += sm * f[1];
        for (q, fq) in ft.iter_mut().enumerate() {
            fq[0] -= lm[q] * f[0];
            fq[1] -= lm[q] * f[1];
        }
    }
}

/// The full contact kernel of one candidate pair: normal potential forces and Coulomb friction of
/// both orderings ($a$ as contactor on $b$, then $b$ on $a$), **added** into `fa`, `fb` (N/m).
///
/// `slip[0..3]` are the histories of `a`'s edges (`a[i] → a[i+1]`) as contactor, `slip[3..6]`
/// those of `b`'s; they are updated in place and reset to 0 for edges without normal force
/// (all six for separated pairs). `dt` is the time step used to integrate the slip.
/// Degenerate, inverted or non-finite triangles get no force.
#[allow(clippy::too_many_arguments)]
pub fn pair_forces(
    xa: &[Vec2; 3],
    va: &[Vec2; 3],
    xb: &[Vec2; 3],
    vb: &[Vec2; 3],
    law: &ContactLaw,
    dt: f64,
    slip: &mut [f64; 6],
    fa: &mut [Vec2; 3],
    fb: &mut [Vec2; 3],
) -> PairOutcome {
    let Some(g) = PairGeom::new(xa, xb) else {
        *slip = [0.0; 6];
        return PairOutcome::default();
    };
    let mut out = PairOutcome {
        potential: normal_both(&g, law.pn, fa, fb),
        ..PairOutcome::default()
    };
    let len_a = edge_lengths(&g.ta);
    let len_b = edge_lengths(&g.tb);
    let (sa, sb) = slip.split_at_mut(3);
    friction_ordering(
        &g.ta, va, &len_a, &g.tb, 0b111, vb, &len_b, &g.lab, &g.ha, law, dt, sa, fa, fb, &mut out,
    );
    friction_ordering(
        &g.tb, vb, &len_b, &g.ta, 0b111, va, &len_a, &g.lba, &g.hb, law, dt, sb, fb, fa, &mut out,
    );
    out.depth = depth_of(&g.lab, &g.tb, &len_b).max(depth_of(&g.lba, &g.ta, &len_a));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A contactor whose bottom edge (L = 0.1 m, slip s on it, nothing moving) dips δ into a
    /// large target over its whole length or over its last 70 %: the stored ½k_ts² is
    /// ½·3p_tℓ/h_t·s² (fdem, ∝ ℓ) or ½p_tL²s² (y2d, the whole edge whatever ℓ).
    #[test]
    fn the_two_springs_scale_as_documented() {
        let (len, depth, height, s) = (0.1, 1e-4, 1.0, 1e-6);
        let a = [[0.0, -depth], [len, -depth], [0.5 * len, 0.05]];
        let v = [[0.0; 2]; 3];
        for (model, pt) in [(TangentialModel::Fdem, 1e10), (TangentialModel::Y2d, 1e12)] {
            let law = ContactLaw {
                pn: 2e10,
                pt,
                mu: 1e9,
                model,
            };
            for x1 in [-0.5, 0.03] {
                let b = [[x1, -height], [1.0, 0.0], [x1, 0.0]];
                let mut slip = [s, 0.0, 0.0, 0.0, 0.0, 0.0];
                let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
                let o = pair_forces(&a, &v, &b, &v, &law, 1e-4, &mut slip, &mut fa, &mut fb);
                let kt = match model {
                    TangentialModel::Fdem => 3.0 * pt * (len - x1.max(0.0)) / height,
                    TangentialModel::Y2d => pt * len * len,
                };
                let expected = 0.5 * kt * s * s;
                assert!(
                    (o.tangential_energy - expected).abs() < 1e-9 * expected,
                    "{model:?}, x1 = {x1}: {} vs {expected}",
                    o.tangential_energy
                );
            }
        }
    }
}
