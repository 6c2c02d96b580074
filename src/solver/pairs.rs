//! The contact kernel over one chunk of candidate pairs (pass 1 of a step, see step.rs).
//!
//! With the plain potential the pairs go four at a time through `contact::batch`: first the
//! quick rejects of the near pairs (boxes apart, separating axis), then the whole kernel on the
//! pairs that pass, packed four to a call (the last call of a chunk filled up with copies of its
//! first pair, whose results are dropped). Each lane computes bit for bit what the scalar kernel
//! computes for its pair, so the results do not depend on how pairs fall into lanes. The
//! surface-aware potential (settle) keeps the scalar kernel.

use super::Pair;
use crate::contact::{self as potential, batch, ContactLaw, PairOutcome};
use crate::geom::Vec2;
use crate::model::Model;
use wide::f64x4 as L;

/// Candidate pairs per work chunk of the pair pass (a fixed size, never derived from the thread
/// count).
pub(crate) const PAIR_CHUNK: usize = 256;

/// The nodal forces of one near pair, in [`Solver::pair_forces`](super::Solver) order: node
/// 0, 1, 2 of triangle a, then node 0, 1, 2 of triangle b; +0 unless the pair touches.
pub(crate) type PairForces = [Vec2; 6];

/// The near pairs of each pair chunk (the ones the kernel sees), rebuilt with the contact lists
/// after each detection: chunk `c`'s are `index[start[c]..start[c + 1]]`, their indices in the
/// chunk, ascending (`start` has one entry more than there are chunks). `start[c]` is also the
/// rank of the chunk's first near pair in `Solver::pair_forces`.
#[derive(Debug, Clone, Default)]
pub(crate) struct NearPairs {
    pub(crate) start: Vec<u32>,
    pub(crate) index: Vec<u16>,
}

impl NearPairs {
    /// The number of near pairs.
    pub(crate) fn count(&self) -> usize {
        self.start.last().map_or(0, |&n| n as usize)
    }

    /// Per chunk, in chunk order: its near-pair indices and its part of the near pairs'
    /// `forces` (the chunks' disjoint runs of `Solver::pair_forces`).
    pub(crate) fn per_chunk<'a>(
        &'a self,
        forces: &'a mut [PairForces],
    ) -> Vec<(&'a [u16], &'a mut [PairForces])> {
        let mut rest = forces;
        self.start
            .windows(2)
            .map(|w| {
                let (a, b) = (w[0] as usize, w[1] as usize);
                let (part, tail) = std::mem::take(&mut rest).split_at_mut(b - a);
                rest = tail;
                (&self.index[a..b], part)
            })
            .collect()
    }
}

/// What one chunk of pairs hands to the serial sums: the dissipation of its touching pairs in
/// pair order and the deepest overlap. (Their nodal forces go to the near pairs' dense force
/// array; the node pass gathers them through `Scratch::contact_ptr`.) Aligned to two cache
/// lines: neighbouring chunks are filled by different threads.
#[derive(Debug, Clone, Default)]
#[repr(align(128))]
pub(crate) struct PairChunk {
    pub(super) dissipated: Vec<f64>,
    pub(super) depth: f64,
    pub(super) deepest: Option<(u32, u32)>,
    /// (chunk index, index among the chunk's near pairs) of the pairs that pass the quick
    /// rejects (batched path).
    pass: Vec<[u32; 2]>,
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

    /// The contact kernel of the near pairs of a chunk (`near`: their indices in the chunk,
    /// ascending): what it saw in `outs` (the chunk's order), their nodal forces in `fs` (in
    /// the order of `near`; +0 unless touching), slips updated in `ps`, the touching pairs'
    /// dissipation and overlap in `pc`. The other pairs are not touched: their outcome is the
    /// separated pair's since the detection (see `Solver::pair_out`), and they have no forces.
    pub(crate) fn run(
        &self,
        ps: &mut [Pair],
        outs: &mut [PairOutcome],
        near: &[u16],
        fs: &mut [PairForces],
        pc: &mut PairChunk,
    ) {
        pc.begin();
        // the four-lane kernel takes one law with a friction coefficient per lane
        let (l, w) = (self.law, self.wall_law);
        let one_law = l.pn == w.pn && l.pt == w.pt && l.model == w.model;
        if self.surface || !self.lanes || !one_law {
            for (&i, f) in near.iter().zip(fs.iter_mut()) {
                let (p, o) = (&mut ps[i as usize], &mut outs[i as usize]);
                let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
                *o = self.scalar(p, &mut fa, &mut fb);
                pc.push(p, o);
                *f = touching_forces(o, &fa, &fb);
            }
        } else {
            self.four_at_a_time(ps, outs, near, fs, pc);
        }
    }

    /// The batched path of [`PairPass::run`] (module docs).
    fn four_at_a_time(
        &self,
        ps: &mut [Pair],
        outs: &mut [PairOutcome],
        near: &[u16],
        fs: &mut [PairForces],
        pc: &mut PairChunk,
    ) {
        let m = self.m;
        let mut pass = std::mem::take(&mut pc.pass);
        pass.clear();
        let mut group = [[0u32; 2]; 4];
        let mut n = 0;
        for (rank, &i) in near.iter().enumerate() {
            group[n] = [i as u32, rank as u32];
            n += 1;
            if n == 4 {
                self.rejects(ps, outs, fs, &group, 4, &mut pass);
                n = 0;
            }
        }
        if n > 0 {
            for k in n..4 {
                group[k] = group[0];
            }
            self.rejects(ps, outs, fs, &group, n, &mut pass);
        }
        for g in pass.chunks(4) {
            let at = |k: usize| g[if k < g.len() { k } else { 0 }];
            let ir = [at(0), at(1), at(2), at(3)];
            let idx = ir.map(|r| r[0] as usize);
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
            for (l, &[i, k]) in ir.iter().enumerate().take(g.len()) {
                let (i, s) = (i as usize, &r.slip);
                ps[i].slip = [s[0][l], s[1][l], s[2][l], s[3][l], s[4][l], s[5][l]];
                pc.push(&ps[i], &r.out[l]);
                outs[i] = r.out[l];
                fs[k as usize] = touching_forces(&r.out[l], &r.fa[l], &r.fb[l]);
            }
        }
        pc.pass = pass;
    }

    /// The quick rejects of the first `n` pairs of `group` ((chunk index, near index); the rest
    /// copies): a rejected pair gets the separated pair's result, no forces and zero slips, the
    /// others go to `pass`.
    fn rejects(
        &self,
        ps: &mut [Pair],
        outs: &mut [PairOutcome],
        fs: &mut [PairForces],
        group: &[[u32; 2]; 4],
        n: usize,
        pass: &mut Vec<[u32; 2]>,
    ) {
        let m = self.m;
        let t = |k: usize, b: bool| {
            let p = &ps[group[k][0] as usize];
            m.tri[if b { p.b } else { p.a } as usize]
        };
        let na = [t(0, false), t(1, false), t(2, false), t(3, false)];
        let nb = [t(0, true), t(1, true), t(2, true), t(3, true)];
        let ok = batch::may_overlap_x4(&m.x, &na, &nb);
        for (l, &[i, k]) in group.iter().enumerate().take(n) {
            if (ok >> l) & 1 == 1 {
                pass.push([i, k]);
            } else {
                ps[i as usize].slip = [0.0; 6];
                outs[i as usize] = PairOutcome::default();
                fs[k as usize] = [[0.0; 2]; 6];
            }
        }
    }

    /// The scalar kernel of one pair, plain or surface-aware (updates its friction history),
    /// adding its nodal forces to `fa`, `fb`.
    #[inline]
    fn scalar(&self, p: &mut Pair, fa: &mut [Vec2; 3], fb: &mut [Vec2; 3]) -> PairOutcome {
        let m = self.m;
        let law = self.law_of(p);
        let (a, b) = (p.a as usize, p.b as usize);
        if self.surface {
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
                fa,
                fb,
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
                fa,
                fb,
            )
        }
    }
}

/// A pair's nodal forces as the node pass adds them: +0 unless it touches (a pair that does not
/// touch can leave −0 or round-off dust in its accumulators), so every slot is added without a
/// branch (a sum that starts at +0 never holds −0, and adding +0 leaves it unchanged).
#[inline]
fn touching_forces(out: &PairOutcome, fa: &[Vec2; 3], fb: &[Vec2; 3]) -> PairForces {
    if out.touching {
        join(fa, fb)
    } else {
        [[0.0; 2]; 6]
    }
}

/// Triangle a's and b's nodal forces in [`PairForces`] order.
#[inline]
pub(crate) fn join(fa: &[Vec2; 3], fb: &[Vec2; 3]) -> PairForces {
    [fa[0], fa[1], fa[2], fb[0], fb[1], fb[2]]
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
/// then node k of b): the order in which the node pass adds the forces. Item `6r + 3b + k` is
/// node `k` of triangle a (`b` = 0) or b (`b` = 1) of the `r`-th near pair, i.e. an index into
/// the flattened near-pair forces. Also the near pairs of each pair chunk ([`NearPairs`]).
pub(crate) fn contact_lists(
    m: &Model,
    pairs: &[Pair],
    ptr: &mut Vec<u32>,
    items: &mut Vec<u32>,
    near: &mut NearPairs,
) {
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
    near.start.clear();
    near.start.push(0);
    near.index.clear();
    let mut rank = 0u32;
    for (i, p) in pairs.iter().enumerate() {
        if p.near {
            near.index.push((i % PAIR_CHUNK) as u16);
            for (s, n) in slots(p).into_iter().enumerate() {
                // slot s = 2k + b: node k of triangle a (b = 0) or b (b = 1)
                items[cursor[n as usize] as usize] = 6 * rank + (3 * (s % 2) + s / 2) as u32;
                cursor[n as usize] += 1;
            }
            rank += 1;
        }
        if (i + 1) % PAIR_CHUNK == 0 || i + 1 == pairs.len() {
            near.start.push(rank);
        }
    }
}
