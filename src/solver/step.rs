//! One explicit time step (see the module docs of [`crate::solver`]), in two parallel passes:
//!
//! 1. **forces** — the CST kernel of every active triangle and the contact kernel of every
//!    candidate pair, in one parallel region (`rayon::join` of the two chunked loops, so that
//!    the few pair chunks fill the gaps of the element chunks; the pairs in `pairs.rs`). Every
//!    item writes its own slot.
//! 2. **nodes** — per node chunk: the element forces are gathered (CSR, active-element order),
//!    the near pairs' forces from their dense array (CSR of the near pairs, pair order; a pair
//!    that does not touch holds +0 there, so every slot is added without a branch), and the
//!    node is integrated.
//!
//! Two fork-joins per step (plus those of a detection) and no serial scatter. Each node's force
//! is summed in exactly the order of the serial loops (element forces by ascending element, then
//! the contact forces by ascending pair, node a before node b), so results are byte-identical for
//! any thread count; work chunks are fixed sizes, never derived from the thread count.
//!
//! Every chunk is its own rayon job (`with_max_len(1)`): rayon's default splitting with two
//! threads leaves runs of several chunks that cannot be stolen, and one thread then idles while
//! the other finishes its run at the end of each pass.
//!
//! Phase times: the wall time of each pass is split between the phases it runs in proportion to
//! their busy time (summed over the chunks): element = CST kernel + gather of its forces, contact
//! = pair kernel + adding its forces, integration = the node update.

use super::pairs::{PairChunk, PAIR_CHUNK};
use super::{Pair, Solver, StepSettings};
use crate::contact::broad;
use crate::contact::PairOutcome;
use crate::fem::element;
use crate::geom::Vec2;
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Fixed work sizes of the parallel loops (never derived from the thread count).
const ELEM_CHUNK: usize = 512;
const NODE_CHUNK: usize = 512;
const JOINT_CHUNK: usize = 512;

/// Forces of one pair on the nodes of its two triangles (+0 unless it touches), and what the
/// kernel saw: the record of [`Solver::pair_results`] (the solver keeps the two apart, see
/// `Solver::pair_out` and `Solver::pair_forces`).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PairResult {
    pub fa: [Vec2; 3],
    pub fb: [Vec2; 3],
    pub out: PairOutcome,
}

impl PairResult {
    /// Every float +0 and not touching: what a detection writes (`Default`), bit for bit.
    pub fn is_blank(&self) -> bool {
        let o = &self.out;
        !o.touching
            && self
                .fa
                .iter()
                .chain(&self.fb)
                .flatten()
                .chain([&o.dissipated, &o.tangential_energy, &o.depth, &o.potential])
                .all(|x| x.to_bits() == 0)
    }
}

#[inline]
fn acc(f: &mut Vec2, g: Vec2) {
    f[0] += g[0];
    f[1] += g[1];
}

/// Splits `wall` between phases in proportion to their busy times.
fn split<const N: usize>(wall: Duration, busy: [Duration; N]) -> [Duration; N] {
    let total: f64 = busy.iter().map(|b| b.as_secs_f64()).sum();
    let mut out = [Duration::ZERO; N];
    if total > 0.0 {
        for (o, b) in out.iter_mut().zip(busy) {
            *o = wall.mul_f64(b.as_secs_f64() / total);
        }
    } else {
        out[N - 1] = wall;
    }
    out
}

impl Solver {
    /// Advances the model by one step. Errors are left in `self.inverted` (checked by the caller).
    pub fn step(&mut self, s: &StepSettings) {
        let t0 = Instant::now();
        if self.model.fracture.is_some() {
            self.joint_forces(s.modes); // a joint that breaks forces the detection below
        }
        let tj = Instant::now();
        if self.state.travel >= self.state.buffer {
            self.detect();
        }
        let t1 = Instant::now();
        let ([elem_busy, pair_busy], dissipated) = self.forces(s);
        let t2 = Instant::now();
        // the ledger takes the element then the contact dissipation before the update
        let mut pending = Some(dissipated);
        let tm = Instant::now();
        let measured = s.measure.then(|| {
            self.add_dissipation(s, pending.take().unwrap());
            let contact: f64 = self
                .pair_out
                .iter()
                .map(|r| r.potential + r.tangential_energy)
                .sum();
            (
                super::energy::strain(self, s.modes),
                contact,
                self.state.ledger,
            )
        });
        let measuring = tm.elapsed();
        let (ke, node_busy) = self.nodes(s, pending);
        if let Some((strain, contact, ledger)) = measured {
            self.last_energy = Some((
                self.state.time,
                super::energy::EnergyRow {
                    kinetic: ke,
                    strain,
                    contact,
                    work: ledger.work,
                    dissipated: ledger.dissipated,
                },
            ));
        }
        let t3 = Instant::now();
        let [e1, c1] = split(t2 - t1, [elem_busy, pair_busy]);
        let [e2, c2, i2] = split(t3 - t2 - measuring, node_busy);
        self.timers.element += e1 + e2;
        self.timers.joint += tj - t0;
        self.timers.detection += t1 - tj;
        self.timers.contact += c1 + c2;
        self.timers.integration += i2 + measuring;
        self.state.time += s.dt;
        self.state.step_count += 1;
    }

    /// Pass 1: CST internal forces of the free bodies' triangles (docs/theory.md §1) and potential contact
    /// forces with Coulomb friction of every candidate pair (docs/theory.md §2), side by side. Returns the
    /// busy time of each and the contact dissipation (not yet in the ledger).
    fn forces(&mut self, s: &StepSettings) -> ([Duration; 2], f64) {
        let n = self.derived.active_tris.len();
        self.scratch.elem_f.resize(n, [[0.0; 2]; 3]);
        self.scratch.elem_p.resize(n, 0.0);
        self.pair_out
            .resize(self.state.pairs.len(), PairOutcome::default());
        if !self.scratch.contact_fresh {
            let sc = &mut self.scratch;
            super::pairs::contact_lists(
                &self.model,
                &self.state.pairs,
                &mut sc.contact_ptr,
                &mut sc.contact_items,
                &mut sc.near,
            );
            sc.contact_fresh = true;
        }
        self.pair_forces
            .resize(self.scratch.near.count(), [[0.0; 2]; 6]);
        self.scratch.pair_chunks.resize_with(
            self.state.pairs.len().div_ceil(PAIR_CHUNK),
            PairChunk::default,
        );
        let m = &self.model;
        let track = s.track_energy;
        let eta_f = self.viscosity_factor();
        let lanes = self.lanes;
        let (active, elem_f, elem_p) = (
            &self.derived.active_tris,
            &mut self.scratch.elem_f,
            &mut self.scratch.elem_p,
        );
        let elements = || -> Vec<(Option<(u32, f64)>, Duration)> {
            active
                .par_chunks(ELEM_CHUNK)
                .zip(elem_f.par_chunks_mut(ELEM_CHUNK))
                .zip(elem_p.par_chunks_mut(ELEM_CHUNK))
                .with_max_len(1)
                .map(|((ts, fs), ps)| {
                    let t0 = Instant::now();
                    let first = element_chunk(m, track, lanes, ts, fs, ps, eta_f);
                    (first, t0.elapsed())
                })
                .collect()
        };
        let mut law = self.config.law;
        let mut wall_law = self.config.law;
        wall_law.mu = self.config.wall_mu;
        if !s.modes.friction {
            law.mu = 0.0;
            wall_law.mu = 0.0;
        }
        let pass = super::pairs::PairPass {
            m,
            kinematic: &self.derived.kinematic,
            law: &law,
            wall_law: &wall_law,
            surface: s.modes.surface_potential,
            dt: s.dt,
            lanes: self.lanes,
        };
        let (pairs, pair_out, chunks) = (
            &mut self.state.pairs,
            &mut self.pair_out,
            &mut self.scratch.pair_chunks,
        );
        let near = self.scratch.near.per_chunk(&mut self.pair_forces);
        let contacts = || -> Duration {
            pairs
                .par_chunks_mut(PAIR_CHUNK)
                .zip(pair_out.par_chunks_mut(PAIR_CHUNK))
                .zip(near)
                .zip(chunks.par_iter_mut())
                .with_max_len(1)
                .map(|(((ps, outs), (near, fs)), pc)| {
                    let t0 = Instant::now();
                    pass.run(ps, outs, near, fs, pc);
                    t0.elapsed()
                })
                .sum()
        };
        let (elems, pair_busy) = rayon::join(elements, contacts);
        self.inverted = elems.iter().find_map(|e| e.0);
        let elem_busy = elems.iter().map(|e| e.1).sum();
        // serial, in pair order (cheap: touching pairs only)
        let mut dissipated = 0.0;
        let mut depth = 0.0;
        let mut deepest = None;
        for pc in &self.scratch.pair_chunks {
            for &d in &pc.dissipated {
                dissipated += d;
            }
            if pc.depth > depth {
                depth = pc.depth;
                deepest = pc.deepest;
            }
        }
        self.max_depth = depth;
        self.max_depth_pair = deepest;
        ([elem_busy, pair_busy], dissipated)
    }

    /// Adds this step's viscous (when tracked) and then contact dissipation to the ledger.
    fn add_dissipation(&mut self, s: &StepSettings, contact: f64) {
        if s.track_energy {
            let p: f64 = self.scratch.elem_p.iter().sum();
            self.state.ledger.dissipated += p * s.dt;
        }
        self.state.ledger.dissipated += contact;
    }

    /// Joint forces (docs/theory.md §4), in fixed chunks of joints, each joint writing its own four nodal
    /// forces into `joint_f`; the node pass gathers them node by node in a fixed order, after the
    /// element forces and before the contact forces.
    /// Fracture energy goes to `dissipated`. A joint that breaks opens the contact surface
    /// (its faces become boundary edges) and forces a detection in this step.
    fn joint_forces(&mut self, modes: super::Modes) {
        let Some(law) = self.joint_law(modes) else {
            return;
        };
        let Some(fr) = self.model.fracture.as_mut() else {
            return;
        };
        let x = &self.model.x;
        let kin = &self.derived.kinematic;
        let nj = fr.nodes.len();
        self.scratch.joint_f.resize(nj, [[0.0; 2]; 4]);
        let (nodes, body) = (&fr.nodes, &fr.body);
        // per chunk: (dissipated, number newly broken)
        let parts: Vec<(f64, u32)> = fr
            .state
            .par_chunks_mut(JOINT_CHUNK)
            .zip(self.scratch.joint_f.par_chunks_mut(JOINT_CHUNK))
            .enumerate()
            .map(|(c, (sts, fs))| {
                let mut acc = (0.0, 0u32);
                for (k, (st, f)) in sts.iter_mut().zip(fs.iter_mut()).enumerate() {
                    *f = [[0.0; 2]; 4];
                    let j = c * JOINT_CHUNK + k;
                    if st.broken || kin[body[j] as usize] {
                        continue;
                    }
                    let n = nodes[j];
                    let xs = [
                        x[n[0] as usize],
                        x[n[1] as usize],
                        x[n[2] as usize],
                        x[n[3] as usize],
                    ];
                    let out = crate::fracture::joint_forces(&xs, &law, st, f);
                    acc.0 += out.dissipated;
                    acc.1 += out.newly_broken as u32;
                }
                acc
            })
            .collect();
        let mut broken = 0;
        for (d, b) in parts {
            self.state.ledger.dissipated += d;
            broken += b;
        }
        if broken > 0 {
            self.state.joints_broken += broken as u64;
            self.model.refresh_fracture();
            self.state.travel = f64::INFINITY;
        }
    }

    /// Rebuilds the candidate pairs; friction history carries over for pairs that persist.
    pub fn detect(&mut self) {
        let m = &self.model;
        let same_body = m
            .fracture
            .as_ref()
            .map(|fr| move |a: u32, b: u32| fr.same_body_contact(a, b));
        let found = broad::detect(
            &m.surface,
            |t| m.tri_x(t as usize),
            &m.tri_body,
            &self.derived.kinematic,
            self.state.buffer,
            same_body.as_ref(),
        );
        let buffer = self.state.buffer;
        let near: Vec<bool> = found
            .par_iter()
            .map(|&(a, b)| !broad::separated(&m.tri_x(a as usize), &m.tri_x(b as usize), buffer))
            .collect();
        let old = std::mem::take(&mut self.state.pairs);
        let mut pairs = Vec::with_capacity(found.len());
        let mut j = 0;
        for ((a, b), near) in found.into_iter().zip(near) {
            while j < old.len() && (old[j].a, old[j].b) < (a, b) {
                j += 1;
            }
            // a separated pair has slips 0, as the kernel would leave them
            let slip = if near && j < old.len() && (old[j].a, old[j].b) == (a, b) {
                old[j].slip
            } else {
                [0.0; 6]
            };
            pairs.push(Pair { a, b, slip, near });
        }
        self.state.pairs = pairs;
        // the step writes only the near pairs' results (see `pair_out`), and gathers them
        // through lists of the new pairs
        self.pair_out.clear();
        self.pair_forces.clear();
        self.scratch.contact_fresh = false;
        self.state.travel = 0.0;
        self.state.detections += 1;
    }

    /// Pass 2, per node chunk: gather the element forces (this also clears the forces of the step
    /// before), add the contact forces, then the central difference update; kinematic nodes keep
    /// their prescribed velocity. Returns the kinetic energy at the step's start,
    /// ½Σm((v_old+v_new)/2)², when `s.measure` is set, and the busy times of the three parts
    /// (element gather, contact forces, update). `pending`: the contact dissipation, when the
    /// ledger still lacks it and the viscous one (see [`Solver::add_dissipation`]).
    fn nodes(&mut self, s: &StepSettings, pending: Option<f64>) -> (f64, [Duration; 3]) {
        let (dt, g, measure, alpha) = (s.dt, s.gravity, s.measure, s.local_damping);
        let m = &mut self.model;
        let kin = &self.derived.kinematic;
        let body = &m.node_body;
        let mass = &m.mass;
        // gravity acts on the true masses (× κ) when selective scaling has changed `mass`
        let weight: &[f64] = self.state.weight_mass.as_deref().unwrap_or(mass);
        let (ptr, items) = (&self.derived.gather_ptr, &self.derived.gather);
        let ef = self.scratch.elem_f.as_flattened();
        let (cptr, citems) = (&self.scratch.contact_ptr, &self.scratch.contact_items);
        let cf = self.pair_forces.as_flattened();
        let joints = m
            .fracture
            .as_ref()
            .map(|fr| (&fr.gather_ptr[..], &fr.gather[..]));
        let jf = self.scratch.joint_f.as_flattened();
        let track = s.track_energy && pending.is_some();
        let elem_p = &self.scratch.elem_p;
        // the viscous dissipation is one serial sum in element order: run it beside the nodes
        let (power, parts) = rayon::join(
            || track.then(|| elem_p.iter().sum::<f64>()),
            || -> Vec<([f64; 4], [Duration; 3])> {
                m.x.par_chunks_mut(NODE_CHUNK)
                    .zip(m.v.par_chunks_mut(NODE_CHUNK))
                    .zip(m.f.par_chunks_mut(NODE_CHUNK))
                    .with_max_len(1)
                    .enumerate()
                    .map(|(c, ((xs, vs), fs))| {
                        let t0 = Instant::now();
                        let base = c * NODE_CHUNK;
                        for (k, f) in fs.iter_mut().enumerate() {
                            let n = base + k;
                            let mut sum = [0.0, 0.0];
                            for &it in &items[ptr[n] as usize..ptr[n + 1] as usize] {
                                // item 3e + k: node k of active element e
                                let g = ef[it as usize];
                                sum[0] += g[0];
                                sum[1] += g[1];
                            }
                            if let Some((jptr, jitems)) = joints {
                                let mut js = [0.0, 0.0];
                                for &it in &jitems[jptr[n] as usize..jptr[n + 1] as usize] {
                                    let g = jf[it as usize]; // 4j + k
                                    js[0] += g[0];
                                    js[1] += g[1];
                                }
                                sum[0] += js[0];
                                sum[1] += js[1];
                            }
                            *f = sum;
                        }
                        let t1 = Instant::now();
                        for (k, f) in fs.iter_mut().enumerate() {
                            let n = base + k;
                            // +0 from the pairs not touching: no branch to mispredict
                            for &it in &citems[cptr[n] as usize..cptr[n + 1] as usize] {
                                acc(f, cf[it as usize]);
                            }
                        }
                        let t2 = Instant::now();
                        let sums = integrate_chunk(
                            base, xs, vs, fs, kin, body, mass, weight, dt, g, alpha, measure,
                        );
                        let t3 = Instant::now();
                        (sums, [t1 - t0, t2 - t1, t3 - t2])
                    })
                    .collect()
            },
        );
        if let Some(p) = power {
            self.state.ledger.dissipated += p * s.dt;
        }
        if let Some(d) = pending {
            self.state.ledger.dissipated += d;
        }
        let (mut vmax2, mut ke) = (0.0f64, 0.0);
        let mut busy = [Duration::ZERO; 3];
        for (p, b) in parts {
            self.state.ledger.work += p[0];
            vmax2 = vmax2.max(p[1]);
            ke += p[2];
            self.state.ledger.dissipated += p[3];
            for (s, b) in busy.iter_mut().zip(b) {
                *s += b;
            }
        }
        // two bodies can approach each other: travel += 2 v_max Δt (docs/theory.md §3.2)
        self.state.travel += 2.0 * vmax2.sqrt() * dt;
        (ke, busy)
    }
}

/// Internal forces (and viscous power when `track`) of one chunk of active triangles, with the
/// materials' viscosity × `eta_f` (see [`crate::solver::Solver::viscosity_factor`]); the first
/// inverted element, if any (its forces are zero).
///
/// With `lanes` four elements at a time ([`element::internal_forces_x4`]), the rest (or all,
/// without) two at a time ([`element::internal_forces_x2`]), an odd last one by the scalar
/// kernel; every lane is bit for bit the scalar kernel.
#[inline]
fn element_chunk(
    m: &crate::model::Model,
    track: bool,
    lanes: bool,
    ts: &[u32],
    fs: &mut [[Vec2; 3]],
    ps: &mut [f64],
    eta_f: f64,
) -> Option<(u32, f64)> {
    let mut first = None;
    let mut note = |t: usize, j: f64| {
        if first.is_none() {
            first = Some((t as u32, j));
        }
    };
    // one lane's result: its forces and power, or zeros and a note when element `t` is inverted
    let mut store = |f: &mut [Vec2; 3], p: &mut f64, t: usize, g: [Vec2; 3], pw: f64, j: f64| {
        if element::jacobian_ok(j) {
            *f = g;
            *p = if track { pw } else { 0.0 };
        } else {
            *f = [[0.0; 2]; 3];
            *p = 0.0;
            note(t, j);
        }
    };
    // four at a time where the build has AVX ([`super::pairs::LANES`]), the rest two at a time
    let split = if lanes { ts.len() / 4 * 4 } else { 0 };
    let (ts4, ts) = ts.split_at(split);
    let (fs4, fs) = fs.split_at_mut(split);
    let (ps4, ps) = ps.split_at_mut(split);
    for ((t, f), p) in ts4
        .chunks_exact(4)
        .zip(fs4.chunks_exact_mut(4))
        .zip(ps4.chunks_exact_mut(4))
    {
        let e = [t[0] as usize, t[1] as usize, t[2] as usize, t[3] as usize];
        let mat = |k: usize| &m.materials[m.tri_mat[e[k]] as usize];
        let (g, pw, j) = element::internal_forces_x4(
            &m.x,
            &m.v,
            [m.tri[e[0]], m.tri[e[1]], m.tri[e[2]], m.tri[e[3]]],
            [
                &m.inv_x0[e[0]],
                &m.inv_x0[e[1]],
                &m.inv_x0[e[2]],
                &m.inv_x0[e[3]],
            ],
            [mat(0).lame, mat(1).lame, mat(2).lame, mat(3).lame],
            [
                mat(0).eta * eta_f,
                mat(1).eta * eta_f,
                mat(2).eta * eta_f,
                mat(3).eta * eta_f,
            ],
        );
        for k in 0..4 {
            store(&mut f[k], &mut p[k], e[k], g[k], pw[k], j[k]);
        }
    }
    let mut t2 = ts.chunks_exact(2);
    let mut f2 = fs.chunks_exact_mut(2);
    let mut p2 = ps.chunks_exact_mut(2);
    for ((t, f), p) in (&mut t2).zip(&mut f2).zip(&mut p2) {
        let (a, b) = (t[0] as usize, t[1] as usize);
        let (ma, mb) = (
            &m.materials[m.tri_mat[a] as usize],
            &m.materials[m.tri_mat[b] as usize],
        );
        let (xa, xb) = (m.tri_x(a), m.tri_x(b));
        let (va, vb) = (m.tri_v(a), m.tri_v(b));
        let (g, pw, j) = element::internal_forces_x2(
            [&xa, &xb],
            [&va, &vb],
            [&m.inv_x0[a], &m.inv_x0[b]],
            [ma.lame, mb.lame],
            [ma.eta * eta_f, mb.eta * eta_f],
        );
        for k in 0..2 {
            store(&mut f[k], &mut p[k], t[k] as usize, g[k], pw[k], j[k]);
        }
    }
    let rest = t2
        .remainder()
        .iter()
        .zip(f2.into_remainder())
        .zip(p2.into_remainder());
    for ((&t, f), p) in rest {
        let t = t as usize;
        let mat = &m.materials[m.tri_mat[t] as usize];
        let (x, v) = (m.tri_x(t), m.tri_v(t));
        let r = if track {
            element::internal_forces_power(&x, &v, &m.inv_x0[t], mat.lame, mat.eta * eta_f)
        } else {
            element::internal_forces(&x, &v, &m.inv_x0[t], mat.lame, mat.eta * eta_f)
                .map(|g| (g, 0.0))
        };
        match r {
            Ok((g, pw)) => {
                *f = g;
                *p = pw;
            }
            Err(e) => {
                *f = [[0.0; 2]; 3];
                *p = 0.0;
                note(t, e.jacobian);
            }
        }
    }
    first
}

/// Central difference update of one node chunk (nodes `base..`); per chunk sums of
/// (work, max v², kinetic energy, locally damped energy). `mass` is the inertia, `weight` the
/// mass gravity acts on.
#[allow(clippy::too_many_arguments)]
#[inline]
fn integrate_chunk(
    base: usize,
    xs: &mut [Vec2],
    vs: &mut [Vec2],
    fs: &[Vec2],
    kin: &[bool],
    body: &[u32],
    mass: &[f64],
    weight: &[f64],
    dt: f64,
    g: Vec2,
    alpha: f64,
    measure: bool,
) -> [f64; 4] {
    let mut acc = [0.0f64; 4];
    for (k, ((x, v), f)) in xs.iter_mut().zip(vs.iter_mut()).zip(fs).enumerate() {
        let n = base + k;
        if kin[body[n] as usize] {
            // work of the prescribed motion on the rest: −f·v Δt (f = force on this node)
            acc[0] -= (f[0] * v[0] + f[1] * v[1]) * dt;
        } else {
            let im = 1.0 / mass[n];
            let old = *v;
            // unbalanced force, and its local damping per component
            let fu = [f[0] + weight[n] * g[0], f[1] + weight[n] * g[1]];
            let mut fd = [0.0; 2];
            if alpha > 0.0 {
                for j in 0..2 {
                    if old[j] != 0.0 {
                        fd[j] = -alpha * fu[j].abs() * old[j].signum();
                    }
                }
            }
            v[0] += dt * (fu[0] + fd[0]) * im;
            v[1] += dt * (fu[1] + fd[1]) * im;
            acc[0] += weight[n] * (g[0] * v[0] + g[1] * v[1]) * dt;
            acc[3] -= (fd[0] * v[0] + fd[1] * v[1]) * dt;
            if measure {
                let (ax, ay) = (0.5 * (old[0] + v[0]), 0.5 * (old[1] + v[1]));
                acc[2] += 0.5 * mass[n] * (ax * ax + ay * ay);
            }
        }
        x[0] += dt * v[0];
        x[1] += dt * v[1];
        acc[1] = acc[1].max(v[0] * v[0] + v[1] * v[1]);
    }
    acc
}

#[cfg(test)]
mod tests;
