//! The plain-potential contact kernel four pairs at a time (issue 16; docs/theory.md §2).
//!
//! [`may_overlap_x4`] is the quick reject of `potential::prefilter` (boxes apart, a degenerate
//! triangle, all of one triangle outside an edge line of the other) and [`pair_forces_x4`] the
//! whole kernel of `friction::pair_forces` (normal potential forces of both orderings, Coulomb
//! friction with its slip histories, energy, depth), each on four candidate pairs held in the
//! lanes of `wide::f64x4` vectors.
//!
//! **Bit for bit the scalar kernel.** Every lane performs exactly the IEEE operations of the
//! scalar kernel, in the same order; the scalar kernel's branches become lane selects:
//!
//! * an edge the scalar kernel skips (empty clip, no normal force) is computed anyway and its
//!   contributions are replaced by $+0$. The accumulators start at $+0$ and a sum of
//!   round-to-nearest additions is $-0$ only when every term is $-0$, so they never hold $-0$,
//!   and adding $+0$ leaves them unchanged;
//! * the lower envelope of three lines (one, two or three pieces in `clip_integrate`) always
//!   integrates three pieces between the breakpoints $s_0 \le b_1 \le b_2 \le s_1$: the missing
//!   ones have zero length (breakpoints at $s_1$) and add $+0$;
//! * `f64::min` / `f64::max` become `wide`'s `min` / `max` (NaN ignored alike). They may differ
//!   only in the sign of a zero result where both operands are zeros; such values are the ends
//!   of empty segments or envelope values on zero-length pieces, whose contributions are zero
//!   either way.
//!
//! The test `batch_is_bit_identical_to_the_scalar_kernel` checks this on random and degenerate
//! pairs; the solver's final-state hash is the same as with the scalar kernel. These are two
//! codings of one kernel: a change to the scalar one (potential.rs, friction.rs) must be made
//! here too, and the test fails until it is.
//!
//! Only AVX builds use it (`solver::pairs::LANES`): where `f64x4` is two SSE2 halves it is
//! slower than the scalar kernel with its early exits.

#![allow(clippy::needless_range_loop)] // lane code indexes several arrays by the scalar kernel's k

use super::{ContactLaw, PairOutcome, TangentialModel};
use crate::geom::Vec2;
use wide::f64x4 as L;

/// A vector of four lanes' 2-D points.
type V = [L; 2];

#[inline(always)]
fn sp(x: f64) -> L {
    L::splat(x)
}

#[inline(always)]
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1]]
}

#[inline(always)]
fn cross(a: V, b: V) -> L {
    a[0] * b[1] - a[1] * b[0]
}

#[inline(always)]
fn dot(a: V, b: V) -> L {
    a[0] * b[0] + a[1] * b[1]
}

/// Lane `l` of `m` true: `a`, else `b`.
#[inline(always)]
fn sel(m: L, a: L, b: L) -> L {
    m.select(a, b)
}

/// Lanes of `m` true: `a`, else $+0$.
#[inline(always)]
fn keep(m: L, a: L) -> L {
    m.select(a, L::ZERO)
}

/// The points `x[n[l][k]]` of four lanes' triangles (node lists `n`), read straight from the
/// node array into the lanes (building a vector from a stack array of just-written scalars
/// stalls store forwarding).
#[inline(always)]
fn gather_nodes(x: &[Vec2], n: &[[u32; 3]; 4]) -> [V; 3] {
    // explicit arrays throughout the kernel: `array::map` and `from_fn` are not always inlined
    let p = |l: usize, k: usize| x[n[l][k] as usize];
    let c = |k: usize| {
        let (a, b, c, d) = (p(0, k), p(1, k), p(2, k), p(3, k));
        [
            L::new([a[0], b[0], c[0], d[0]]),
            L::new([a[1], b[1], c[1], d[1]]),
        ]
    };
    [c(0), c(1), c(2)]
}

/// Lane `l` of four lanes' points: the inverse of the transpose in [`gather_nodes`].
#[inline(always)]
fn scatter(f: &[V; 3]) -> [[Vec2; 3]; 4] {
    let mut out = [[[0.0; 2]; 3]; 4];
    for k in 0..3 {
        let (x, y) = (f[k][0].to_array(), f[k][1].to_array());
        for l in 0..4 {
            out[l][k] = [x[l], y[l]];
        }
    }
    out
}

/// `potential::Tri`, four lanes.
#[derive(Clone, Copy)]
struct Tri4 {
    p: [V; 3],
    e: [V; 3],
    a2: L,
    inv_a2: L,
}

impl Tri4 {
    #[inline(always)]
    fn new(p: [V; 3]) -> Tri4 {
        let e = [sub(p[2], p[1]), sub(p[0], p[2]), sub(p[1], p[0])];
        let a2 = cross(e[2], sub(p[2], p[0]));
        Tri4 {
            p,
            e,
            a2,
            inv_a2: sp(1.0) / a2,
        }
    }

    #[inline(always)]
    fn bary(&self, q: V) -> [L; 3] {
        [
            cross(self.e[0], sub(q, self.p[1])) * self.inv_a2,
            cross(self.e[1], sub(q, self.p[2])) * self.inv_a2,
            cross(self.e[2], sub(q, self.p[0])) * self.inv_a2,
        ]
    }

    #[inline(always)]
    fn grad(&self, k: usize) -> V {
        [-self.e[k][1] * self.inv_a2, self.e[k][0] * self.inv_a2]
    }

    #[inline(always)]
    fn centroid(&self) -> V {
        let third = sp(3.0);
        [
            (self.p[0][0] + self.p[1][0] + self.p[2][0]) / third,
            (self.p[0][1] + self.p[1][1] + self.p[2][1]) / third,
        ]
    }

    #[inline(always)]
    fn edge_lengths(&self) -> [L; 3] {
        let e = &self.e;
        [
            dot(e[0], e[0]).sqrt(),
            dot(e[1], e[1]).sqrt(),
            dot(e[2], e[2]).sqrt(),
        ]
    }
}

/// Lanes where `potential::bbox_apart` holds.
#[inline(always)]
fn bbox_apart(xa: &[V; 3], xb: &[V; 3]) -> L {
    let min = |a: L, b: L| sel(b.simd_lt(a), b, a);
    let max = |a: L, b: L| sel(b.simd_gt(a), b, a);
    let lo = |x: &[V; 3], c: usize| min(min(x[0][c], x[1][c]), x[2][c]);
    let hi = |x: &[V; 3], c: usize| max(max(x[0][c], x[1][c]), x[2][c]);
    hi(xa, 0).simd_lt(lo(xb, 0))
        | hi(xb, 0).simd_lt(lo(xa, 0))
        | hi(xa, 1).simd_lt(lo(xb, 1))
        | hi(xb, 1).simd_lt(lo(xa, 1))
}

/// Lanes where `potential::outside_an_edge` holds.
#[inline(always)]
fn outside_an_edge(l: &[[L; 3]; 3]) -> L {
    let z = L::ZERO;
    let mut any = z.simd_ne(z);
    for k in 0..3 {
        let (a, b, c) = (l[0][k], l[1][k], l[2][k]);
        let none_above = !(a.simd_gt(z) | b.simd_gt(z) | c.simd_gt(z));
        let one_at_or_below = a.simd_le(z) | b.simd_le(z) | c.simd_le(z);
        any |= none_above & one_at_or_below;
    }
    any
}

/// Bit `l` set: the triangles of lane `l` (node lists `na[l]`, `nb[l]` into `x`) pass the quick rejects of `potential::prefilter`, i.e.
/// the scalar kernel would compute their forces (otherwise it gives no force and zero slips).
pub(crate) fn may_overlap_x4(x: &[Vec2], na: &[[u32; 3]; 4], nb: &[[u32; 3]; 4]) -> u32 {
    let (pa, pb) = (gather_nodes(x, na), gather_nodes(x, nb));
    let (ta, tb) = (Tri4::new(pa), Tri4::new(pb));
    let ok = |t: &Tri4| t.a2.simd_gt(L::ZERO) & t.inv_a2.simd_lt(sp(f64::INFINITY));
    let lab = [tb.bary(pa[0]), tb.bary(pa[1]), tb.bary(pa[2])];
    let lba = [ta.bary(pb[0]), ta.bary(pb[1]), ta.bary(pb[2])];
    let reject = bbox_apart(&pa, &pb) | !(ok(&ta) & ok(&tb)) | outside_an_edge(&lab);
    (!(reject | outside_an_edge(&lba))).to_bitmask()
}

/// `potential::EdgeHit`, four lanes.
#[derive(Clone, Copy)]
struct Hit4 {
    s0: L,
    s1: L,
    i0: L,
    i1: L,
}

impl Hit4 {
    #[inline(always)]
    fn len(&self) -> L {
        self.s1 - self.s0
    }
}

/// `potential::clip_integrate`, four lanes (module docs).
#[inline(always)]
fn clip_integrate(la: &[L; 3], lb: &[L; 3]) -> Hit4 {
    let z = L::ZERO;
    let (mut s0, mut s1) = (z, sp(1.0));
    let mut outside = z.simd_ne(z);
    for k in 0..3 {
        let (a, b) = (la[k], lb[k]);
        let t = a / (a - b);
        let (an, bn) = (a.simd_lt(z), b.simd_lt(z));
        outside |= an & bn;
        s0 = sel(an, s0.max(t), s0);
        s1 = sel(bn, s1.min(t), s1);
    }
    let empty = outside | s1.simd_le(s0);
    if empty.all() {
        return Hit4 {
            s0: z,
            s1: z,
            i0: z,
            i1: z,
        };
    }
    let d = [lb[0] - la[0], lb[1] - la[1], lb[2] - la[2]];
    let lines = |s: L| [la[0] + s * d[0], la[1] + s * d[1], la[2] + s * d[2]];
    let phi = |s: L| {
        let v = lines(s);
        v[0].min(v[1]).min(v[2]).max(z)
    };
    // the index (0., 1., 2.) of the line minimal at s, ties to the lower
    let argmin = |s: L| {
        let v = lines(s);
        let m0 = v[0].simd_le(v[1]) & v[0].simd_le(v[2]);
        sel(m0, z, sel(v[1].simd_le(v[2]), sp(1.0), sp(2.0)))
    };
    let pick = |m: L, v: &[L; 3]| sel(m.simd_eq(z), v[0], sel(m.simd_eq(sp(1.0)), v[1], v[2]));
    let line = |m: L, s: L| pick(m, &lines(s));
    let meet = |i: L, j: L| {
        let num = pick(i, la) - pick(j, la);
        let s = num / (num - (pick(i, lb) - pick(j, lb)));
        sel(s.simd_ge(s0), s.min(s1), sel(s.simd_lt(s0), s0, s1))
    };
    let (m0, m1) = (argmin(s0), argmin(s1));
    let (f0, f1) = (phi(s0), phi(s1));
    let one = m0.simd_eq(m1);
    let m2 = sp(3.0) - m0 - m1;
    // breakpoints only where some lane has them (otherwise unused: the lanes select s1)
    let sx = if one.all() { s1 } else { meet(m0, m1) };
    let two = !one & line(m2, sx).simd_ge(line(m0, sx));
    let (p, q) = if (one | two).all() {
        (s1, s1)
    } else {
        let (p, q) = (meet(m0, m2), meet(m2, m1));
        (p.min(q), p.max(q))
    };
    let b1 = sel(one, s1, sel(two, sx, p));
    let b2 = sel(one | two, s1, q);
    let (g1, g2) = (phi(b1), phi(b2));
    let (mut i0, mut i1) = (z, z);
    let two_ = sp(2.0);
    let mut piece = |sa: L, fa: L, sb: L, fb: L| {
        let h = sb - sa;
        i0 += h * (fa + fb);
        i1 += h * (fa * (two_ * sa + sb) + fb * (sa + two_ * sb));
    };
    piece(s0, f0, b1, g1);
    piece(b1, g1, b2, g2);
    piece(b2, g2, s1, f1);
    let full = !empty;
    Hit4 {
        s0: keep(full, s0),
        s1: keep(full, s1),
        i0: keep(full, sp(1.5) * i0),
        i1: keep(full, sp(0.5) * i1),
    }
}

/// The three clipped edges of a contactor with target barycentrics `l` of its nodes.
#[inline(always)]
fn hits(l: &[[L; 3]; 3]) -> [Hit4; 3] {
    [
        clip_integrate(&l[0], &l[1]),
        clip_integrate(&l[1], &l[2]),
        clip_integrate(&l[2], &l[0]),
    ]
}

/// `potential::normal_ordering`, four lanes.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn normal_ordering(
    c: &Tri4,
    t: &Tri4,
    lam: &[[L; 3]; 3],
    hc: &[Hit4; 3],
    ht: &[Hit4; 3],
    pn: f64,
    fc: &mut [V; 3],
    ft: &mut [V; 3],
) -> L {
    let z = L::ZERO;
    let g = t.centroid();
    let pnv = sp(pn);
    let mut bnd = z;
    for i in 0..3 {
        let h = hc[i];
        let valid = h.s0.simd_lt(h.s1);
        if !valid.any() {
            continue; // every lane adds +0
        }
        let j = (i + 1) % 3;
        let d = c.e[(i + 2) % 3];
        let w = cross(sub(c.p[i], g), d);
        let o = (i + 2) % 3;
        let mut on_line = z.simd_ne(z);
        for k in 0..3 {
            on_line |= lam[i][k].simd_eq(z) & lam[j][k].simd_eq(z) & lam[o][k].simd_gt(z);
        }
        let ds = sel(on_line, z, h.len());
        bnd += keep(valid, w * (h.i0 + sp(0.5) * ds));
        let force = valid & h.i0.simd_gt(z);
        let nin = [-d[1] * pnv, d[0] * pnv];
        let wa = h.i0 - h.i1;
        let fa = [nin[0] * wa, nin[1] * wa];
        let fb = [nin[0] * h.i1, nin[1] * h.i1];
        for x in 0..2 {
            fc[i][x] += keep(force, fa[x]);
            fc[j][x] += keep(force, fb[x]);
        }
        for k in 0..3 {
            for x in 0..2 {
                ft[k][x] -= keep(force, lam[i][k] * fa[x] + lam[j][k] * fb[x]);
            }
        }
    }
    let ds_t = ht[0].len() + ht[1].len() + ht[2].len();
    let e_t = sp(pn / 3.0) * (bnd + t.a2 / sp(6.0) * ds_t);
    for (k, f) in ft.iter_mut().enumerate() {
        let gk = t.grad(k);
        f[0] -= e_t * gk[0];
        f[1] -= e_t * gk[1];
    }
    e_t
}

/// `friction::coulomb`, four lanes: (force, slip, dissipated, energy).
#[inline(always)]
fn coulomb(slip: L, kt: L, cap: L) -> [L; 4] {
    let trial = -kt * slip;
    let capped = trial.abs().simd_gt(cap);
    let elastic = sp(0.5) * kt * slip * slip;
    if !capped.any() {
        return [trial, slip, L::ZERO, elastic];
    }
    let force = cap.copysign(trial);
    let s = -force / kt;
    [
        sel(capped, force, trial),
        sel(capped, s, slip),
        keep(capped, cap * (slip - s).abs()),
        sel(capped, sp(0.5) * kt * s * s, elastic),
    ]
}

/// What four pairs' kernels accumulate.
struct Out4 {
    touching: L,
    dissipated: L,
    tangential_energy: L,
}

/// `friction::friction_ordering` with the plain potential, four lanes.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn friction_ordering(
    c: &Tri4,
    vc: &[V; 3],
    len_c: &[L; 3],
    t: &Tri4,
    vt: &[V; 3],
    len_t: &[L; 3],
    lam: &[[L; 3]; 3],
    hits: &[Hit4; 3],
    law: &ContactLaw,
    mu: L,
    dt: f64,
    slip: &mut [L],
    fc: &mut [V; 3],
    ft: &mut [V; 3],
    out: &mut Out4,
) {
    let z = L::ZERO;
    for i in 0..3 {
        let h = hits[i];
        let l = len_c[(i + 2) % 3];
        let f_n = sp(law.pn) * l * h.i0;
        let active = f_n.simd_gt(z);
        if !active.any() {
            slip[i] = z; // every lane resets its slip and adds +0
            continue;
        }
        out.touching |= active;
        let j = (i + 1) % 3;
        let sm = sp(0.5) * (h.s0 + h.s1);
        let wa = sp(1.0) - sm;
        let lm = [
            wa * lam[i][0] + sm * lam[j][0],
            wa * lam[i][1] + sm * lam[j][1],
            wa * lam[i][2] + sm * lam[j][2],
        ];
        let d = c.e[(i + 2) % 3];
        let inv_l = sp(1.0) / l;
        let et = [d[0] * inv_l, d[1] * inv_l];
        let rel = |x: usize| {
            wa * vc[i][x] + sm * vc[j][x] - (lm[0] * vt[0][x] + lm[1] * vt[1][x] + lm[2] * vt[2][x])
        };
        let vrel = [rel(0), rel(1)];
        let s = slip[i] + dot(vrel, et) * sp(dt);
        // target edge nearest to the midpoint: the smallest barycentric, ties to the lower
        let c1 = lm[1].simd_lt(lm[0]);
        let lk = sel(c1, lm[1], lm[0]);
        let c2 = lm[2].simd_lt(lk);
        let len_k = sel(c2, len_t[2], sel(c1, len_t[1], len_t[0]));
        let kt = match law.model {
            TangentialModel::Fdem => sp(3.0 * law.pt) * h.len() * l * len_k * t.inv_a2,
            TangentialModel::Y2d => sp(law.pt) * l * l,
        };
        let [force, new_slip, dissipated, energy] = coulomb(s, kt, mu * f_n);
        slip[i] = keep(active, new_slip);
        out.dissipated += keep(active, dissipated);
        out.tangential_energy += keep(active, energy);
        let f = [keep(active, force * et[0]), keep(active, force * et[1])];
        for x in 0..2 {
            fc[i][x] += wa * f[x];
            fc[j][x] += sm * f[x];
        }
        for (q, fq) in ft.iter_mut().enumerate() {
            fq[0] -= lm[q] * f[0];
            fq[1] -= lm[q] * f[1];
        }
    }
}

/// `potential::depth_of`, four lanes.
#[inline(always)]
fn depth_of(l: &[[L; 3]; 3], t: &Tri4, len: &[L; 3]) -> L {
    let z = L::ZERO;
    let mut inside = z.simd_ne(z);
    for lj in l {
        inside |= !(lj[0].simd_lt(z) | lj[1].simd_lt(z) | lj[2].simd_lt(z));
    }
    if !inside.any() {
        return z;
    }
    let h = [t.a2 / len[0], t.a2 / len[1], t.a2 / len[2]];
    let mut best = z;
    for lj in l {
        best = best.max((lj[0] * h[0]).min(lj[1] * h[1]).min(lj[2] * h[2]));
    }
    keep(inside, best)
}

/// Four pairs' kernel inputs: the node arrays, each lane's two triangles (node lists), slip
/// histories by component (`friction::pair_forces` layout, `slip[k]` lane `l` = pair `l`'s
/// slip `k`) and friction coefficients.
pub(crate) struct Quad<'a> {
    pub x: &'a [Vec2],
    pub v: &'a [Vec2],
    pub na: [[u32; 3]; 4],
    pub nb: [[u32; 3]; 4],
    pub slip: [L; 6],
    pub mu: L,
}

/// Four pairs' kernel results: nodal forces of both triangles, what each kernel saw, and the
/// updated slips (layout of [`Quad::slip`]).
pub(crate) struct QuadForces {
    pub fa: [[Vec2; 3]; 4],
    pub fb: [[Vec2; 3]; 4],
    pub out: [PairOutcome; 4],
    pub slip: [[f64; 4]; 6],
}

/// `friction::pair_forces` on four pairs that pass [`may_overlap_x4`] (`law.mu` is replaced by
/// each lane's `q.mu`). Bit for bit the scalar kernel on each lane.
pub(crate) fn pair_forces_x4(q: &Quad, law: &ContactLaw, dt: f64) -> QuadForces {
    let (pa, pb) = (gather_nodes(q.x, &q.na), gather_nodes(q.x, &q.nb));
    let (va, vb) = (gather_nodes(q.v, &q.na), gather_nodes(q.v, &q.nb));
    let (ta, tb) = (Tri4::new(pa), Tri4::new(pb));
    let lab = [tb.bary(pa[0]), tb.bary(pa[1]), tb.bary(pa[2])];
    let lba = [ta.bary(pb[0]), ta.bary(pb[1]), ta.bary(pb[2])];
    let (ha, hb) = (hits(&lab), hits(&lba));
    let zv = [[L::ZERO; 2]; 3];
    let (mut fa, mut fb) = (zv, zv);
    let e_b = normal_ordering(&ta, &tb, &lab, &ha, &hb, law.pn, &mut fa, &mut fb);
    let e_a = normal_ordering(&tb, &ta, &lba, &hb, &ha, law.pn, &mut fb, &mut fa);
    let (len_a, len_b) = (ta.edge_lengths(), tb.edge_lengths());
    let mut slip = q.slip;
    let z = L::ZERO;
    let mut out = Out4 {
        touching: z.simd_ne(z),
        dissipated: z,
        tangential_energy: z,
    };
    let (sa, sb) = slip.split_at_mut(3);
    friction_ordering(
        &ta, &va, &len_a, &tb, &vb, &len_b, &lab, &ha, law, q.mu, dt, sa, &mut fa, &mut fb,
        &mut out,
    );
    friction_ordering(
        &tb, &vb, &len_b, &ta, &va, &len_a, &lba, &hb, law, q.mu, dt, sb, &mut fb, &mut fa,
        &mut out,
    );
    let depth = depth_of(&lab, &tb, &len_b).max(depth_of(&lba, &ta, &len_a));
    let potential = (e_a + e_b).to_array();
    let touching = out.touching.to_bitmask();
    let (dis, te, dep) = (
        out.dissipated.to_array(),
        out.tangential_energy.to_array(),
        depth.to_array(),
    );
    let outcome = |l: usize| PairOutcome {
        touching: (touching >> l) & 1 == 1,
        dissipated: dis[l],
        tangential_energy: te[l],
        depth: dep[l],
        potential: potential[l],
    };
    QuadForces {
        fa: scatter(&fa),
        fb: scatter(&fb),
        out: [outcome(0), outcome(1), outcome(2), outcome(3)],
        slip: [
            slip[0].to_array(),
            slip[1].to_array(),
            slip[2].to_array(),
            slip[3].to_array(),
            slip[4].to_array(),
            slip[5].to_array(),
        ],
    }
}
