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
pub mod energy;
pub mod inertia;
pub mod step;
pub mod timestep;

use crate::case::Motion;
use crate::contact::ContactLaw;
use crate::geom::Vec2;
use crate::model::Model;
use std::time::Duration;

/// A candidate contact pair and its friction history (slip per ordering and contactor edge).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    pub a: u32,
    pub b: u32,
    pub slip: [f64; 6],
    /// Whether the contact kernel runs on the pair: false when the detection found the two
    /// triangles more than the buffer apart along an edge normal ([`crate::contact::broad::separated`]),
    /// so that they cannot touch before the next detection; such a pair keeps the kernel's
    /// result for separated triangles (no force, slips 0) without calling it.
    pub near: bool,
}

/// The generated particles, for gradual inflation in a settle stage.
#[derive(Debug, Clone)]
pub struct Inflation {
    pub lambda: f64,
    /// Body indices of the particles and their circle centres.
    pub bodies: Vec<u32>,
    pub centres: Vec<Vec2>,
    /// The next scaling is the first (about the circle centres).
    pub first: bool,
    /// Largest current distance of a particle node from its centre (m), for the detection travel.
    pub max_radius: f64,
}

/// Wall-clock time per phase. A pass that runs two phases side by side splits its wall time
/// in proportion to their busy times: element = CST kernel and the gather of its forces onto the
/// nodes, contact = pair kernel and adding its forces, integration = the node update.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timers {
    pub element: Duration,
    pub detection: Duration,
    pub contact: Duration,
    pub integration: Duration,
    /// Joint forces and breakage bookkeeping (zero without `[fracture]`).
    pub joint: Duration,
}

impl Timers {
    pub fn total(&self) -> Duration {
        self.element + self.detection + self.contact + self.integration + self.joint
    }
}

/// Accumulated energy terms (J per m of thickness).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyLedger {
    /// Work of gravity and of the kinematic bodies on the rest.
    pub work: f64,
    /// Viscous damping, friction, and kinetic energy removed by velocity resets.
    pub dissipated: f64,
}

/// Settings of the current stage that the step needs.
#[derive(Debug, Clone, Copy)]
pub struct StepSettings {
    pub dt: f64,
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
}

pub struct Solver {
    pub model: Model,
    pub law: ContactLaw,
    /// Coulomb μ of pairs with a kinematic body (a wall): `contact.wall_friction_angle`; equal
    /// to `law.mu` unless the case asks otherwise.
    pub wall_mu: f64,
    /// Current motion of each body (the stage's overrides applied).
    pub motion: Vec<Motion>,
    /// `kinematic[body]`: motion prescribed (fixed or velocity): no internal forces, no integration.
    pub kinematic: Vec<bool>,
    /// Triangles whose internal forces are computed (those of free bodies), ascending.
    pub active_tris: Vec<u32>,
    /// Nodes integrated by Newton's law (of free bodies), ascending.
    pub free_nodes: Vec<u32>,
    pub pairs: Vec<Pair>,
    /// Detection buffer (m) and the travel accumulated since the last detection.
    pub buffer: f64,
    pub travel: f64,
    pub detections: u64,
    pub time: f64,
    pub step_count: u64,
    pub ledger: EnergyLedger,
    pub timers: Timers,
    /// Deepest penetration seen in the last step (m) and its pair.
    pub max_depth: f64,
    pub max_depth_pair: Option<(u32, u32)>,
    /// First inverted element of the last step, if any.
    pub inflation: Option<Inflation>,
    /// Energy terms measured by the last step with `measure` set, and the time they belong to.
    pub last_energy: Option<(f64, energy::EnergyRow)>,
    pub inverted: Option<(u32, f64)>,
    /// Use the surface-aware contact potential (zero on body outlines only, no force valleys at
    /// inner edges: robust for the deep overlaps of packing) instead of Munjiza's per-triangle one.
    pub surface_potential: bool,
    /// Coulomb friction on (the contact law's μ) or off (μ = 0, as while packing).
    pub friction: bool,
    /// Inertial mass scaling κ of the current stage: nodal masses are κ × the true ones, gravity
    /// is applied as g/κ so that weights stay true (see [`Solver::set_mass_scale`]).
    pub mass_scale: f64,
    /// Selective mass scaling of the current stage ([`inertia`]): each triangle's density factor
    /// (empty: none) and the nodal masses that gravity acts on (κ × the true ones; `None` while
    /// they equal `model.mass`).
    pub tri_mass_factor: Vec<f64>,
    pub weight_mass: Option<Vec<f64>>,
    /// Each body's diameter (largest extent of its initial mesh), for relative overlaps.
    pub body_diameter: Vec<f64>,
    /// Node → (active element × 3 + local node) lists (CSR), for the deterministic parallel
    /// gather of element forces; rebuilt with the motions.
    pub(crate) gather_ptr: Vec<u32>,
    pub(crate) gather: Vec<u32>,
    // scratch buffers
    pub(crate) elem_f: Vec<[Vec2; 3]>,
    pub(crate) elem_p: Vec<f64>,
    pub(crate) pair_out: Vec<step::PairResult>,
    pub(crate) pair_chunks: Vec<step::PairChunk>,
    pub(crate) joint_f: Vec<[Vec2; 4]>,
    /// Joints broken so far by the solver (for the progress of a run; the joint states hold the
    /// truth).
    pub joints_broken: u64,
    /// Joints soften and break (true), or hold elastically with the initial stiffness p/h and
    /// no damage (false: the packing stages).
    pub joint_breakage: bool,
}

impl Solver {
    pub fn new(model: Model, law: ContactLaw) -> Solver {
        let motion: Vec<Motion> = model.bodies.iter().map(|b| b.motion).collect();
        let h_min = model
            .surface
            .iter()
            .map(|&t| {
                let x = model.tri_x(t as usize);
                crate::geom::min_altitude(x[0], x[1], x[2])
            })
            .fold(f64::INFINITY, f64::min);
        let mut s = Solver {
            model,
            law,
            wall_mu: law.mu,
            motion,
            kinematic: Vec::new(),
            active_tris: Vec::new(),
            free_nodes: Vec::new(),
            pairs: Vec::new(),
            buffer: if h_min.is_finite() { 0.2 * h_min } else { 0.0 },
            travel: f64::INFINITY,
            detections: 0,
            time: 0.0,
            step_count: 0,
            ledger: EnergyLedger::default(),
            timers: Timers::default(),
            max_depth: 0.0,
            max_depth_pair: None,
            inflation: None,
            last_energy: None,
            inverted: None,
            mass_scale: 1.0,
            tri_mass_factor: Vec::new(),
            weight_mass: None,
            surface_potential: false,
            friction: true,
            body_diameter: Vec::new(),
            gather_ptr: Vec::new(),
            gather: Vec::new(),
            elem_f: Vec::new(),
            elem_p: Vec::new(),
            pair_out: Vec::new(),
            pair_chunks: Vec::new(),
            joint_f: Vec::new(),
            joints_broken: 0,
            joint_breakage: true,
        };
        s.body_diameter = s
            .model
            .bodies
            .iter()
            .map(|b| {
                let xs = &s.model.x[b.nodes.start as usize..b.nodes.end as usize];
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
        s.set_motion(s.motion.clone());
        s
    }

    /// A copy of the whole state with fresh timers and counters (benchmarks compare thread counts
    /// on identical states).
    pub fn clone_state(&self) -> Solver {
        Solver {
            model: self.model.clone(),
            law: self.law,
            wall_mu: self.wall_mu,
            motion: self.motion.clone(),
            kinematic: self.kinematic.clone(),
            active_tris: self.active_tris.clone(),
            free_nodes: self.free_nodes.clone(),
            pairs: self.pairs.clone(),
            buffer: self.buffer,
            travel: self.travel,
            detections: 0,
            time: self.time,
            step_count: self.step_count,
            ledger: self.ledger,
            timers: Timers::default(),
            max_depth: self.max_depth,
            max_depth_pair: self.max_depth_pair,
            inflation: self.inflation.clone(),
            last_energy: None,
            inverted: None,
            mass_scale: self.mass_scale,
            tri_mass_factor: self.tri_mass_factor.clone(),
            weight_mass: self.weight_mass.clone(),
            surface_potential: self.surface_potential,
            friction: self.friction,
            body_diameter: self.body_diameter.clone(),
            gather_ptr: self.gather_ptr.clone(),
            gather: self.gather.clone(),
            elem_f: Vec::new(),
            elem_p: Vec::new(),
            pair_out: self.pair_out.clone(),
            pair_chunks: Vec::new(),
            joint_f: Vec::new(),
            joints_broken: self.joints_broken,
            joint_breakage: self.joint_breakage,
        }
    }

    /// Moves every node of a body (and its reference) rigidly by `d`.
    pub fn translate_body(&mut self, body: usize, d: Vec2) {
        let r = self.model.bodies[body].nodes.clone();
        for n in r {
            let x = &mut self.model.x[n as usize];
            x[0] += d[0];
            x[1] += d[1];
        }
        self.travel = f64::INFINITY;
    }

    /// Scales every generated particle by `k` about its centre — reference and current geometry
    /// together (X̂ → kX̂, A₀ → k²A₀, m → k²m), so the scaling itself strains nothing (eq. 21
    /// applied gradually). The first call scales about the circle centres of the placement; later
    /// calls about the particles' current mass centres.
    pub fn scale_particles(&mut self, k: f64) {
        let Some(inf) = self.inflation.as_mut() else {
            return;
        };
        let m = &mut self.model;
        let weight = &mut self.weight_mass;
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
        self.travel += 2.0 * (k - 1.0).abs() * inf.max_radius;
    }

    /// Sets every body's motion and rebuilds the lists that depend on it; forces re-detection.
    pub fn set_motion(&mut self, motion: Vec<Motion>) {
        let m = &self.model;
        self.kinematic = motion.iter().map(|mo| *mo != Motion::Free).collect();
        self.active_tris = (0..m.tri.len() as u32)
            .filter(|&t| !self.kinematic[m.tri_body[t as usize] as usize])
            .collect();
        self.free_nodes = (0..m.x.len() as u32)
            .filter(|&n| !self.kinematic[m.node_body[n as usize] as usize])
            .collect();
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
        // element-force gather lists, in active-element order per node
        let nn = self.model.x.len();
        let mut count = vec![0u32; nn + 1];
        for &t in &self.active_tris {
            for &n in &self.model.tri[t as usize] {
                count[n as usize + 1] += 1;
            }
        }
        for i in 0..nn {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[nn] as usize];
        for (e, &t) in self.active_tris.iter().enumerate() {
            for (k, &n) in self.model.tri[t as usize].iter().enumerate() {
                items[fill[n as usize] as usize] = (3 * e + k) as u32;
                fill[n as usize] += 1;
            }
        }
        self.gather_ptr = count;
        self.gather = items;
        self.motion = motion;
        self.travel = f64::INFINITY;
    }

    /// The joint law in force: the case's, or, while breakage is off, the same penalty with
    /// strengths so high that the joints stay on their initial linear branch (σ = (p/h)·o).
    pub fn joint_law(&self) -> Option<crate::fracture::JointLaw> {
        let fr = self.model.fracture.as_ref()?;
        let mut law = fr.law;
        if !self.joint_breakage {
            law.ft = 1e30;
            law.cohesion = 1e30;
        }
        Some(law)
    }

    /// Zeroes the velocity of every free node; the kinetic energy removed counts as dissipated.
    pub fn reset_velocities(&mut self) {
        let ke = energy::kinetic(self);
        self.ledger.dissipated += ke;
        for &n in &self.free_nodes {
            self.model.v[n as usize] = [0.0, 0.0];
        }
    }

    /// Total contact force that other bodies exert on each body (N per m): the sum of the nodal
    /// forces of the last step over the body's nodes (internal forces sum to zero over a body).
    pub fn body_forces(&self) -> Vec<Vec2> {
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
