//! Normal contact force from the triangle potential (docs/theory.md §2.1–2.3).
//!
//! # Potential
//! Each triangle carries $\varphi = 3\min(\lambda_0, \lambda_1, \lambda_2)$ ($\lambda_k$ its
//! barycentric coordinates): 1 at the centroid, 0 on the boundary, linear on each sub-triangle
//! (centroid + edge). The contact energy of a pair over the overlap $\Omega = T_a\cap T_b$ is
//! $$E = p_n\int_\Omega(\varphi_a + \varphi_b)\,dA = E_b + E_a ,$$
//! and the forces are exactly $-\partial E/\partial x$.
//!
//! # One ordering: contactor $C$, target $T$, energy $E_t = p_n\int_{C\cap T}\varphi_t\,dA$
//! *Contactor nodes.* Moving $C$ only moves $\Omega$'s boundary along $\partial C$, so
//! $f_{c_j} = -p_n\int_{\partial C\cap T}N_j\,\varphi_t\,n_c\,d\Gamma$ (docs/theory.md §2.1: the area
//! integral turned into a boundary integral). On contactor edge $A\to B$ (length $L$, parameter
//! $0 \le s \le 1$) the target barycentrics are affine, $\lambda_k(s) = (1-s)\lambda_k(A) + s\lambda_k(B)$.
//! The edge is clipped to $[s_0, s_1]$ where all $\lambda_k\ge 0$; between the breakpoints where
//! two $\lambda$'s are equal, $\varphi_t$ is linear, so trapezoid sums give exactly
//! $I_0 = \int\varphi_t\,ds$ and $I_1 = \int\varphi_t\,s\,ds$. The edge load $p_nLI_0$ points along
//! minus the outward normal: node $A$ gets $p_nL(I_0 - I_1)$, node $B$ gets $p_nLI_1$.
//!
//! *Target nodes.* The reaction of each nodal share is applied to the target with the barycentric
//! weights $\lambda_k$ of the point where it acts (contactor node $A$ or $B$; $\lambda$ affine, so
//! this is the exact distribution of the edge load $\int\lambda_k\varphi_t n_c\,d\Gamma$; $\lambda$
//! may be negative there). That alone is what Y2D does (docs/theory.md §2.3 step 7), but it is **not**
//! $-\partial E_t/\partial x_t$: moving target node $k$ changes $\varphi_t$ at a fixed point by
//! $-\lambda_k\nabla\varphi_t\cdot\delta$, so the exact force is
//! $f_{t_k} = p_n\int_\Omega\lambda_k\nabla\varphi_t\,dA$, while by the divergence theorem the
//! barycentric distribution gives $p_n\int_\Omega\nabla(\lambda_k\varphi_t)\,dA =
//! f_{t_k} + E_t\nabla\lambda_k$. The difference $E_t\nabla\lambda_k = E_t\,\partial\ln A_t/\partial x_{t_k}$
//! is a self-equilibrated "dilation" load (zero force, zero moment) that does work whenever the
//! target's area changes during contact. fdem subtracts it, so the normal forces are exactly
//! conservative (the finite-difference test checks $f = -\partial E/\partial x$).
//!
//! *Energy from the boundary.* On sub-triangle $m$, $\varphi_t = 3\lambda_m$ and
//! $(P-g_t)\cdot\nabla\varphi_t = \varphi_t - 1$ ($g_t$ the target's centroid), hence
//! $\nabla\cdot((P-g_t)\varphi_t) = 3\varphi_t - 1$ and
//! $$\int_\Omega\varphi_t\,dA = \tfrac13\Big(\oint_{\partial\Omega}\varphi_t (P-g_t)\cdot n\,d\Gamma + |\Omega|\Big).$$
//! $\varphi_t = 0$ on $\partial T$, and $(P - g_t)\cdot n_c$ is constant along a contactor edge,
//! so the first term is $\sum_\text{edges}\big((A-g_t)\times(B-A)\big)I_0$. The area
//! $|\Omega| = \tfrac12\oint(P-g_t)\cdot n$ collects the clipped contactor edges
//! ($\tfrac12((A-g_t)\times(B-A))\Delta s$) and the clipped target edges, on which
//! $(P-g_t)\cdot n = h/3$, i.e. $\tfrac13 A_t\Delta s$ each. Every quantity is already known from
//! the two orderings' clips, so the correction costs a few flops. (A contactor edge lying exactly
//! on a target edge line, with the contactor on the target's side, would be counted twice; it is
//! skipped, its target copy counts.)
//!
//! Both orderings ($a$ on $b$, then $b$ on $a$) are summed; quick rejects first: bounding boxes,
//! then one triangle entirely outside an edge line of the other (separating axis).

use crate::geom::{cross, dot, sub, Vec2};

/// A triangle prepared for barycentric coordinates.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Tri {
    pub p: [Vec2; 3],
    /// `e[k] = p[k+2] − p[k+1]`: the edge opposite node `k`. Edge `i` (`p[i] → p[i+1]`) is `e[(i+2)%3]`.
    pub e: [Vec2; 3],
    /// Twice the (signed) area.
    pub a2: f64,
    pub inv_a2: f64,
}

impl Tri {
    #[inline]
    pub fn new(p: &[Vec2; 3]) -> Tri {
        let e = [sub(p[2], p[1]), sub(p[0], p[2]), sub(p[1], p[0])];
        let a2 = cross(e[2], sub(p[2], p[0]));
        Tri {
            p: *p,
            e,
            a2,
            inv_a2: 1.0 / a2,
        }
    }

    /// Barycentric coordinates $\lambda_k(q) = (e_k\times(q - p_{k+1}))/(2A)$.
    #[inline]
    pub fn bary(&self, q: Vec2) -> [f64; 3] {
        [
            cross(self.e[0], sub(q, self.p[1])) * self.inv_a2,
            cross(self.e[1], sub(q, self.p[2])) * self.inv_a2,
            cross(self.e[2], sub(q, self.p[0])) * self.inv_a2,
        ]
    }

    /// $\nabla\lambda_k$ (points from edge $k$ towards node $k$, length $1/h_k$).
    #[inline]
    pub fn grad(&self, k: usize) -> Vec2 {
        [-self.e[k][1] * self.inv_a2, self.e[k][0] * self.inv_a2]
    }

    #[inline]
    pub fn centroid(&self) -> Vec2 {
        [
            (self.p[0][0] + self.p[1][0] + self.p[2][0]) / 3.0,
            (self.p[0][1] + self.p[1][1] + self.p[2][1]) / 3.0,
        ]
    }
}

/// One contactor edge clipped to the target: parameter range `[s0, s1]` and the exact integrals
/// $I_0 = \int_{s_0}^{s_1}\varphi_t\,ds$, $I_1 = \int_{s_0}^{s_1}\varphi_t\,s\,ds$. Empty: all zero.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct EdgeHit {
    pub s0: f64,
    pub s1: f64,
    pub i0: f64,
    pub i1: f64,
}

impl EdgeHit {
    #[inline]
    pub fn len(&self) -> f64 {
        self.s1 - self.s0
    }
}

/// Clip the edge with endpoint barycentrics `la`, `lb` to the target and integrate
/// $\varphi_t = 3\min_k\lambda_k$ exactly (docs/theory.md §2.3 steps 3–5).
#[inline(always)]
pub(crate) fn clip_integrate(la: &[f64; 3], lb: &[f64; 3]) -> EdgeHit {
    clip_integrate_lines(la, lb, la, lb)
}

/// [`clip_integrate`] with the clip by the barycentrics `la`, `lb` and the integrand
/// $3\min_k\ell_k(s)$ of the lines `ea`, `eb` (endpoint values): `ea = la`, `eb = lb` for the
/// plain potential; the masked potential (masked.rs) replaces the lines of non-boundary edges by
/// a large constant that is never minimal.
#[inline(always)]
pub(crate) fn clip_integrate_lines(
    la: &[f64; 3],
    lb: &[f64; 3],
    ea: &[f64; 3],
    eb: &[f64; 3],
) -> EdgeHit {
    // branch-free clip: λ_k(s) = a + s(b − a) ≥ 0; the division is only used where a and b differ
    // in sign, so 0/0 or x/0 (a = b) is never selected
    let (mut s0, mut s1) = (0.0f64, 1.0f64);
    let mut outside = false;
    for k in 0..3 {
        let (a, b) = (la[k], lb[k]);
        let t = a / (a - b);
        outside |= a < 0.0 && b < 0.0;
        s0 = if a < 0.0 { s0.max(t) } else { s0 };
        s1 = if b < 0.0 { s1.min(t) } else { s1 };
    }
    if outside || s1 <= s0 {
        return EdgeHit::default();
    }
    let (la, lb) = (ea, eb);
    let d = [lb[0] - la[0], lb[1] - la[1], lb[2] - la[2]];
    let line = |k: usize, s: f64| la[k] + s * d[k];
    let phi = |s: f64| line(0, s).min(line(1, s)).min(line(2, s)).max(0.0);
    let argmin = |s: f64| {
        let v = [line(0, s), line(1, s), line(2, s)];
        if v[0] <= v[1] && v[0] <= v[2] {
            0
        } else if v[1] <= v[2] {
            1
        } else {
            2
        }
    };
    // s where lines i and j meet, clamped to the clipped range (NaN for parallel lines → s1)
    let meet = |i: usize, j: usize| {
        let num = la[i] - la[j];
        let s = num / (num - (lb[i] - lb[j]));
        if s >= s0 {
            s.min(s1)
        } else if s < s0 {
            s0
        } else {
            s1
        }
    };
    // Lower envelope of three lines: the line minimal at both ends is minimal throughout (the
    // envelope is concave); otherwise one kink where the end lines meet, or two through the
    // third line. Values at the breakpoints are taken from the envelope itself.
    let (m0, m1) = (argmin(s0), argmin(s1));
    let (f0, f1) = (phi(s0), phi(s1));
    let (mut i0, mut i1) = (0.0, 0.0);
    let mut piece = |sa: f64, fa: f64, sb: f64, fb: f64| {
        let h = sb - sa;
        i0 += h * (fa + fb);
        i1 += h * (fa * (2.0 * sa + sb) + fb * (sa + 2.0 * sb));
    };
    if m0 == m1 {
        piece(s0, f0, s1, f1);
    } else {
        let m2 = 3 - m0 - m1;
        let sx = meet(m0, m1);
        if line(m2, sx) >= line(m0, sx) {
            let fx = phi(sx);
            piece(s0, f0, sx, fx);
            piece(sx, fx, s1, f1);
        } else {
            let (p, q) = (meet(m0, m2), meet(m2, m1));
            let (p, q) = (p.min(q), p.max(q));
            let (fp, fq) = (phi(p), phi(q));
            piece(s0, f0, p, fp);
            piece(p, fp, q, fq);
            piece(q, fq, s1, f1);
        }
    }
    // φ = 3 min λ; trapezoid ½ and the 1/6 of the first moment folded in
    EdgeHit {
        s0,
        s1,
        i0: 1.5 * i0,
        i1: 0.5 * i1,
    }
}

/// Geometry of an overlapping pair, shared by the normal and the friction parts.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PairGeom {
    pub ta: Tri,
    pub tb: Tri,
    /// `lab[j]`: barycentrics w.r.t. `b` of node `j` of `a`.
    pub lab: [[f64; 3]; 3],
    /// `lba[j]`: barycentrics w.r.t. `a` of node `j` of `b`.
    pub lba: [[f64; 3]; 3],
    /// Edges of `a` clipped to `b` (`a` as contactor).
    pub ha: [EdgeHit; 3],
    /// Edges of `b` clipped to `a`.
    pub hb: [EdgeHit; 3],
}

/// The bounding boxes of the two triangles are apart.
///
/// Plain comparisons instead of `f64::min`/`max` (whose NaN rule costs a few instructions each,
/// and this runs for every candidate pair): the same answer for all coordinates but NaN, and a
/// triangle with a NaN coordinate has a NaN area, which [`prefilter`] rejects anyway.
#[inline]
pub(crate) fn bbox_apart(xa: &[Vec2; 3], xb: &[Vec2; 3]) -> bool {
    let min = |a: f64, b: f64| if b < a { b } else { a };
    let max = |a: f64, b: f64| if b > a { b } else { a };
    let lo = |x: &[Vec2; 3], c: usize| min(min(x[0][c], x[1][c]), x[2][c]);
    let hi = |x: &[Vec2; 3], c: usize| max(max(x[0][c], x[1][c]), x[2][c]);
    hi(xa, 0) < lo(xb, 0) || hi(xb, 0) < lo(xa, 0) || hi(xa, 1) < lo(xb, 1) || hi(xb, 1) < lo(xa, 1)
}

/// `a.max(b).max(c) <= 0.0` (NaNs ignored by `max`; all three NaN: false) without `f64::max`:
/// no value above 0 and at least one at or below it.
#[inline(always)]
fn max3_le_zero(a: f64, b: f64, c: f64) -> bool {
    !(a > 0.0 || b > 0.0 || c > 0.0) && (a <= 0.0 || b <= 0.0 || c <= 0.0)
}

/// All three nodes on or outside one edge line of the target (separating axis).
#[inline]
pub(crate) fn outside_an_edge(l: &[[f64; 3]; 3]) -> bool {
    (0..3).any(|k| max3_le_zero(l[0][k], l[1][k], l[2][k]))
}

impl PairGeom {
    /// `None` when the triangles cannot overlap (rejects) or one is degenerate / inverted /
    /// not finite (such a pair gets no contact force).
    #[inline(always)]
    pub fn new(xa: &[Vec2; 3], xb: &[Vec2; 3]) -> Option<PairGeom> {
        let (ta, tb, lab, lba) = prefilter(xa, xb)?;
        let hits = |l: &[[f64; 3]; 3]| {
            [
                clip_integrate(&l[0], &l[1]),
                clip_integrate(&l[1], &l[2]),
                clip_integrate(&l[2], &l[0]),
            ]
        };
        Some(PairGeom {
            ta,
            tb,
            lab,
            lba,
            ha: hits(&lab),
            hb: hits(&lba),
        })
    }
}

/// The quick rejects shared by both potentials: boxes apart, a degenerate / inverted / non-finite
/// triangle, or all of one triangle outside an edge line of the other. Otherwise the two triangles
/// and each one's node barycentrics with respect to the other.
#[inline(always)]
#[allow(clippy::type_complexity)]
pub(crate) fn prefilter(
    xa: &[Vec2; 3],
    xb: &[Vec2; 3],
) -> Option<(Tri, Tri, [[f64; 3]; 3], [[f64; 3]; 3])> {
    if bbox_apart(xa, xb) {
        return None;
    }
    let ta = Tri::new(xa);
    let tb = Tri::new(xb);
    let ok = |t: &Tri| t.a2 > 0.0 && t.inv_a2 < f64::INFINITY;
    if !(ok(&ta) && ok(&tb)) {
        return None;
    }
    let lab = [tb.bary(xa[0]), tb.bary(xa[1]), tb.bary(xa[2])];
    if outside_an_edge(&lab) {
        return None;
    }
    let lba = [ta.bary(xb[0]), ta.bary(xb[1]), ta.bary(xb[2])];
    if outside_an_edge(&lba) {
        return None;
    }
    Some((ta, tb, lab, lba))
}

/// Normal forces of one ordering (contactor `c` with target barycentrics `lam` of its nodes,
/// target `t`), added into `fc`, `ft`. `hc`: the contactor's clipped edges, `ht`: the target's
/// edges clipped to the contactor (for $|\Omega|$). Returns $E_t = p_n\int_\Omega\varphi_t\,dA$.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn normal_ordering(
    c: &Tri,
    t: &Tri,
    lam: &[[f64; 3]; 3],
    hc: &[EdgeHit; 3],
    ht: &[EdgeHit; 3],
    pn: f64,
    fc: &mut [Vec2; 3],
    ft: &mut [Vec2; 3],
) -> f64 {
    let g = t.centroid();
    let mut bnd = 0.0; // ∮ φ_t (P−g)·n + ½ ∮_{∂C∩T} (P−g)·n
    for i in 0..3 {
        let h = hc[i];
        if h.s1 <= h.s0 {
            continue;
        }
        let j = (i + 1) % 3;
        let d = c.e[(i + 2) % 3];
        let w = cross(sub(c.p[i], g), d);
        // edge exactly on a target edge line with the contactor on the target's side: its
        // piece of ∂Ω is the target edge's piece, counted below
        let o = (i + 2) % 3;
        let on_line = (0..3).any(|k| lam[i][k] == 0.0 && lam[j][k] == 0.0 && lam[o][k] > 0.0);
        let ds = if on_line { 0.0 } else { h.len() };
        bnd += w * (h.i0 + 0.5 * ds);
        if h.i0 > 0.0 {
            // p × inward normal × L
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
    let ds_t = ht[0].len() + ht[1].len() + ht[2].len();
    let e_t = pn / 3.0 * (bnd + t.a2 / 6.0 * ds_t);
    // remove the dilation part E_t ∇λ_k of the barycentric distribution (module docs)
    for (k, f) in ft.iter_mut().enumerate() {
        let gk = t.grad(k);
        f[0] -= e_t * gk[0];
        f[1] -= e_t * gk[1];
    }
    e_t
}

/// Both orderings' normal forces; returns the pair energy.
#[inline]
pub(crate) fn normal_both(g: &PairGeom, pn: f64, fa: &mut [Vec2; 3], fb: &mut [Vec2; 3]) -> f64 {
    let e_b = normal_ordering(&g.ta, &g.tb, &g.lab, &g.ha, &g.hb, pn, fa, fb);
    let e_a = normal_ordering(&g.tb, &g.ta, &g.lba, &g.hb, &g.ha, pn, fb, fa);
    e_a + e_b
}

/// Frictionless normal contact forces of both orderings, **added** into `fa`, `fb` (N/m).
/// Returns whether any force acted (some clipped edge with $\int\varphi\,ds > 0$).
///
/// These forces are exactly $-\partial E/\partial x$ of [`pair_energy`] (module docs). The
/// tests' reference: the solver runs the friction kernel, which includes them.
#[cfg(test)]
pub fn normal_forces(
    xa: &[Vec2; 3],
    xb: &[Vec2; 3],
    pn: f64,
    fa: &mut [Vec2; 3],
    fb: &mut [Vec2; 3],
) -> bool {
    match PairGeom::new(xa, xb) {
        Some(g) => {
            normal_both(&g, pn, fa, fb);
            g.ha.iter().chain(g.hb.iter()).any(|h| h.i0 > 0.0)
        }
        None => false,
    }
}

// ---------------------------------------------------------------------------------------------
// Contact energy by polygon clipping (independent of the boundary-integral kernel above)

pub(crate) const MAXV: usize = 12;

#[derive(Clone, Copy)]
pub(crate) struct Poly {
    pub v: [Vec2; MAXV],
    pub n: usize,
}

impl Poly {
    pub(crate) fn tri(p: &[Vec2; 3]) -> Poly {
        let mut v = [[0.0; 2]; MAXV];
        v[..3].copy_from_slice(p);
        Poly { v, n: 3 }
    }

    /// Keep the part left of the directed line `a → b` (Sutherland–Hodgman step).
    pub(crate) fn clip(&self, a: Vec2, b: Vec2) -> Poly {
        let ab = sub(b, a);
        self.clip_by(|p: Vec2| cross(ab, sub(p, a)))
    }

    /// Keep the part where the affine function `side` is $\ge 0$ (Sutherland–Hodgman step).
    pub(crate) fn clip_by(&self, side: impl Fn(Vec2) -> f64) -> Poly {
        let mut out = Poly {
            v: [[0.0; 2]; MAXV],
            n: 0,
        };
        for i in 0..self.n {
            let p = self.v[i];
            let q = self.v[(i + 1) % self.n];
            let (sp, sq) = (side(p), side(q));
            if sp >= 0.0 && out.n < MAXV {
                out.v[out.n] = p;
                out.n += 1;
            }
            if ((sp >= 0.0) != (sq >= 0.0)) && out.n < MAXV {
                let t = sp / (sp - sq);
                out.v[out.n] = [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])];
                out.n += 1;
            }
        }
        out
    }

    /// $\int \lambda\,dA$ of an affine function given by its nodal rule `f`, by a fan of triangles.
    pub(crate) fn integrate(&self, f: impl Fn(Vec2) -> f64) -> f64 {
        let mut s = 0.0;
        for i in 1..self.n.saturating_sub(1) {
            let (p, q, r) = (self.v[0], self.v[i], self.v[i + 1]);
            let area = 0.5 * cross(sub(q, p), sub(r, p));
            s += area * (f(p) + f(q) + f(r)) / 3.0;
        }
        s
    }
}

/// Contact potential energy $E = p_n\int_\Omega(\varphi_a + \varphi_b)\,dA$ over the overlap
/// $\Omega = T_a\cap T_b$ (J per m), computed independently of the force kernel: $\Omega$ is
/// clipped (Sutherland–Hodgman) with each sub-triangle (centroid + edge $m$) of each triangle, on
/// which $\varphi = 3\lambda_m$ is affine, and integrated exactly by a fan of triangles.
/// Not a hot path (used for energy bookkeeping and in tests).
pub fn pair_energy(xa: &[Vec2; 3], xb: &[Vec2; 3], pn: f64) -> f64 {
    if PairGeom::new(xa, xb).is_none() {
        return 0.0;
    }
    // local origin for precision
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
    for x in [&a, &b] {
        let t = Tri::new(x);
        let g = t.centroid();
        for m in 0..3 {
            let (p1, p2) = (x[(m + 1) % 3], x[(m + 2) % 3]);
            let sub_poly = omega.clip(p2, g).clip(g, p1);
            total += sub_poly.integrate(|q| 3.0 * t.bary(q)[m]);
        }
    }
    pn * total
}

/// Signed distances $\lambda_k h_k$ of the barycentrics `l` w.r.t. `t` (edge lengths `len`).
#[inline]
pub(crate) fn depth_of(l: &[[f64; 3]; 3], t: &Tri, len: &[f64; 3]) -> f64 {
    // a vertex with a negative barycentric has a negative distance, which never beats 0: without
    // a vertex inside (the pure edge crossings) the heights are not needed
    if l.iter().all(|lj| lj[0] < 0.0 || lj[1] < 0.0 || lj[2] < 0.0) {
        return 0.0;
    }
    let h = [t.a2 / len[0], t.a2 / len[1], t.a2 / len[2]];
    let mut best = 0.0f64;
    for lj in l {
        best = best.max((lj[0] * h[0]).min(lj[1] * h[1]).min(lj[2] * h[2]));
    }
    best
}

/// Edge lengths `|e_k|` (edge opposite node k).
#[inline]
pub(crate) fn edge_lengths(t: &Tri) -> [f64; 3] {
    t.e.map(|e| dot(e, e).sqrt())
}
