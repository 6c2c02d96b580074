//! The joint network of the breakable bodies (issue 5): insertion (docs/theory.md §4.1), per-joint state,
//! and what a broken joint changes in the contact surface.
//!
//! **Insertion.** A breakable body's mesh is split: every triangle gets its own three nodes
//! (node `3t + k` of the body is corner `k` of its `t`-th triangle, each with the lumped mass
//! ρA₀/3 of that triangle, so the body's mass is unchanged), and every interior edge — shared by
//! triangles A < B, local edge `ka` of A running P → Q counter-clockwise — gets one 4-node joint
//! `[i0, i1, i2, i3] = [Q_A, P_A, P_B, Q_B]`: A lies to the right of `i0 → i1`, as
//! [`super::joint_forces`] requires. Joints are numbered by (A, ka).
//!
//! **Contact.** A breakable body stays one body. Pairs inside one body are formed only where
//! fracture allows them ([`Fracture::same_body_contact`]): triangles of different fragments, or
//! two triangles that each have a broken face and share no intact joint. While a body is intact
//! nothing changes, so an intact jointed body behaves like the continuous one (up to the joints'
//! compliance p/h).
//!
//! **Breaking.** A broken joint's two faces become boundary edges (`Model::surface_edges`), its two
//! triangles join `Model::surface`, and the solver re-detects contacts at once.

use super::joint::{FailureMode, JointLaw, JointState};
use crate::geom::Vec2;

/// No joint on this triangle edge.
pub const NO_JOINT: u32 = u32::MAX;

/// The joints of every breakable body, their states, and the fragments they bound
/// (`docs/theory.md §4`).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Fracture {
    pub(crate) law: JointLaw,
    /// Nodes `[i0, i1, i2, i3]` of each joint.
    pub(crate) nodes: Vec<[u32; 4]>,
    /// Triangles A (face i0–i1) and B (face i3–i2), and the local edge of each.
    pub(crate) tris: Vec<[u32; 2]>,
    pub(crate) edges: Vec<[u8; 2]>,
    /// Body of each joint.
    pub(crate) body: Vec<u32>,
    pub(crate) state: Vec<JointState>,
    /// Per triangle: the joint on local edge k, or [`NO_JOINT`].
    pub(crate) tri_joints: Vec<[u32; 3]>,
    /// Per triangle: some face of it is a broken joint.
    pub(crate) cracked: Vec<bool>,
    /// Per triangle: its fragment (connected by intact joints; = the smallest triangle id of it).
    pub(crate) fragment: Vec<u32>,
    /// Bodies with joints (breakable), ascending.
    pub(crate) breakable: Vec<u32>,
    /// Initial fragment label: the triangle itself in a breakable body, the body's first
    /// triangle otherwise (so a body without joints is one fragment).
    pub(crate) group0: Vec<u32>,
    /// Boundary-edge masks of the unbroken mesh (to rebuild the surface from the joint states).
    pub(crate) base_edges: Vec<u8>,
    /// Node → (joint × 4 + local node) lists (CSR), for the deterministic gather of joint forces.
    pub(crate) gather_ptr: Vec<u32>,
    pub(crate) gather: Vec<u32>,
}

/// One breakable body's split mesh and its joints, in body-local numbering.
pub struct Split {
    pub nodes: Vec<Vec2>,
    pub tris: Vec<[u32; 3]>,
    /// `(nodes, [tri A, tri B], [edge A, edge B])`
    pub joints: Vec<([u32; 4], [u32; 2], [u8; 2])>,
}

/// Splits a mesh (CCW triangles over shared nodes) into separate triangles with one joint per
/// interior edge.
pub fn split(nodes: &[Vec2], tris: &[[u32; 3]]) -> Split {
    let mut out_nodes = Vec::with_capacity(3 * tris.len());
    let mut out_tris = Vec::with_capacity(tris.len());
    for (t, tri) in tris.iter().enumerate() {
        for &n in tri {
            out_nodes.push(nodes[n as usize]);
        }
        let b = 3 * t as u32;
        out_tris.push([b, b + 1, b + 2]);
    }
    // (min node, max node, tri, k), sorted: the two copies of an interior edge are neighbours
    let mut e: Vec<(u32, u32, u32, u8)> = Vec::with_capacity(3 * tris.len());
    for (ti, t) in tris.iter().enumerate() {
        for k in 0..3u8 {
            let (a, b) = (t[k as usize], t[(k as usize + 1) % 3]);
            e.push((a.min(b), a.max(b), ti as u32, k));
        }
    }
    e.sort_unstable();
    let mut joints = Vec::new();
    let mut i = 0;
    while i < e.len() {
        if i + 1 < e.len() && (e[i + 1].0, e[i + 1].1) == (e[i].0, e[i].1) {
            let (ta, ka) = (e[i].2, e[i].3 as u32);
            let (tb, kb) = (e[i + 1].2, e[i + 1].3 as u32);
            // A's edge ka runs P → Q (CCW in A), B's edge kb runs Q → P
            let q_a = 3 * ta + (ka + 1) % 3;
            let p_a = 3 * ta + ka;
            let p_b = 3 * tb + (kb + 1) % 3;
            let q_b = 3 * tb + kb;
            joints.push(([q_a, p_a, p_b, q_b], [ta, tb], [ka as u8, kb as u8]));
            i += 2;
        } else {
            i += 1;
        }
    }
    joints.sort_unstable_by_key(|j| (j.1[0], j.2[0]));
    Split {
        nodes: out_nodes,
        tris: out_tris,
        joints,
    }
}

impl Fracture {
    /// An empty network for a model of `nt` triangles (joints are added body by body).
    pub(crate) fn new(law: JointLaw, nt: usize) -> Fracture {
        Fracture {
            law,
            nodes: Vec::new(),
            tris: Vec::new(),
            edges: Vec::new(),
            body: Vec::new(),
            state: Vec::new(),
            tri_joints: vec![[NO_JOINT; 3]; nt],
            cracked: vec![false; nt],
            fragment: vec![0; nt],
            breakable: Vec::new(),
            group0: Vec::new(),
            base_edges: Vec::new(),
            gather_ptr: Vec::new(),
            gather: Vec::new(),
        }
    }

    /// Adds a body's joints (`n0`, `t0`: its first node and triangle in the model).
    pub(crate) fn add_body(&mut self, body: u32, n0: u32, t0: u32, sp: &Split) {
        self.breakable.push(body);
        for (nodes, tris, edges) in &sp.joints {
            let j = self.nodes.len() as u32;
            self.nodes.push(nodes.map(|n| n + n0));
            let tr = tris.map(|t| t + t0);
            self.tris.push(tr);
            self.edges.push(*edges);
            self.body.push(body);
            self.state.push(JointState::default());
            self.tri_joints[tr[0] as usize][edges[0] as usize] = j;
            self.tri_joints[tr[1] as usize][edges[1] as usize] = j;
        }
    }

    /// Builds the force-gather lists once all bodies are added (`nn` nodes in the model).
    pub(crate) fn finish(&mut self, nn: usize, base_edges: &[u8], tri_body: &[u32]) {
        self.base_edges = base_edges.to_vec();
        let nb = tri_body.iter().map(|&b| b as usize + 1).max().unwrap_or(0);
        let mut first = vec![u32::MAX; nb];
        let mut breakable = vec![false; nb];
        for &b in &self.breakable {
            breakable[b as usize] = true;
        }
        self.group0 = (0..tri_body.len() as u32)
            .map(|t| {
                let b = tri_body[t as usize] as usize;
                if first[b] == u32::MAX {
                    first[b] = t;
                }
                if breakable[b] {
                    t
                } else {
                    first[b]
                }
            })
            .collect();
        let mut count = vec![0u32; nn + 1];
        for j in &self.nodes {
            for &n in j {
                count[n as usize + 1] += 1;
            }
        }
        for i in 0..nn {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[nn] as usize];
        for (j, ns) in self.nodes.iter().enumerate() {
            for (k, &n) in ns.iter().enumerate() {
                items[fill[n as usize] as usize] = (4 * j + k) as u32;
                fill[n as usize] += 1;
            }
        }
        self.gather_ptr = count;
        self.gather = items;
        self.refresh_fragments();
    }

    /// Number of joints.
    pub(crate) fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Recomputes the boundary-edge masks, the surface list, the cracked flags and the fragments
    /// from the joint states (deterministic; called after a joint breaks and on resume).
    pub(crate) fn refresh(&mut self, surface_edges: &mut [u8], surface: &mut Vec<u32>) {
        surface_edges.copy_from_slice(&self.base_edges);
        self.cracked.fill(false);
        for (j, st) in self.state.iter().enumerate() {
            if st.broken {
                for s in 0..2 {
                    let t = self.tris[j][s] as usize;
                    surface_edges[t] |= 1 << self.edges[j][s];
                    self.cracked[t] = true;
                }
            }
        }
        surface.clear();
        surface.extend((0..surface_edges.len() as u32).filter(|&t| surface_edges[t as usize] != 0));
        self.refresh_fragments();
    }

    /// Fragments: union–find over the intact joints; each triangle's label is the smallest
    /// triangle id of its fragment.
    fn refresh_fragments(&mut self) {
        let nt = self.fragment.len();
        let mut parent: Vec<u32> = self.group0.clone();
        fn find(p: &mut [u32], mut i: u32) -> u32 {
            while p[i as usize] != i {
                let g = p[p[i as usize] as usize];
                p[i as usize] = g;
                i = g;
            }
            i
        }
        for (j, st) in self.state.iter().enumerate() {
            if !st.broken {
                let (a, b) = (
                    find(&mut parent, self.tris[j][0]),
                    find(&mut parent, self.tris[j][1]),
                );
                if a != b {
                    let (lo, hi) = (a.min(b), a.max(b));
                    parent[hi as usize] = lo;
                }
            }
        }
        for t in 0..nt as u32 {
            self.fragment[t as usize] = find(&mut parent, t);
        }
    }

    /// Whether two triangles of the same body may be in contact: different fragments, or both
    /// cracked with no intact joint between them.
    #[inline]
    pub(crate) fn same_body_contact(&self, a: u32, b: u32) -> bool {
        let (a, b) = (a as usize, b as usize);
        if self.fragment[a] != self.fragment[b] {
            return true;
        }
        if !(self.cracked[a] && self.cracked[b]) {
            return false;
        }
        for &j in &self.tri_joints[a] {
            if j != NO_JOINT && !self.state[j as usize].broken {
                let t = self.tris[j as usize];
                if t[0] as usize == b || t[1] as usize == b {
                    return false;
                }
            }
        }
        true
    }

    /// Broken joints by failure mode: (I, II, mixed).
    pub(crate) fn broken_by_mode(&self) -> (usize, usize, usize) {
        let mut c = (0, 0, 0);
        for st in self.state.iter().filter(|s| s.broken) {
            match st.mode {
                Some(FailureMode::I) => c.0 += 1,
                Some(FailureMode::II) => c.1 += 1,
                _ => c.2 += 1,
            }
        }
        c
    }

    /// Number of broken joints.
    pub fn broken_count(&self) -> usize {
        self.state.iter().filter(|s| s.broken).count()
    }

    /// Per triangle: the fraction of its joints that are broken (0 for triangles without joints).
    pub(crate) fn broken_fraction(&self) -> Vec<f64> {
        self.tri_joints
            .iter()
            .map(|js| {
                let (mut n, mut b) = (0u32, 0u32);
                for &j in js {
                    if j != NO_JOINT {
                        n += 1;
                        if self.state[j as usize].broken {
                            b += 1;
                        }
                    }
                }
                if n == 0 {
                    0.0
                } else {
                    b as f64 / n as f64
                }
            })
            .collect()
    }

    /// Areas of the fragments of the breakable bodies (one entry per fragment, in order of
    /// their label), from the triangles' reference areas `a0`.
    pub(crate) fn fragment_areas(&self, tri_body: &[u32], a0: &[f64]) -> Vec<f64> {
        let mut breakable =
            vec![false; tri_body.iter().map(|&b| b as usize + 1).max().unwrap_or(0)];
        for &b in &self.breakable {
            breakable[b as usize] = true;
        }
        let mut area = vec![0.0; self.fragment.len()];
        let mut root = vec![false; self.fragment.len()];
        for t in 0..self.fragment.len() {
            if breakable[tri_body[t] as usize] {
                let r = self.fragment[t] as usize;
                area[r] += a0[t];
                root[r] = true;
            }
        }
        (0..area.len())
            .filter(|&r| root[r])
            .map(|r| area[r])
            .collect()
    }
}

#[cfg(test)]
mod tests;
