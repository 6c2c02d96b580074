//! The solver's model: flat arrays (struct of arrays, `u32` ids) built once from the scene.
//!
//! Nodes are numbered body by body in scene order, triangles likewise; an intact body is one
//! continuous mesh with shared nodes. Lumped masses: each triangle gives ρA₀/3 to each of its
//! nodes (theory §1.3). Only triangles with an edge on their body's boundary can touch another
//! body ([`Model::surface`]); pairs inside one body and pairs of two kinematic bodies are never
//! formed.

use crate::case::{Case, Motion};
use crate::fem::{element, Lame};
use crate::geom::Vec2;
use crate::scene::{BodyKind, Scene};
use std::ops::Range;

/// Per-material constants the hot loop needs.
#[derive(Debug, Clone, Copy)]
pub struct MaterialParams {
    pub lame: Lame,
    /// viscous coefficient η (Pa·s)
    pub eta: f64,
    pub density: f64,
    pub young: f64,
}

#[derive(Debug, Clone)]
pub struct BodyInfo {
    pub name: String,
    /// `particle` id of the output (walls negative).
    pub id: i32,
    pub kind: BodyKind,
    pub material: u16,
    /// The body's own motion (a stage may override it).
    pub motion: Motion,
    pub nodes: Range<u32>,
    pub tris: Range<u32>,
    pub mass: f64,
}

#[derive(Debug, Clone)]
pub struct Model {
    // ---- nodes
    pub x: Vec<Vec2>,
    /// Positions at the start of the run (displacement = x − x_ref).
    pub x_ref: Vec<Vec2>,
    pub v: Vec<Vec2>,
    pub f: Vec<Vec2>,
    pub mass: Vec<f64>,
    pub node_body: Vec<u32>,
    // ---- triangles
    pub tri: Vec<[u32; 3]>,
    /// Inverse initial edge matrix X̂⁻¹ (row-major).
    pub inv_x0: Vec<[f64; 4]>,
    pub a0: Vec<f64>,
    pub tri_body: Vec<u32>,
    /// Material of each triangle (index into `materials`).
    pub tri_mat: Vec<u16>,
    /// Triangles with at least one edge on the body's boundary, ascending.
    pub surface: Vec<u32>,
    /// Bit k set: local edge k (nodes k, k+1) lies on the boundary.
    pub surface_edges: Vec<u8>,
    // ---- bodies and materials
    pub bodies: Vec<BodyInfo>,
    pub materials: Vec<MaterialParams>,
}

impl Model {
    pub fn from_scene(case: &Case, scene: &Scene) -> Model {
        let materials: Vec<MaterialParams> = case
            .materials
            .iter()
            .map(|m| MaterialParams {
                lame: Lame::plane_strain(m.young, m.poisson),
                eta: m.damping,
                density: m.density,
                young: m.young,
            })
            .collect();
        let nn = scene.nodes();
        let nt = scene.triangles();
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
            bodies: Vec::with_capacity(scene.bodies.len()),
            materials,
        };
        for (bi, b) in scene.bodies.iter().enumerate() {
            let n0 = m.x.len() as u32;
            let t0 = m.tri.len() as u32;
            let rho = m.materials[b.material].density;
            m.x.extend_from_slice(&b.mesh.nodes);
            m.v.extend(std::iter::repeat_n(b.velocity, b.mesh.nodes.len()));
            m.node_body
                .extend(std::iter::repeat_n(bi as u32, b.mesh.nodes.len()));
            let mut body_mass = 0.0;
            for t in &b.mesh.tris {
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
            for (ti, k) in b.mesh.boundary_edges() {
                m.surface_edges[(t0 + ti) as usize] |= 1 << k;
            }
            m.bodies.push(BodyInfo {
                name: b.name.clone(),
                id: b.id,
                kind: b.kind,
                material: b.material as u16,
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
        m
    }

    pub fn tri_x(&self, t: usize) -> [Vec2; 3] {
        let n = self.tri[t];
        [
            self.x[n[0] as usize],
            self.x[n[1] as usize],
            self.x[n[2] as usize],
        ]
    }
    pub fn tri_v(&self, t: usize) -> [Vec2; 3] {
        let n = self.tri[t];
        [
            self.v[n[0] as usize],
            self.v[n[1] as usize],
            self.v[n[2] as usize],
        ]
    }
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }
}
