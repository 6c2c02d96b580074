//! The explicit FEM/DEM solver: one [`Solver::step`] runs the phases in order
//!
//! ```text
//! contact detection when the accumulated travel exceeds the buffer
//! → joint forces (only with `[fracture]`; broken joints open the contact surface and force a
//!   detection)
//! → internal forces (CST, free bodies only) beside contact forces (both orderings, friction)
//! → per node: gather of all three, integrate (central difference; prescribed velocities for
//!   kinematic bodies)
//! ```
//!
//! in two parallel passes (see [`step`]).
//!
//! Central difference in velocity–position form (docs/theory.md §5.1):
//! $v_{n+1} = v_n + Δt\,(f_n/m + g)$, $x_{n+1} = x_n + Δt\,v_{n+1}$.
//!
//! Determinism: every parallel loop writes per item (element, pair, node) into its own slot and
//! the slots are summed in a fixed order (per node by a fixed list, otherwise serially), so the
//! results are byte-identical for any thread count.

pub mod build;
pub(crate) mod energy;
pub(crate) mod inertia;
pub(crate) mod pairs;
pub(crate) mod state;
pub(crate) mod step;
pub mod timestep;

pub use state::{Config, Derived, EnergyLedger, Inflation, Modes, Pair, State};

use crate::case::Motion;
use crate::contact::ContactLaw;
use crate::geom::Vec2;
use crate::model::Model;
use std::time::Duration;

/// Wall-clock time per phase. A pass that runs two phases side by side splits its wall time
/// in proportion to their busy times: element = CST kernel and the gather of its forces onto the
/// nodes, contact = pair kernel and adding its forces, integration = the node update.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timers {
    /// CST kernel and the gather of its forces.
    pub element: Duration,
    /// Contact detection (the grid search).
    pub detection: Duration,
    /// Pair kernel and the adding of its forces.
    pub contact: Duration,
    /// The node update.
    pub integration: Duration,
    /// Joint forces and breakage bookkeeping (zero without `[fracture]`).
    pub joint: Duration,
}

impl Timers {
    /// The sum of the phases.
    pub fn total(&self) -> Duration {
        self.element + self.detection + self.contact + self.integration + self.joint
    }
}

/// Settings of the current stage that the step needs.
#[derive(Debug, Clone, Copy)]
pub struct StepSettings {
    /// The time step (s).
    pub dt: f64,
    /// Gravity applied to the nodal weights (m/s²; g/κ under mass scaling κ).
    pub gravity: Vec2,
    /// Accumulate viscous dissipation and work every step (needed for energy.csv).
    pub track_energy: bool,
    /// Measure the energy terms synchronously at the start of this step (into
    /// [`Solver::last_energy`]): strain and contact energy at $x_n$, kinetic energy with
    /// $v_n = (v_{n-1/2} + v_{n+1/2})/2$ — the leap-frog's own energy, free of the half-step offset.
    pub measure: bool,
    /// Local non-viscous damping α (Cundall's, as in PFC): each free node's unbalanced force
    /// $F = f + mg$ gets $-α|F_k|\,\mathrm{sign}(v_k)$ per component. It damps the motion of
    /// bodies towards equilibrium (quasi-static settling) without slowing their free fall, and
    /// without any reference to the time step. 0 = off.
    pub local_damping: f64,
    /// The stage's solver modes (contact potential, friction, joint breakage).
    pub modes: Modes,
}

/// The solver: the model's arrays and the evolving [`State`] (together the whole state of a
/// run, as a checkpoint holds it), the run's [`Config`], the [`Derived`] lists, what the last
/// step reports, and the step's scratch buffers.
pub struct Solver {
    /// The flat arrays: topology, and the evolving nodal and element arrays (positions,
    /// velocities, masses, reference geometry, joint states).
    pub model: Model,
    /// Everything else the steps evolve.
    pub state: State,
    /// Fixed for the run.
    pub config: Config,
    /// Rebuilt from `state.motion` and the model ([`Solver::rebuild`]).
    pub derived: Derived,
    /// Wall-clock time per phase, summed over the steps of this solver.
    pub timers: Timers,
    /// Deepest penetration seen in the last step (m) and its pair.
    pub max_depth: f64,
    /// The pair of that penetration (triangle indices).
    pub max_depth_pair: Option<(u32, u32)>,
    /// Energy terms measured by the last step with `measure` set, and the time they belong to.
    pub last_energy: Option<(f64, energy::EnergyRow)>,
    /// First inverted element of the last step, if any.
    pub inverted: Option<(u32, f64)>,
    /// What the kernel saw in the last step, per candidate pair. Cleared by each detection: a
    /// pair that is not `near` keeps the separated pair's result written then, and the step
    /// does not write it again.
    pub(crate) pair_out: Vec<crate::contact::PairOutcome>,
    /// The last step's nodal forces of the near pairs only, in pair order (+0 unless touching):
    /// a dense array, so that the node pass's gather reads a third less memory than records of
    /// every pair would take. [`Solver::pair_results`] joins them to `pair_out`.
    pub(crate) pair_forces: Vec<pairs::PairForces>,
    /// Run the plain contact kernel four pairs at a time (default [`pairs::LANES`]); the same
    /// bits either way (a test switches it).
    pub(crate) lanes: bool,
    pub(crate) scratch: state::Scratch,
}

/// Contacts between bodies at one step ([`Solver::body_contacts`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BodyContacts {
    /// Pairs of free bodies in contact.
    pub free: usize,
    /// Pairs of a free body and a wall in contact.
    pub walls: usize,
    /// The free bodies (the particles of a sample).
    pub free_bodies: usize,
}

impl BodyContacts {
    /// The mean coordination number of the free bodies, $Z = 2 N_c / N_p$ (docs/theory.md
    /// eq. 8.4): contacts between free bodies only; 0 without free bodies.
    pub fn coordination(&self) -> f64 {
        if self.free_bodies == 0 {
            0.0
        } else {
            2.0 * self.free as f64 / self.free_bodies as f64
        }
    }
}

impl Solver {
    /// A solver for `model` at rest: the bodies' own motions, no pairs yet (the first step
    /// detects), detection buffer 0.2 × the smallest altitude of a surface triangle.
    pub(crate) fn new(model: Model, law: ContactLaw) -> Solver {
        let motion: Vec<Motion> = model.bodies.iter().map(|b| b.motion).collect();
        let h_min = model
            .surface
            .iter()
            .map(|&t| {
                let x = model.tri_x(t as usize);
                crate::geom::min_altitude(x[0], x[1], x[2])
            })
            .fold(f64::INFINITY, f64::min);
        let body_diameter = model
            .bodies
            .iter()
            .map(|b| {
                let xs = &model.x[b.nodes.start as usize..b.nodes.end as usize];
                let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
                for p in xs {
                    for k in 0..2 {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                }
                (hi[0] - lo[0]).max(hi[1] - lo[1])
            })
            .collect();
        let state = State {
            motion: motion.clone(),
            pairs: Vec::new(),
            buffer: if h_min.is_finite() { 0.2 * h_min } else { 0.0 },
            travel: f64::INFINITY,
            detections: 0,
            time: 0.0,
            step_count: 0,
            ledger: EnergyLedger::default(),
            inflation: None,
            mass_scale: 1.0,
            tri_mass_factor: Vec::new(),
            weight_mass: None,
            joints_broken: 0,
        };
        let config = Config {
            law,
            wall_mu: law.mu,
            body_diameter,
        };
        let mut s = Solver::from_parts(model, state, config);
        s.set_motion(motion);
        s
    }

    /// A solver of a given model, state and configuration: the derived lists (and the model's
    /// contact surface, from its joint states) are rebuilt, the timers, the last step's reports and the scratch buffers start empty. `--resume` and the
    /// benchmarks' copies go through it.
    pub(crate) fn from_parts(model: Model, state: State, config: Config) -> Solver {
        let mut s = Solver {
            model,
            state,
            config,
            derived: Derived::default(),
            timers: Timers::default(),
            max_depth: 0.0,
            max_depth_pair: None,
            last_energy: None,
            inverted: None,
            pair_out: Vec::new(),
            pair_forces: Vec::new(),
            lanes: pairs::LANES,
            scratch: state::Scratch::default(),
        };
        s.model.refresh_fracture();
        s.rebuild();
        s
    }

    /// The last step's result of every candidate pair, in pair order: its nodal forces (+0 for
    /// the pairs that are not near, and before the first step after a detection) and what the
    /// kernel saw.
    pub fn pair_results(&self) -> impl Iterator<Item = (&Pair, step::PairResult)> + '_ {
        let mut rank = 0;
        self.state
            .pairs
            .iter()
            .zip(&self.pair_out)
            .map(move |(p, &out)| {
                let mut r = step::PairResult {
                    out,
                    ..Default::default()
                };
                if p.near {
                    if let Some(f) = self.pair_forces.get(rank) {
                        r.fa = [f[0], f[1], f[2]];
                        r.fb = [f[3], f[4], f[5]];
                    }
                    rank += 1;
                }
                (p, r)
            })
    }

    /// Sets the last step's pair results (pair index, result; the pairs not given blank), as
    /// [`Solver::pair_results`] gives them: a restored checkpoint's.
    pub(crate) fn set_pair_results(
        &mut self,
        results: impl IntoIterator<Item = (u32, step::PairResult)>,
    ) {
        let pairs = &self.state.pairs;
        let mut rank = Vec::with_capacity(pairs.len());
        let mut near = 0;
        for p in pairs {
            rank.push(near);
            near += p.near as usize;
        }
        self.pair_out = vec![crate::contact::PairOutcome::default(); pairs.len()];
        self.pair_forces = vec![[[0.0; 2]; 6]; near];
        for (i, r) in results {
            let i = i as usize;
            if i >= pairs.len() {
                continue;
            }
            self.pair_out[i] = r.out;
            if pairs[i].near {
                self.pair_forces[rank[i]] = pairs::join(&r.fa, &r.fb);
            }
        }
    }

    /// A copy of the model, state and configuration, with the rest rebuilt (fresh timers):
    /// benchmarks compare thread counts on identical states.
    pub fn clone_state(&self) -> Solver {
        Solver::from_parts(self.model.clone(), self.state.clone(), self.config.clone())
    }

    /// Moves every node of a body (and its reference) rigidly by `d`.
    pub(crate) fn translate_body(&mut self, body: usize, d: Vec2) {
        let r = self.model.bodies[body].nodes.clone();
        for n in r {
            let x = &mut self.model.x[n as usize];
            x[0] += d[0];
            x[1] += d[1];
        }
        self.state.travel = f64::INFINITY;
    }

    /// Scales every generated particle by `k` about its centre — reference and current geometry
    /// together (X̂ → kX̂, A₀ → k²A₀, m → k²m), so the scaling itself strains nothing (eq. 21
    /// applied gradually). The first call scales about the circle centres of the placement; later
    /// calls about the particles' current mass centres.
    pub fn scale_particles(&mut self, k: f64) {
        let Some(inf) = self.state.inflation.as_mut() else {
            return;
        };
        let m = &mut self.model;
        let weight = &mut self.state.weight_mass;
        let mut radius: f64 = 0.0;
        for (i, &b) in inf.bodies.iter().enumerate() {
            let info = &m.bodies[b as usize];
            let nodes = info.nodes.start as usize..info.nodes.end as usize;
            let c = if inf.first {
                inf.centres[i]
            } else {
                let (mut cx, mut cy, mut mt) = (0.0, 0.0, 0.0);
                let w = weight.as_deref().unwrap_or(&m.mass);
                for n in nodes.clone() {
                    cx += w[n] * m.x[n][0];
                    cy += w[n] * m.x[n][1];
                    mt += w[n];
                }
                [cx / mt, cy / mt]
            };
            for n in nodes {
                let x = &mut m.x[n];
                let r = ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2)).sqrt() * k;
                if r > radius {
                    radius = r;
                }
                x[0] = c[0] + k * (x[0] - c[0]);
                x[1] = c[1] + k * (x[1] - c[1]);
                m.mass[n] *= k * k;
                if let Some(w) = weight.as_mut() {
                    w[n] *= k * k;
                }
            }
            for t in info.tris.start as usize..info.tris.end as usize {
                for e in m.inv_x0[t].iter_mut() {
                    *e /= k;
                }
                m.a0[t] *= k * k;
            }
        }
        inf.first = false;
        inf.max_radius = radius;
        // growth moves surfaces without velocity: count it as travel (both sides can grow)
        self.state.travel += 2.0 * (k - 1.0).abs() * inf.max_radius;
    }

    /// Sets every body's motion (prescribed velocities into the model) and rebuilds the lists
    /// that depend on it; forces re-detection.
    pub fn set_motion(&mut self, motion: Vec<Motion>) {
        for (b, mo) in motion.iter().enumerate() {
            let r = self.model.bodies[b].nodes.clone();
            match mo {
                // a servo wall starts at rest; the stage driver sets its speed after each step
                Motion::Fixed | Motion::Servo { .. } => {
                    self.model.v[r.start as usize..r.end as usize].fill([0.0, 0.0])
                }
                Motion::Velocity(v) => self.model.v[r.start as usize..r.end as usize].fill(*v),
                Motion::Free => {}
            }
        }
        self.state.motion = motion;
        self.rebuild();
        self.state.travel = f64::INFINITY;
    }

    /// Rebuilds the [`Derived`] lists from `state.motion` and the model; changes no state.
    pub(crate) fn rebuild(&mut self) {
        let m = &self.model;
        let d = &mut self.derived;
        d.kinematic = self
            .state
            .motion
            .iter()
            .map(|mo| *mo != Motion::Free)
            .collect();
        d.active_tris = (0..m.tri.len() as u32)
            .filter(|&t| !d.kinematic[m.tri_body[t as usize] as usize])
            .collect();
        d.free_nodes = (0..m.x.len() as u32)
            .filter(|&n| !d.kinematic[m.node_body[n as usize] as usize])
            .collect();
        // element-force gather lists, in active-element order per node
        let nn = m.x.len();
        let mut count = vec![0u32; nn + 1];
        for &t in &d.active_tris {
            for &n in &m.tri[t as usize] {
                count[n as usize + 1] += 1;
            }
        }
        for i in 0..nn {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[nn] as usize];
        for (e, &t) in d.active_tris.iter().enumerate() {
            for (k, &n) in m.tri[t as usize].iter().enumerate() {
                items[fill[n as usize] as usize] = (3 * e + k) as u32;
                fill[n as usize] += 1;
            }
        }
        d.gather_ptr = count;
        d.gather = items;
    }

    /// The joint law in force under `modes`: the case's, or, while breakage is off, the same
    /// penalty with strengths so high that the joints stay on their initial linear branch
    /// (σ = (p/h)·o).
    pub(crate) fn joint_law(&self, modes: Modes) -> Option<crate::fracture::JointLaw> {
        let fr = self.model.fracture.as_ref()?;
        let mut law = fr.law;
        if !modes.joint_breakage {
            law.ft = 1e30;
            law.cohesion = 1e30;
        }
        Some(law)
    }

    /// Zeroes the velocity of every free node; the kinetic energy removed counts as dissipated.
    pub(crate) fn reset_velocities(&mut self) {
        let ke = energy::kinetic(self);
        self.state.ledger.dissipated += ke;
        for &n in &self.derived.free_nodes {
            self.model.v[n as usize] = [0.0, 0.0];
        }
    }

    /// The bodies in contact at the last step (docs/theory.md §8.1): distinct pairs of bodies
    /// with at least one touching pair of triangles, between two free bodies and between a
    /// free body and a wall (a fixed or moved body), and the number of free bodies. Triangle
    /// pairs inside one body (the fragments of a broken particle) are not counted.
    pub fn body_contacts(&self) -> BodyContacts {
        let (m, kin) = (&self.model, &self.derived.kinematic);
        let mut pairs: Vec<(u32, u32)> = self
            .state
            .pairs
            .iter()
            .zip(&self.pair_out)
            .filter(|(_, o)| o.touching)
            .map(|(p, _)| {
                let (a, b) = (m.tri_body[p.a as usize], m.tri_body[p.b as usize]);
                (a.min(b), a.max(b))
            })
            .filter(|(a, b)| a != b && !(kin[*a as usize] && kin[*b as usize]))
            .collect();
        pairs.sort_unstable();
        pairs.dedup();
        let walls = pairs
            .iter()
            .filter(|(a, b)| kin[*a as usize] || kin[*b as usize])
            .count();
        BodyContacts {
            free: pairs.len() - walls,
            walls,
            free_bodies: kin.iter().filter(|k| !**k).count(),
        }
    }

    /// Total contact force that other bodies exert on each body (N per m): the sum of the nodal
    /// forces of the last step over the body's nodes (internal forces sum to zero over a body).
    pub(crate) fn body_forces(&self) -> Vec<Vec2> {
        self.model
            .bodies
            .iter()
            .map(|b| {
                let mut s = [0.0, 0.0];
                for n in b.nodes.clone() {
                    let f = self.model.f[n as usize];
                    s[0] += f[0];
                    s[1] += f[1];
                }
                s
            })
            .collect()
    }
}
