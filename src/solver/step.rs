//! One explicit time step, phase by phase (see the module docs of [`crate::solver`]).

use super::{Pair, Solver, StepSettings};
use crate::contact::broad;
use crate::contact::{self as potential, PairOutcome};
use crate::fem::element;
use crate::geom::Vec2;
use rayon::prelude::*;
use std::time::Instant;

/// Fixed work sizes of the parallel loops (never derived from the thread count).
const ELEM_CHUNK: usize = 512;
const PAIR_CHUNK: usize = 256;
const NODE_CHUNK: usize = 512;
const JOINT_CHUNK: usize = 512;

/// Forces of one pair on the nodes of its two triangles, and what the kernel saw.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairResult {
    pub fa: [Vec2; 3],
    pub fb: [Vec2; 3],
    pub out: PairOutcome,
}

#[inline]
fn acc(f: &mut Vec2, g: Vec2) {
    f[0] += g[0];
    f[1] += g[1];
}

impl Solver {
    /// Advances the model by one step. Errors are left in `self.inverted` (checked by the caller).
    pub fn step(&mut self, s: &StepSettings) {
        let t0 = Instant::now();
        self.internal_forces(s);
        let tj = Instant::now();
        if self.model.fracture.is_some() {
            self.joint_forces();
        }
        let t1 = Instant::now();
        if self.travel >= self.buffer {
            self.detect();
        }
        let t2 = Instant::now();
        self.contact_forces(s);
        let t3 = Instant::now();
        let measured = s.measure.then(|| {
            let contact: f64 = self
                .pair_out
                .iter()
                .map(|r| r.out.potential + r.out.tangential_energy)
                .sum();
            (super::energy::strain(self), contact, self.ledger)
        });
        let ke = self.integrate(s);
        if let Some((strain, contact, ledger)) = measured {
            self.last_energy = Some((
                self.time,
                super::energy::EnergyRow {
                    kinetic: ke,
                    strain,
                    contact,
                    work: ledger.work,
                    dissipated: ledger.dissipated,
                },
            ));
        }
        let t4 = Instant::now();
        self.timers.element += tj - t0;
        self.timers.joint += t1 - tj;
        self.timers.detection += t2 - t1;
        self.timers.contact += t3 - t2;
        self.timers.integration += t4 - t3;
        self.time += s.dt;
        self.step_count += 1;
    }

    /// CST internal forces (theory §1) of the free bodies' triangles; viscous dissipation.
    fn internal_forces(&mut self, s: &StepSettings) {
        let m = &self.model;
        let n = self.active_tris.len();
        self.elem_f.resize(n, [[0.0; 2]; 3]);
        self.elem_p.resize(n, 0.0);
        let track = s.track_energy;
        let firsts: Vec<Option<(u32, f64)>> = self
            .active_tris
            .par_chunks(ELEM_CHUNK)
            .zip(self.elem_f.par_chunks_mut(ELEM_CHUNK))
            .zip(self.elem_p.par_chunks_mut(ELEM_CHUNK))
            .map(|((ts, fs), ps)| {
                let mut first = None;
                for (k, (&t, f)) in ts.iter().zip(fs.iter_mut()).enumerate() {
                    let t = t as usize;
                    let mat = &m.materials[m.tri_mat[t] as usize];
                    let (x, v) = (m.tri_x(t), m.tri_v(t));
                    let r = if track {
                        element::internal_forces_power(&x, &v, &m.inv_x0[t], mat.lame, mat.eta)
                    } else {
                        element::internal_forces(&x, &v, &m.inv_x0[t], mat.lame, mat.eta)
                            .map(|g| (g, 0.0))
                    };
                    match r {
                        Ok((g, p)) => {
                            *f = g;
                            ps[k] = p;
                        }
                        Err(e) => {
                            *f = [[0.0; 2]; 3];
                            ps[k] = 0.0;
                            if first.is_none() {
                                first = Some((t as u32, e.jacobian));
                            }
                        }
                    }
                }
                first
            })
            .collect();
        self.inverted = firsts.into_iter().flatten().next();
        // gather, node by node in a fixed order (parallel and deterministic); this also clears the
        // forces of the step before
        let (ptr, items, ef) = (&self.gather_ptr, &self.gather, &self.elem_f);
        self.model
            .f
            .par_chunks_mut(NODE_CHUNK)
            .enumerate()
            .for_each(|(c, fs)| {
                for (k, f) in fs.iter_mut().enumerate() {
                    let n = c * NODE_CHUNK + k;
                    let mut sum = [0.0, 0.0];
                    for &it in &items[ptr[n] as usize..ptr[n + 1] as usize] {
                        let g = ef[(it / 3) as usize][(it % 3) as usize];
                        sum[0] += g[0];
                        sum[1] += g[1];
                    }
                    *f = sum;
                }
            });
        if track {
            let p: f64 = self.elem_p.iter().sum();
            self.ledger.dissipated += p * s.dt;
        }
    }

    /// Joint forces (theory §4), in fixed chunks of joints, each joint writing its own four nodal
    /// forces, then gathered node by node in a fixed order and added to the element forces.
    /// Fracture energy goes to `dissipated`. A joint that breaks opens the contact surface
    /// (its faces become boundary edges) and forces a detection in this step.
    fn joint_forces(&mut self) {
        let Some(law) = self.joint_law() else {
            return;
        };
        let Some(fr) = self.model.fracture.as_mut() else {
            return;
        };
        let x = &self.model.x;
        let kin = &self.kinematic;
        let nj = fr.nodes.len();
        self.joint_f.resize(nj, [[0.0; 2]; 4]);
        let (nodes, body) = (&fr.nodes, &fr.body);
        // per chunk: (dissipated, number newly broken)
        let parts: Vec<(f64, u32)> = fr
            .state
            .par_chunks_mut(JOINT_CHUNK)
            .zip(self.joint_f.par_chunks_mut(JOINT_CHUNK))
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
        let (ptr, items, jf) = (&fr.gather_ptr, &fr.gather, &self.joint_f);
        self.model
            .f
            .par_chunks_mut(NODE_CHUNK)
            .enumerate()
            .for_each(|(c, fs)| {
                for (k, f) in fs.iter_mut().enumerate() {
                    let n = c * NODE_CHUNK + k;
                    let list = &items[ptr[n] as usize..ptr[n + 1] as usize];
                    if list.is_empty() {
                        continue;
                    }
                    let mut sum = [0.0, 0.0];
                    for &it in list {
                        let g = jf[(it / 4) as usize][(it % 4) as usize];
                        sum[0] += g[0];
                        sum[1] += g[1];
                    }
                    f[0] += sum[0];
                    f[1] += sum[1];
                }
            });
        let mut broken = 0;
        for (d, b) in parts {
            self.ledger.dissipated += d;
            broken += b;
        }
        if broken > 0 {
            self.joints_broken += broken as u64;
            self.model.refresh_fracture();
            self.travel = f64::INFINITY;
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
            &self.kinematic,
            self.buffer,
            same_body.as_ref(),
        );
        let old = std::mem::take(&mut self.pairs);
        let mut pairs = Vec::with_capacity(found.len());
        let mut j = 0;
        for (a, b) in found {
            while j < old.len() && (old[j].a, old[j].b) < (a, b) {
                j += 1;
            }
            let slip = if j < old.len() && (old[j].a, old[j].b) == (a, b) {
                old[j].slip
            } else {
                [0.0; 6]
            };
            pairs.push(Pair { a, b, slip });
        }
        self.pairs = pairs;
        self.travel = 0.0;
        self.detections += 1;
    }

    /// Potential contact forces with Coulomb friction for every candidate pair (theory §2).
    fn contact_forces(&mut self, s: &StepSettings) {
        let m = &self.model;
        let mut law = self.law;
        if !self.friction {
            law.mu = 0.0;
        }
        let surface = self.surface_potential;
        let dt = s.dt;
        self.pair_out
            .resize(self.pairs.len(), PairResult::default());
        self.pairs
            .par_chunks_mut(PAIR_CHUNK)
            .zip(self.pair_out.par_chunks_mut(PAIR_CHUNK))
            .for_each(|(ps, outs)| {
                for (p, o) in ps.iter_mut().zip(outs.iter_mut()) {
                    let (a, b) = (p.a as usize, p.b as usize);
                    let mut r = PairResult::default();
                    r.out = if surface {
                        potential::pair_forces_masked(
                            &m.tri_x(a),
                            m.surface_edges[a],
                            &m.tri_v(a),
                            &m.tri_x(b),
                            m.surface_edges[b],
                            &m.tri_v(b),
                            &law,
                            dt,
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
                            &law,
                            dt,
                            &mut p.slip,
                            &mut r.fa,
                            &mut r.fb,
                        )
                    };
                    *o = r;
                }
            });
        let (f, tri) = (&mut self.model.f, &self.model.tri);
        let mut dissipated = 0.0;
        let mut depth = 0.0;
        let mut deepest = None;
        for (p, r) in self.pairs.iter().zip(&self.pair_out) {
            if !r.out.touching {
                continue;
            }
            let (na, nb) = (tri[p.a as usize], tri[p.b as usize]);
            for k in 0..3 {
                acc(&mut f[na[k] as usize], r.fa[k]);
                acc(&mut f[nb[k] as usize], r.fb[k]);
            }
            dissipated += r.out.dissipated;
            if r.out.depth > depth {
                depth = r.out.depth;
                deepest = Some((p.a, p.b));
            }
        }
        self.ledger.dissipated += dissipated;
        self.max_depth = depth;
        self.max_depth_pair = deepest;
    }

    /// Central difference update; kinematic nodes keep their prescribed velocity. Returns the
    /// kinetic energy at the step's start, ½Σm((v_old+v_new)/2)², when `s.measure` is set.
    fn integrate(&mut self, s: &StepSettings) -> f64 {
        let (dt, g, measure, alpha) = (s.dt, s.gravity, s.measure, s.local_damping);
        let m = &mut self.model;
        let kin = &self.kinematic;
        let body = &m.node_body;
        let mass = &m.mass;
        let f = &m.f;
        // per chunk: (work, max v², kinetic energy, locally damped energy)
        let parts: Vec<[f64; 4]> =
            m.x.par_chunks_mut(NODE_CHUNK)
                .zip(m.v.par_chunks_mut(NODE_CHUNK))
                .enumerate()
                .map(|(c, (xs, vs))| {
                    let base = c * NODE_CHUNK;
                    let mut acc = [0.0f64; 4];
                    for (k, (x, v)) in xs.iter_mut().zip(vs.iter_mut()).enumerate() {
                        let n = base + k;
                        if kin[body[n] as usize] {
                            // work of the prescribed motion on the rest: −f·v Δt (f = force on this node)
                            acc[0] -= (f[n][0] * v[0] + f[n][1] * v[1]) * dt;
                        } else {
                            let im = 1.0 / mass[n];
                            let old = *v;
                            // unbalanced force, and its local damping per component
                            let fu = [f[n][0] + mass[n] * g[0], f[n][1] + mass[n] * g[1]];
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
                            acc[0] += mass[n] * (g[0] * v[0] + g[1] * v[1]) * dt;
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
                })
                .collect();
        let (mut vmax2, mut ke) = (0.0f64, 0.0);
        for p in parts {
            self.ledger.work += p[0];
            vmax2 = vmax2.max(p[1]);
            ke += p[2];
            self.ledger.dissipated += p[3];
        }
        // two bodies can approach each other: travel += 2 v_max Δt (theory §3.2)
        self.travel += 2.0 * vmax2.sqrt() * dt;
        ke
    }
}
