//! The solver's model: flat arrays (struct of arrays, `u32` ids) built once from the scene.
//!
//! Nodes are numbered body by body in scene order, triangles likewise; an intact body is one
//! continuous mesh with shared nodes. Lumped masses: each triangle gives ρA₀/3 to each of its
//! nodes (docs/theory.md §1.3). Only triangles with an edge on their body's boundary can touch another
//! body ([`Model::surface`]); pairs inside one body and pairs of two kinematic bodies are never
//! formed — except, with `[fracture]`, between triangles of one breakable body that a broken joint
//! has separated (`crate::fracture::Fracture::same_body_contact`). Breakable bodies are split
//! into separate triangles (three nodes each) joined by joints (`crate::fracture::network`).

use crate::case::{Case, Motion};
use crate::fem::{element, Lame};
use crate::fracture::network::{self, Fracture};
use crate::fracture::JointLaw;
use crate::geom::Vec2;
use crate::scene::{BodyKind, Scene};
use std::ops::Range;

/// Per-material constants the hot loop needs.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct MaterialParams {
    /// Lamé constants λ, μ (Pa) of the material's plane idealisation (`docs/theory.md §1.2`).
    pub lame: Lame,
    /// viscous coefficient η (Pa·s)
    pub eta: f64,
    pub(crate) density: f64,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct BodyInfo {
    pub name: String,
    /// `particle` id of the output (walls negative).
    pub id: i32,
    pub kind: BodyKind,
    /// The body's own motion (a stage may override it).
    pub motion: Motion,
    pub nodes: Range<u32>,
    pub tris: Range<u32>,
    pub mass: f64,
}

/// The mesh of every body and its state, as flat arrays indexed by node and by triangle;
/// serialized whole into checkpoints (with the solver's [`crate::solver::State`]).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Model {
    // ---- nodes
    /// Current node positions (m).
    pub x: Vec<Vec2>,
    /// Positions at the start of the run (displacement = x − x_ref).
    pub(crate) x_ref: Vec<Vec2>,
    /// Node velocities (m/s).
    pub v: Vec<Vec2>,
    /// Node forces of the last step (N per m of thickness).
    pub f: Vec<Vec2>,
    pub(crate) mass: Vec<f64>,
    pub(crate) node_body: Vec<u32>,
    // ---- triangles
    pub(crate) tri: Vec<[u32; 3]>,
    /// Inverse initial edge matrix X̂⁻¹ (row-major, 1/m; `docs/theory.md §1.1`).
    pub inv_x0: Vec<[f64; 4]>,
    pub(crate) a0: Vec<f64>,
    pub(crate) tri_body: Vec<u32>,
    /// Material of each triangle (index into `materials`).
    pub tri_mat: Vec<u16>,
    /// Triangles with at least one edge on the body's boundary, ascending.
    pub surface: Vec<u32>,
    /// Bit k set: local edge k (nodes k, k+1) lies on the boundary.
    pub(crate) surface_edges: Vec<u8>,
    /// The triangle has a node on its body's outline that none of its own boundary edges
    /// touches (a fan apex on a coarse polygon mesh, or a thin wall meshed across its thickness;
    /// from the initial mesh): see [`Model::potential_mask`].
    pub(crate) apex_on_outline: Vec<bool>,
    // ---- bodies and materials
    pub(crate) bodies: Vec<BodyInfo>,
    /// Per-material constants, indexed by `tri_mat`.
    pub materials: Vec<MaterialParams>,
    // ---- fracture (issue 5): `None` without `[fracture]`, and then nothing else changes
    /// The joints and their states (`None` without `[fracture]`).
    pub fracture: Option<Fracture>,
}

/// Whether a scene body gets joints when `[fracture]` is on: every free body that is not a
/// wall (the generated particles and free `[[body]]`s; walls and bodies with prescribed motion
/// stay continuous).
pub(crate) fn breakable(kind: BodyKind, motion: Motion) -> bool {
    kind != BodyKind::Wall && motion == Motion::Free
}

/// The joint law of a case's `[fracture]` table.
pub(crate) fn joint_law(f: &crate::case::FractureSpec) -> JointLaw {
    JointLaw {
        ft: f.tensile_strength,
        cohesion: f.cohesion,
        mu_i: f.internal_friction_angle.tan(),
        gi: f.fracture_energy_i,
        gii: f.fracture_energy_ii,
        penalty: f.joint_penalty,
    }
}

impl Model {
    /// The model of a case's built scene: nodes and triangles body by body, lumped masses, the
    /// contact surface, and the joints with `[fracture]`.
    pub fn from_scene(case: &Case, scene: &Scene) -> Model {
        let materials: Vec<MaterialParams> = case
            .materials
            .iter()
            .map(|m| MaterialParams {
                lame: match m.plane {
                    crate::case::Plane::Strain => Lame::plane_strain(m.young, m.poisson),
                    crate::case::Plane::Stress => Lame::plane_stress(m.young, m.poisson),
                },
                eta: m.damping,
                density: m.density,
            })
            .collect();
        let nt = scene.triangles();
        // breakable bodies are split into separate triangles joined by joints
        let splits: Vec<Option<network::Split>> = scene
            .bodies
            .iter()
            .map(|b| {
                (case.fracture.is_some() && breakable(b.kind, b.motion))
                    .then(|| network::split(&b.mesh.nodes, &b.mesh.tris))
            })
            .collect();
        let nn: usize = scene
            .bodies
            .iter()
            .zip(&splits)
            .map(|(b, sp)| sp.as_ref().map_or(b.mesh.nodes.len(), |sp| sp.nodes.len()))
            .sum();
        let mut fracture = case
            .fracture
            .as_ref()
            .map(|f| Fracture::new(joint_law(f), nt));
        let mut m = Model {
            x: Vec::with_capacity(nn),
            x_ref: Vec::new(),
            v: Vec::with_capacity(nn),
            f: vec![[0.0; 2]; nn],
            mass: vec![0.0; nn],
            node_body: Vec::with_capacity(nn),
            tri: Vec::with_capacity(nt),
            inv_x0: Vec::with_capacity(nt),
            a0: Vec::with_capacity(nt),
            tri_body: Vec::with_capacity(nt),
            tri_mat: Vec::with_capacity(nt),
            surface: Vec::new(),
            surface_edges: vec![0; nt],
            apex_on_outline: vec![false; nt],
            bodies: Vec::with_capacity(scene.bodies.len()),
            materials,
            fracture: None,
        };
        for (bi, b) in scene.bodies.iter().enumerate() {
            let n0 = m.x.len() as u32;
            let t0 = m.tri.len() as u32;
            let rho = m.materials[b.material].density;
            let (nodes, tris) = match &splits[bi] {
                Some(sp) => (&sp.nodes, &sp.tris),
                None => (&b.mesh.nodes, &b.mesh.tris),
            };
            m.x.extend_from_slice(nodes);
            m.v.extend(std::iter::repeat_n(b.velocity, nodes.len()));
            m.node_body
                .extend(std::iter::repeat_n(bi as u32, nodes.len()));
            let mut body_mass = 0.0;
            for t in tris {
                let g = [t[0] + n0, t[1] + n0, t[2] + n0];
                let xs = [m.x[g[0] as usize], m.x[g[1] as usize], m.x[g[2] as usize]];
                // meshes are checked CCW with positive area; a failure here is a bug upstream
                let (inv, a0) = element::reference(&xs).expect("mesh triangles have positive area");
                for &n in &g {
                    m.mass[n as usize] += rho * a0 / 3.0;
                }
                body_mass += rho * a0;
                m.tri.push(g);
                m.inv_x0.push(inv);
                m.a0.push(a0);
                m.tri_body.push(bi as u32);
                m.tri_mat.push(b.material as u16);
            }
            m.mark_surface(t0, &b.mesh);
            if let (Some(fr), Some(sp)) = (fracture.as_mut(), &splits[bi]) {
                fr.add_body(bi as u32, n0, t0, sp);
            }
            m.bodies.push(BodyInfo {
                name: b.name.clone(),
                id: b.id,
                kind: b.kind,
                motion: b.motion,
                nodes: n0..m.x.len() as u32,
                tris: t0..m.tri.len() as u32,
                mass: body_mass,
            });
        }
        m.surface = (0..nt as u32)
            .filter(|&t| m.surface_edges[t as usize] != 0)
            .collect();
        m.x_ref = m.x.clone();
        if let Some(fr) = fracture.as_mut() {
            fr.finish(nn, &m.surface_edges, &m.tri_body);
        }
        m.fracture = fracture;
        m
    }

    /// Marks the boundary edges of a body's mesh (its triangles from `t0` on) in
    /// `surface_edges`, and in `apex_on_outline` the surface triangles with a node on the outline
    /// that is not on their own boundary edges. The split mesh of a breakable body keeps each
    /// triangle's corner order, so its edges are those of the unsplit `mesh`.
    fn mark_surface(&mut self, t0: u32, mesh: &crate::mesh::TriMesh) {
        let edges = mesh.boundary_edges();
        for &(ti, k) in &edges {
            self.surface_edges[(t0 + ti) as usize] |= 1 << k;
        }
        let mut on_outline = vec![false; mesh.nodes.len()];
        for &(ti, k) in &edges {
            let tri = mesh.tris[ti as usize];
            on_outline[tri[k as usize] as usize] = true;
            on_outline[tri[(k as usize + 1) % 3] as usize] = true;
        }
        for (ti, tri) in mesh.tris.iter().enumerate() {
            let t = t0 as usize + ti;
            let mask = self.surface_edges[t];
            // nodes on this triangle's own boundary edges (bit k: nodes k and k + 1)
            let own = |j: usize| mask & (1 << j) != 0 || mask & (1 << ((j + 2) % 3)) != 0;
            self.apex_on_outline[t] =
                mask != 0 && (0..3).any(|j| !own(j) && on_outline[tri[j] as usize]);
        }
    }

    /// Number of joints (0 without `[fracture]`).
    pub fn joints(&self) -> usize {
        self.fracture.as_ref().map_or(0, |f| f.len())
    }

    /// After joints broke (or on resume): broken faces become boundary edges, their triangles
    /// join the contact surface; fragments are relabelled.
    pub(crate) fn refresh_fracture(&mut self) {
        if let Some(fr) = self.fracture.as_mut() {
            fr.refresh(&mut self.surface_edges, &mut self.surface);
        }
    }

    /// The boundary-edge mask the surface-aware potential of the packing stages uses for
    /// triangle `t` ([`crate::contact::pair_forces_masked`]): its boundary edges, so that the
    /// potential vanishes on the body's outline only, or all three edges (Munjiza's own
    /// potential) when a node off those edges lies on the outline: the masked potential would
    /// be largest right there, on the surface, and a particle touching that corner would meet
    /// a jump of the full triangle's height in the potential (huge forces, and the overlap depth
    /// of the whole triangle).
    #[inline]
    pub(crate) fn potential_mask(&self, t: usize) -> u8 {
        if self.apex_on_outline[t] {
            0b111
        } else {
            self.surface_edges[t]
        }
    }

    /// The current positions of triangle `t`'s three nodes.
    pub fn tri_x(&self, t: usize) -> [Vec2; 3] {
        let n = self.tri[t];
        [
            self.x[n[0] as usize],
            self.x[n[1] as usize],
            self.x[n[2] as usize],
        ]
    }
    /// The velocities of triangle `t`'s three nodes.
    pub fn tri_v(&self, t: usize) -> [Vec2; 3] {
        let n = self.tri[t];
        [
            self.v[n[0] as usize],
            self.v[n[1] as usize],
            self.v[n[2] as usize],
        ]
    }
    pub(crate) fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }
}

#[cfg(test)]
mod tests;
