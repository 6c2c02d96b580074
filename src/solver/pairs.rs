//! The contact kernel over one chunk of candidate pairs (pass 1 of a step, see step.rs).
//!
//! With the plain potential the pairs go four at a time through `contact::batch`: first the
//! quick rejects of the near pairs (boxes apart, separating axis), then the whole kernel on the
//! pairs that pass, packed four to a call (the last call of a chunk filled up with copies of its
//! first pair, whose results are dropped). Each lane computes bit for bit what the scalar kernel
//! computes for its pair, so the results do not depend on how pairs fall into lanes. The
//! surface-aware potential (settle) keeps the scalar kernel.

use super::step::PairResult;
use super::Pair;
use crate::contact::{self as potential, batch, ContactLaw, PairOutcome};
use crate::geom::Vec2;
use crate::model::Model;
use wide::f64x4 as L;

/// What one chunk of pairs hands to the serial sums: the dissipation of its touching pairs in
/// pair order and the deepest overlap. (Their nodal forces stay in the pairs' result slots; the
/// node pass gathers them through `Scratch::contact_ptr`.) Aligned to two cache lines:
/// neighbouring chunks are filled by different threads.
#[derive(Debug, Clone, Default)]
#[repr(align(128))]
pub(crate) struct PairChunk {
    pub(super) dissipated: Vec<f64>,
    pub(super) depth: f64,
    pub(super) deepest: Option<(u32, u32)>,
    /// Chunk indices of the pairs that pass the quick rejects (batched path).
    pass: Vec<u32>,
}

/// What every pair of a chunk shares: the model, which bodies are walls, the two contact laws
/// (particle–particle and with a wall), the potential and the time step.
pub(crate) struct PairPass<'a> {
    pub m: &'a Model,
    pub kinematic: &'a [bool],
    pub law: &'a ContactLaw,
    pub wall_law: &'a ContactLaw,
    pub surface: bool,
    pub dt: f64,
    /// Run the plain kernel four pairs at a time ([`LANES`]).
    pub lanes: bool,
}

/// Whether the plain kernel runs four pairs at a time: where `wide::f64x4` is one AVX register.
/// Elsewhere (a build for plain x86-64, or aarch64) four lanes are two 2-wide vectors each and
/// the scalar kernel is faster; both give the same bits.
pub(crate) const LANES: bool = cfg!(target_feature = "avx");

impl PairPass<'_> {
    /// The law of the pair: the wall friction when either triangle is on a kinematic body.
    #[inline]
    fn law_of(&self, p: &Pair) -> &ContactLaw {
        let m = self.m;
        let wall = self.kinematic[m.tri_body[p.a as usize] as usize]
            || self.kinematic[m.tri_body[p.b as usize] as usize];
        if wall {
            self.wall_law
        } else {
            self.law
        }
    }

    /// The contact kernel of every pair of a chunk, results in `outs` (same order), slips
    /// updated in `ps`, the touching pairs' dissipation and overlap in `pc`. Pairs not `near` are
    /// not touched: their slot holds the separated pair's result since the detection (see
    /// `Solver::pair_out`).
    pub(crate) fn run(&self, ps: &mut [Pair], outs: &mut [PairResult], pc: &mut PairChunk) {
        pc.begin();
        // the four-lane kernel takes one law with a friction coefficient per lane
        let (l, w) = (self.law, self.wall_law);
        let one_law = l.pn == w.pn && l.pt == w.pt && l.model == w.model;
        if self.surface || !self.lanes || !one_law {
            for (p, o) in ps.iter_mut().zip(outs.iter_mut()) {
                if p.near {
                    self.scalar(p, o);
                    pc.push(p, &o.out);
                    *o = o.forces_if_touching();
                }
            }
        } else {
            self.four_at_a_time(ps, outs, pc);
        }
    }

    /// The batched path of [`PairPass::run`] (module docs).
    fn four_at_a_time(&self, ps: &mut [Pair], outs: &mut [PairResult], pc: &mut PairChunk) {
        let m = self.m;
        let mut pass = std::mem::take(&mut pc.pass);
        pass.clear();
        let mut group = [0u32; 4];
        let mut n = 0;
        for i in 0..ps.len() {
            if !ps[i].near {
                continue; // its result is the separated pair's since the detection
            }
            group[n] = i as u32;
            n += 1;
            if n == 4 {
                self.rejects(ps, outs, &group, 4, &mut pass);
                n = 0;
            }
        }
        if n > 0 {
            for k in n..4 {
                group[k] = group[0];
            }
            self.rejects(ps, outs, &group, n, &mut pass);
        }
        for g in pass.chunks(4) {
            let at = |k: usize| g[if k < g.len() { k } else { 0 }] as usize;
            let idx = [at(0), at(1), at(2), at(3)];
            let p = [&ps[idx[0]], &ps[idx[1]], &ps[idx[2]], &ps[idx[3]]];
            let slip = |k: usize| L::new([p[0].slip[k], p[1].slip[k], p[2].slip[k], p[3].slip[k]]);
            let tri = |t: u32| m.tri[t as usize];
            let q = batch::Quad {
                x: &m.x,
                v: &m.v,
                na: [tri(p[0].a), tri(p[1].a), tri(p[2].a), tri(p[3].a)],
                nb: [tri(p[0].b), tri(p[1].b), tri(p[2].b), tri(p[3].b)],
                slip: [slip(0), slip(1), slip(2), slip(3), slip(4), slip(5)],
                mu: L::new([
                    self.law_of(p[0]).mu,
                    self.law_of(p[1]).mu,
                    self.law_of(p[2]).mu,
                    self.law_of(p[3]).mu,
                ]),
            };
            let r = batch::pair_forces_x4(&q, self.law, self.dt);
            for (l, &i) in idx.iter().enumerate().take(g.len()) {
                let s = &r.slip;
                ps[i].slip = [s[0][l], s[1][l], s[2][l], s[3][l], s[4][l], s[5][l]];
                pc.push(&ps[i], &r.out[l]);
                outs[i] = PairResult {
                    fa: r.fa[l],
                    fb: r.fb[l],
                    out: r.out[l],
                }
                .forces_if_touching();
            }
        }
        pc.pass = pass;
    }

    /// The quick rejects of the first `n` pairs of `group` (chunk indices; the rest copies):
    /// a rejected pair gets the separated pair's result and zero slips, the others go to `pass`.
    fn rejects(
        &self,
        ps: &mut [Pair],
        outs: &mut [PairResult],
        group: &[u32; 4],
        n: usize,
        pass: &mut Vec<u32>,
    ) {
        let m = self.m;
        let t = |k: usize, b: bool| {
            let p = &ps[group[k] as usize];
            m.tri[if b { p.b } else { p.a } as usize]
        };
        let na = [t(0, false), t(1, false), t(2, false), t(3, false)];
        let nb = [t(0, true), t(1, true), t(2, true), t(3, true)];
        let ok = batch::may_overlap_x4(&m.x, &na, &nb);
        for (l, &i) in group.iter().enumerate().take(n) {
            if (ok >> l) & 1 == 1 {
                pass.push(i);
            } else {
                ps[i as usize].slip = [0.0; 6];
                outs[i as usize] = PairResult::default();
            }
        }
    }

    /// The scalar kernel of one pair, plain or surface-aware (updates its friction history),
    /// written into its slot `r` in place (a returned `PairResult` cost a `memcpy` call per
    /// candidate pair).
    #[inline]
    fn scalar(&self, p: &mut Pair, r: &mut PairResult) {
        let m = self.m;
        let law = self.law_of(p);
        let (a, b) = (p.a as usize, p.b as usize);
        r.fa = [[0.0; 2]; 3];
        r.fb = [[0.0; 2]; 3];
        r.out = if self.surface {
            potential::pair_forces_masked(
                &m.tri_x(a),
                m.potential_mask(a),
                &m.tri_v(a),
                &m.tri_x(b),
                m.potential_mask(b),
                &m.tri_v(b),
                law,
                self.dt,
                &mut p.slip,
                &mut r.fa,
                &mut r.fb,
            )
        } else {
            potential::pair_forces(
                &m.tri_x(a),
                &m.tri_v(a),
                &m.tri_x(b),
                &m.tri_v(b),
                law,
                self.dt,
                &mut p.slip,
                &mut r.fa,
                &mut r.fb,
            )
        };
    }
}

impl PairChunk {
    /// Clears what the chunk handed on last step.
    fn begin(&mut self) {
        self.dissipated.clear();
        self.depth = 0.0;
        self.deepest = None;
    }

    /// Records pair `p`'s dissipation and overlap when it touches; pairs come in pair order.
    #[inline]
    fn push(&mut self, p: &Pair, out: &PairOutcome) {
        if !out.touching {
            return;
        }
        self.dissipated.push(out.dissipated);
        if out.depth > self.depth {
            self.depth = out.depth;
            self.deepest = Some((p.a, p.b));
        }
    }
}

/// Builds the node → contact-slot lists (`Scratch::contact_ptr`, `contact_items`) of the near
/// pairs, in pair order and, within a pair, in the order of the serial scatter (node k of a,
/// then node k of b): the order in which the node pass adds the forces.
pub(crate) fn contact_lists(m: &Model, pairs: &[Pair], ptr: &mut Vec<u32>, items: &mut Vec<u32>) {
    let slots = |p: &Pair| {
        let (na, nb) = (m.tri[p.a as usize], m.tri[p.b as usize]);
        [na[0], nb[0], na[1], nb[1], na[2], nb[2]]
    };
    ptr.clear();
    ptr.resize(m.x.len() + 1, 0);
    for p in pairs.iter().filter(|p| p.near) {
        for n in slots(p) {
            ptr[n as usize + 1] += 1;
        }
    }
    for n in 0..m.x.len() {
        ptr[n + 1] += ptr[n];
    }
    items.clear();
    items.resize(ptr[m.x.len()] as usize, 0);
    let mut cursor = ptr[..m.x.len()].to_vec();
    for (i, p) in pairs.iter().enumerate().filter(|(_, p)| p.near) {
        for (s, n) in slots(p).into_iter().enumerate() {
            // slot s = 2k + b: node k of triangle a (b = 0) or b (b = 1)
            items[cursor[n as usize] as usize] = (6 * i + s) as u32;
            cursor[n as usize] += 1;
        }
    }
}

/// The force of contact slot `item` (see [`contact_lists`]): +0 unless its pair touches
/// ([`PairResult::forces_if_touching`]), so the node pass adds every slot without a branch (a
/// sum that starts at +0 never holds −0, and adding +0 leaves it unchanged).
#[inline]
pub(crate) fn slot_force(outs: &[PairResult], item: u32) -> Vec2 {
    let r = &outs[item as usize / 6];
    let s = item as usize % 6;
    if s.is_multiple_of(2) {
        r.fa[s / 2]
    } else {
        r.fb[s / 2]
    }
}
