//! Surface-aware ("masked") potential contact.
//!
//! # Why
//! With the plain potential $\varphi = 3\min(\lambda_0,\lambda_1,\lambda_2)$ every triangle's
//! potential vanishes on all three edges, including the *inner* edges it shares with other
//! triangles of its body. A contactor vertex poking into a body next to a boundary node where an
//! inner edge starts is pushed towards that inner edge from both sides (the two triangles'
//! gradients point away from their own edges): the forces cancel and the vertex is trapped at a
//! finite overlap.
//!
//! # Potential
//! Each triangle carries a boundary-edge mask: bit $k$ set means local edge $k$ (nodes
//! $k\to k+1$, opposite node $k+2$) lies on its body's outline. With $S$ the set of barycentric
//! indices of the boundary edges ($\lambda_m$ vanishes on the edge opposite node $m$),
//! $$\varphi_T(P) = 3\min_{m\in S}\lambda_m(P) .$$
//! It is zero on the boundary edges, positive inside and on the inner edges, piecewise linear
//! (1–3 pieces), and equals the plain potential for $S = \{0,1,2\}$ (mask `0b111`). Mask 0
//! (no boundary edge, not expected for a surface triangle) is treated as `0b111`. Near a boundary
//! edge it is $3\,\mathrm{dist}/h$, so an edge-parallel overlap of depth $\delta$ along a boundary
//! edge still gives $F_n = 3p\delta L/h$.
//!
//! # Forces: exactly $-\partial E/\partial x$ of $E = p_n\int_\Omega(\varphi_a+\varphi_b)\,dA$
//! One ordering, contactor $C$, target $T$, $E_t = p_n\int_{C\cap T}\varphi_t\,dA$:
//!
//! * *Contactor nodes.* $\varphi_t$ does not depend on $C$; moving $C$ moves $\partial\Omega$ only
//!   along $\partial C$: $f_{c_j} = -p_n\int_{\partial C\cap T}N_j\varphi_t n_c\,d\Gamma$, the same
//!   formula as for the plain potential with the masked $\varphi_t$ (clip to $T$, breakpoints of
//!   the lower envelope of the $|S|$ lines, trapezoid sums exact).
//! * *Target nodes.* Under a node move $\delta_k$ the target deforms affinely, a material point
//!   keeps its barycentrics, so at a fixed point $\delta\varphi_t = -\nabla\varphi_t\cdot\sum_k
//!   \lambda_k\delta_k$, and now $\partial\Omega\cap\partial T$ (where $\varphi_t\ne0$ on inner
//!   edges) moves too: $f_{t_k} = -p_n\int_{\partial T\cap C}\lambda_k\varphi_t n_t\,d\Gamma +
//!   p_n\int_\Omega\lambda_k\nabla\varphi_t\,dA$. With $\int_\Omega\nabla(\lambda_k\varphi_t) =
//!   \oint_{\partial\Omega}\lambda_k\varphi_t n$ the inner-edge terms cancel and
//!   $$f_{t_k} = p_n\int_{\partial C\cap T}\lambda_k\varphi_t n_c\,d\Gamma - E_t\nabla\lambda_k ,$$
//!   i.e. the barycentric distribution of the contactor-edge reactions minus the same dilation
//!   term $E_t\nabla\lambda_k$ as for the plain potential (potential.rs), for all three $k$.
//!
//! **Decision (the whole-boundary formula is not used).** The force
//! $-p_n\oint_{\partial\Omega}\varphi_t n = -p_n\int_\Omega\nabla\varphi_t\,dA$ differs from the
//! exact contactor force above by the inner-edge traction $p_n\int_{\partial T\cap C}\varphi_t
//! n_t\,d\Gamma$. Per pair that term is not a gradient (a target with one boundary edge and
//! $\varphi_t = 3y/h$: the area formula's force is $-3p|\Omega|/h\,\hat y$, and $|\Omega|$
//! depends on the contactor's $x$ when it straddles an inner edge: non-zero curl), so it would
//! break $f = -\partial E/\partial x$. Summed over the two triangles of a body that share the
//! inner edge it cancels whenever the body potential is continuous across that edge (both sides
//! $3\lambda$ of the same interior node, or both two-boundary-edge triangles: tent $3\min(s,1-s)$
//! on both sides), so for the trap configuration both formulations give the same total force
//! $-p_n\int_{C\cap B}\nabla\Phi_B\,dA$, which pushes the contactor out (test
//! `trap_at_inner_edge_is_gone`). Where $\Phi_B$ jumps across an inner edge (a surface triangle
//! next to an interior triangle, or next to one whose $\varphi$ differs there) the exact forces
//! contain the jump's line force, pulling towards the lower side; it is conservative.
//!
//! *Energy from the boundary.* Let $n = |S|$, $q = \frac1n\sum_{m\in S}p_m$ (node $m$, midpoint of
//! the inner edge, or centroid) and $c = 3/n$. Then $\lambda_m(q) = 1/n$ for every $m\in S$, so on
//! every piece $(P-q)\cdot\nabla\varphi_t = \varphi_t - c$ and $\nabla\cdot((P-q)\varphi_t) =
//! 3\varphi_t - c$:
//! $$\int_\Omega\varphi_t\,dA = \tfrac13\Big(\oint_{\partial\Omega}\varphi_t(P-q)\cdot n\,d\Gamma +
//! c|\Omega|\Big).$$
//! $\varphi_t = 0$ on boundary edges and $q$ lies on every inner edge line ($(P-q)\cdot n = 0$),
//! so only contactor edges contribute: $\sum((A-q)\times(B-A))I_0$. $|\Omega| =
//! \tfrac12\oint(P-q)\cdot n$ collects $\tfrac12((A-q)\times(B-A))\Delta s$ per clipped contactor
//! edge and $A_t\lambda_k(q)\Delta s_k = A_t\Delta s_k/n$ per clipped target boundary edge (inner
//! edges: 0). Hence $E_t = \frac{p_n}3\big[\sum_\text{c-edges}w(I_0 + \tfrac c2\Delta s) +
//! \frac{3A_t}{n^2}\sum_{k\in\text{bnd}}\Delta s_k\big]$; for $n = 3$ this is potential.rs's
//! formula, evaluated with the same operations, so mask `0b111` reproduces the plain kernel.
//!
//! # Friction
//! Unchanged model (friction.rs) on the contactor edges only, with $F_n = p_nLI_0$ of the masked
//! $\varphi_t$; $h_t$ of $k_t$ is the target's height over the active piece's (boundary) edge at
//! the segment midpoint. The exact normal force has no inner-edge terms, so there is nothing else
//! to add a friction to.
//!
//! # Depth
//! [`PairOutcome::depth`]: over the vertices of one triangle inside the other (all
//! $\lambda_k\ge0$), the largest distance $\min_{m\in S}\lambda_mh_m$ to the other's nearest
//! *boundary* edge; 0 when no vertex is inside.

use super::friction::friction_ordering;
use super::potential::{
    clip_integrate_lines, edge_lengths, prefilter, EdgeHit, PairGeom, Poly, Tri,
};
use super::{ContactLaw, PairOutcome};
use crate::geom::{cross, sub, Vec2};

/// Barycentric index set $S$ (bit $m$: $\lambda_m$ enters $\varphi$) of a boundary-edge mask
/// (bit $k$: edge $k\to k+1$, opposite node $k+2$); no edge → all three.
#[inline]
pub(crate) fn pieces(mask: u8) -> u8 {
    let m = mask & 7;
    let s = ((m << 2) | (m >> 1)) & 7;
    if s == 0 {
        7
    } else {
        s
    }
}

/// Stands in for the line of a non-boundary edge: never below a barycentric of a clipped point.
const NEVER_MIN: f64 = 1e30;

/// Clip an edge (target barycentrics `la`, `lb` of its ends) to the target and integrate
/// $\varphi_t = 3\min_{m\in S}\lambda_m$ exactly ($S$ = `sm`).
#[inline(always)]
pub(crate) fn clip_integrate_masked(la: &[f64; 3], lb: &[f64; 3], sm: u8) -> EdgeHit {
    if sm == 7 {
        return clip_integrate_lines(la, lb, la, lb);
    }
    let pick = |l: &[f64; 3]| [0, 1, 2].map(|k| if (sm >> k) & 1 == 1 { l[k] } else { NEVER_MIN });
    clip_integrate_lines(la, lb, &pick(la), &pick(lb))
}

/// Mask of the target's boundary edges in its own edge numbering (edge `i`: nodes `i → i+1`),
/// from the piece set.
#[inline]
fn edge_mask(sm: u8) -> u8 {
    // bary m ↔ edge (m + 1) % 3
    ((sm << 1) | (sm >> 2)) & 7
}

/// Like `PairGeom::new`, with the contactor edges integrating the masked potentials
/// (`sa`, `sb`: piece sets of `a`, `b`).
#[inline(always)]
pub(crate) fn geom_masked(xa: &[Vec2; 3], sa: u8, xb: &[Vec2; 3], sb: u8) -> Option<PairGeom> {
    let (ta, tb, lab, lba) = prefilter(xa, xb)?;
    let hits = |l: &[[f64; 3]; 3], sm: u8| {
        [
            clip_integrate_masked(&l[0], &l[1], sm),
            clip_integrate_masked(&l[1], &l[2], sm),
            clip_integrate_masked(&l[2], &l[0], sm),
        ]
    };
    Some(PairGeom {
        ta,
        tb,
        lab,
        lba,
        ha: hits(&lab, sb),
        hb: hits(&lba, sa),
    })
}

/// Normal forces of one ordering with the masked target potential (piece set `sm_t`), added into
/// `fc`, `ft`; returns $E_t$ (module docs). Arguments as `potential::normal_ordering`.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn normal_ordering_masked(
    c: &Tri,
    t: &Tri,
    sm_t: u8,
    lam: &[[f64; 3]; 3],
    hc: &[EdgeHit; 3],
    ht: &[EdgeHit; 3],
    pn: f64,
    fc: &mut [Vec2; 3],
    ft: &mut [Vec2; 3],
) -> f64 {
    // q: mean of the nodes m ∈ S; half_c = c/2 = 1.5/n; div = 2n²/3 (A_t/n² · 3 = a2 / div)
    let (q, half_c, div) = match sm_t {
        7 => (t.centroid(), 0.5, 6.0),
        1 | 2 | 4 => (t.p[sm_t.trailing_zeros() as usize], 1.5, 2.0 / 3.0),
        _ => {
            let o = (!sm_t & 7).trailing_zeros() as usize;
            let (i, j) = ((o + 1) % 3, (o + 2) % 3);
            let mid = [0.5 * (t.p[i][0] + t.p[j][0]), 0.5 * (t.p[i][1] + t.p[j][1])];
            (mid, 0.75, 8.0 / 3.0)
        }
    };
    let mut bnd = 0.0; // ∮ φ_t (P−q)·n + (c/2) ∮_{∂C∩T} (P−q)·n
    for i in 0..3 {
        let h = hc[i];
        if h.s1 <= h.s0 {
            continue;
        }
        let j = (i + 1) % 3;
        let d = c.e[(i + 2) % 3];
        let w = cross(sub(c.p[i], q), d);
        // edge exactly on a target edge line, contactor on the target's side: its piece of ∂Ω
        // is the target edge's piece (w = 0 anyway on an inner-edge line)
        let o = (i + 2) % 3;
        let on_line = (0..3).any(|k| lam[i][k] == 0.0 && lam[j][k] == 0.0 && lam[o][k] > 0.0);
        let ds = if on_line { 0.0 } else { h.len() };
        bnd += w * (h.i0 + half_c * ds);
        if h.i0 > 0.0 {
            let nin = [-d[1] * pn, d[0] * pn];
            let wa = h.i0 - h.i1;
            let fa = [nin[0] * wa, nin[1] * wa];
            let fb = [nin[0] * h.i1, nin[1] * h.i1];
            fc[i][0] += fa[0];
            fc[i][1] += fa[1];
            fc[j][0] += fb[0];
            fc[j][1] += fb[1];
            for k in 0..3 {
                ft[k][0] -= lam[i][k] * fa[0] + lam[j][k] * fb[0];
                ft[k][1] -= lam[i][k] * fa[1] + lam[j][k] * fb[1];
            }
        }
    }
    // clipped target boundary edges (inner edges contribute nothing: q on their lines)
    let em = edge_mask(sm_t);
    let ds_t = if em == 7 {
        ht[0].len() + ht[1].len() + ht[2].len()
    } else {
        (0..3)
            .filter(|&i| (em >> i) & 1 == 1)
            .map(|i| ht[i].len())
            .sum()
    };
    let e_t = pn / 3.0 * (bnd + t.a2 / div * ds_t);
    // remove the dilation part E_t ∇λ_k of the barycentric distribution (module docs)
    for (k, f) in ft.iter_mut().enumerate() {
        let gk = t.grad(k);
        f[0] -= e_t * gk[0];
        f[1] -= e_t * gk[1];
    }
    e_t
}

/// Both orderings; returns the pair energy.
#[inline]
fn normal_both_masked(
    g: &PairGeom,
    sa: u8,
    sb: u8,
    pn: f64,
    fa: &mut [Vec2; 3],
    fb: &mut [Vec2; 3],
) -> f64 {
    let e_b = normal_ordering_masked(&g.ta, &g.tb, sb, &g.lab, &g.ha, &g.hb, pn, fa, fb);
    let e_a = normal_ordering_masked(&g.tb, &g.ta, sa, &g.lba, &g.hb, &g.ha, pn, fb, fa);
    e_a + e_b
}

/// Frictionless normal forces of the masked potential (module docs), **added** into `fa`, `fb`
/// (N/m); `ma`, `mb`: boundary-edge masks (bit $k$: edge $k\to k+1$ on the outline).
/// Returns whether any force acted. Exactly $-\partial E/\partial x$ of [`pair_energy_masked`];
/// masks `0b111` give [`super::normal_forces`]. The tests' reference, as `normal_forces`.
#[cfg(test)]
pub fn normal_forces_masked(
    xa: &[Vec2; 3],
    ma: u8,
    xb: &[Vec2; 3],
    mb: u8,
    pn: f64,
    fa: &mut [Vec2; 3],
    fb: &mut [Vec2; 3],
) -> bool {
    let (sa, sb) = (pieces(ma), pieces(mb));
    match geom_masked(xa, sa, xb, sb) {
        Some(g) => {
            normal_both_masked(&g, sa, sb, pn, fa, fb);
            g.ha.iter().chain(g.hb.iter()).any(|h| h.i0 > 0.0)
        }
        None => false,
    }
}

/// Contact energy $E = p_n\int_\Omega(\varphi_a+\varphi_b)\,dA$ of the masked potentials (J per m),
/// independent of the force kernel: $\Omega$ is clipped (Sutherland–Hodgman) with each piece
/// $\{\lambda_m \le \lambda_j,\ j\in S\}$, on which $\varphi = 3\lambda_m$ is affine, and
/// integrated exactly. Not a hot path.
pub fn pair_energy_masked(xa: &[Vec2; 3], ma: u8, xb: &[Vec2; 3], mb: u8, pn: f64) -> f64 {
    let (sa, sb) = (pieces(ma), pieces(mb));
    if geom_masked(xa, sa, xb, sb).is_none() {
        return 0.0;
    }
    let o = xa[0];
    let a = xa.map(|p| sub(p, o));
    let b = xb.map(|p| sub(p, o));
    let omega = Poly::tri(&a)
        .clip(b[0], b[1])
        .clip(b[1], b[2])
        .clip(b[2], b[0]);
    if omega.n < 3 {
        return 0.0;
    }
    let mut total = 0.0;
    for (x, sm) in [(&a, sa), (&b, sb)] {
        let t = Tri::new(x);
        for m in (0..3).filter(|&m| (sm >> m) & 1 == 1) {
            let mut piece = omega;
            for j in (0..3).filter(|&j| j != m && (sm >> j) & 1 == 1) {
                piece = piece.clip_by(|p| {
                    let l = t.bary(p);
                    l[j] - l[m]
                });
            }
            total += piece.integrate(|p| 3.0 * t.bary(p)[m]);
        }
    }
    pn * total
}

/// Deepest vertex of `l` (barycentrics w.r.t. `t`) inside `t`: distance to its nearest boundary
/// edge (pieces `sm`).
#[inline]
fn depth_masked(l: &[[f64; 3]; 3], t: &Tri, len: &[f64; 3], sm: u8) -> f64 {
    let h = [t.a2 / len[0], t.a2 / len[1], t.a2 / len[2]];
    let mut best = 0.0f64;
    for lj in l {
        if lj[0] < 0.0 || lj[1] < 0.0 || lj[2] < 0.0 {
            continue;
        }
        let mut d = f64::INFINITY;
        for k in (0..3).filter(|&k| (sm >> k) & 1 == 1) {
            d = d.min(lj[k] * h[k]);
        }
        best = best.max(d);
    }
    best
}

/// The full contact kernel with surface-aware potentials: as [`super::pair_forces`] (same slip
/// layout and friction model), with `ma`, `mb` the boundary-edge masks of `a`, `b` (bit $k$: edge
/// $k\to k+1$ on the body's outline). Masks `0b111` give [`super::pair_forces`].
#[allow(clippy::too_many_arguments)]
pub fn pair_forces_masked(
    xa: &[Vec2; 3],
    ma: u8,
    va: &[Vec2; 3],
    xb: &[Vec2; 3],
    mb: u8,
    vb: &[Vec2; 3],
    law: &ContactLaw,
    dt: f64,
    slip: &mut [f64; 6],
    fa: &mut [Vec2; 3],
    fb: &mut [Vec2; 3],
) -> PairOutcome {
    let (sa, sb) = (pieces(ma), pieces(mb));
    let Some(g) = geom_masked(xa, sa, xb, sb) else {
        *slip = [0.0; 6];
        return PairOutcome::default();
    };
    let mut out = PairOutcome {
        potential: normal_both_masked(&g, sa, sb, law.pn, fa, fb),
        ..PairOutcome::default()
    };
    let len_a = edge_lengths(&g.ta);
    let len_b = edge_lengths(&g.tb);
    let (s_a, s_b) = slip.split_at_mut(3);
    friction_ordering(
        &g.ta, va, &len_a, &g.tb, sb, vb, &len_b, &g.lab, &g.ha, law, dt, s_a, fa, fb, &mut out,
    );
    friction_ordering(
        &g.tb, vb, &len_b, &g.ta, sa, va, &len_a, &g.lba, &g.hb, law, dt, s_b, fb, fa, &mut out,
    );
    out.depth =
        depth_masked(&g.lab, &g.tb, &len_b, sb).max(depth_masked(&g.lba, &g.ta, &len_a, sa));
    out
}
