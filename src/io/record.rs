//! What a run records while it steps: `energy.csv`, `bodies.csv`, `stress_strain.csv` rows
//! (kept in memory, written whole at the end or at an interruption) and VTU frames with their
//! `.pvd` collection (each frame written atomically as it is taken).

use crate::error::RunError;
use crate::fem::element;
use crate::io::{atomic, vtu};
use crate::solver::energy::EnergyRow;
use crate::solver::Solver;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Shortest round-trip representation: CSV values are exact and byte-stable.
pub fn num(x: f64) -> String {
    format!("{x:e}")
}

/// The last three columns of every stage's table (`stress_strain.csv`, `biaxial.csv`,
/// `shear.csv`), `contacts,wall_contacts,coordination`, at the last step, each with its leading
/// comma: the bodies in contact ([`crate::solver::Solver::body_contacts`], docs/theory.md §8.1).
pub fn contact_columns(s: &Solver) -> String {
    let c = s.body_contacts();
    format!(",{},{},{}", c.free, c.walls, num(c.coordination()))
}

/// The header of `biaxial.csv`: the stage's rows go to that file instead of
/// `stress_strain.csv` when they start with it.
pub const BIAXIAL_HEADER: &str =
    "step,time,axial_strain,volumetric_strain,sigma1,sigma3,q,p,left_x,right_x,servo_error,contacts,wall_contacts,coordination\n";

/// The header of `shear.csv` (the shear stage's rows, `docs/theory.md` §10).
pub const SHEAR_HEADER: &str =
    "step,time,shear_displacement,shear_stress,normal_stress,normal_displacement,contacts,wall_contacts,coordination\n";

pub struct Records {
    pub dir: PathBuf,
    pub name: String,
    pub fields: Vec<String>,
    pub energy: String,
    pub bodies: String,
    pub stress: String,
    pub frames: Vec<(f64, String)>,
}

impl Records {
    pub fn new(dir: &Path, name: &str, fields: &[String]) -> Records {
        Records {
            dir: dir.to_path_buf(),
            name: name.to_string(),
            fields: fields.to_vec(),
            energy: "step,time,kinetic,strain,contact,work,dissipated\n".into(),
            bodies: "step,time,body,x,y,vx,vy,rotation,fx,fy\n".into(),
            stress: String::new(),
            frames: Vec::new(),
        }
    }

    pub fn energy_row(&mut self, step: u64, time: f64, e: &EnergyRow) {
        let _ = writeln!(
            self.energy,
            "{step},{},{},{},{},{},{}",
            num(time),
            num(e.kinetic),
            num(e.strain),
            num(e.contact),
            num(e.work),
            num(e.dissipated)
        );
    }

    /// One row per listed body: centroid, mass-weighted velocity, rotation (mass-weighted mean
    /// angle of the nodes about the centroid relative to the start), contact force.
    pub fn body_rows(&mut self, s: &Solver, step: u64, bodies: &[usize]) {
        let forces = s.body_forces();
        let m = &s.model;
        for &b in bodies {
            let info = &m.bodies[b];
            let (mut mx, mut my, mut mvx, mut mvy, mut mt) = (0.0, 0.0, 0.0, 0.0, 0.0);
            let (mut rx, mut ry) = (0.0, 0.0);
            for n in info.nodes.clone() {
                let n = n as usize;
                let w = m.mass[n];
                mt += w;
                mx += w * m.x[n][0];
                my += w * m.x[n][1];
                mvx += w * m.v[n][0];
                mvy += w * m.v[n][1];
                rx += w * m.x_ref[n][0];
                ry += w * m.x_ref[n][1];
            }
            let (cx, cy, c0x, c0y) = (mx / mt, my / mt, rx / mt, ry / mt);
            // rotation: angle of Σ w (r0 × r) , Σ w (r0 · r) — the best-fit rigid rotation
            let (mut sn, mut cs) = (0.0, 0.0);
            for n in info.nodes.clone() {
                let n = n as usize;
                let w = m.mass[n];
                let r0 = [m.x_ref[n][0] - c0x, m.x_ref[n][1] - c0y];
                let r = [m.x[n][0] - cx, m.x[n][1] - cy];
                sn += w * (r0[0] * r[1] - r0[1] * r[0]);
                cs += w * (r0[0] * r[0] + r0[1] * r[1]);
            }
            let f = forces[b];
            let _ = writeln!(
                self.bodies,
                "{step},{},{},{},{},{},{},{},{},{}",
                num(s.state.time),
                info.name,
                num(cx),
                num(cy),
                num(mvx / mt),
                num(mvy / mt),
                num(sn.atan2(cs)),
                num(f[0]),
                num(f[1])
            );
        }
    }

    /// Writes one VTU frame with the requested fields and updates the `.pvd` collection.
    pub fn frame(&mut self, s: &Solver) -> Result<(), RunError> {
        let idx = self.frames.len();
        let rel = format!("frames/{}_{idx:06}.vtu", self.name);
        std::fs::create_dir_all(self.dir.join("frames"))
            .map_err(|e| RunError::io("cannot create the frames folder", e))?;
        let m = &s.model;
        let want = |f: &str| self.fields.iter().any(|x| x == f);
        let mut cell = Vec::new();
        let mut point = Vec::new();
        if want("particle") {
            cell.push(vtu::Field::I32(
                "particle",
                m.tri_body
                    .iter()
                    .map(|&b| m.bodies[b as usize].id)
                    .collect(),
            ));
        }
        if want("stress") || want("principal") {
            let nt = m.tri.len();
            let mut st = vec![0.0; 3 * nt];
            let (mut s1, mut s3) = (vec![0.0; nt], vec![0.0; nt]);
            let eta_f = s.viscosity_factor();
            for &t in &s.derived.active_tris {
                let t = t as usize;
                let mat = &m.materials[m.tri_mat[t] as usize];
                if let Ok((sig, _)) = element::stress(
                    &m.tri_x(t),
                    &m.tri_v(t),
                    &m.inv_x0[t],
                    mat.lame,
                    mat.eta * eta_f,
                ) {
                    // compression positive
                    let (sxx, syy, sxy) = (-sig[0], -sig[1], -sig[2]);
                    st[3 * t..3 * t + 3].copy_from_slice(&[sxx, syy, sxy]);
                    let c = 0.5 * (sxx + syy);
                    let r = (0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy).sqrt();
                    s1[t] = c + r;
                    s3[t] = c - r;
                }
            }
            if want("stress") {
                cell.push(vtu::Field::F64("stress", 3, st));
            }
            if want("principal") {
                cell.push(vtu::Field::F64("sigma1", 1, s1));
                cell.push(vtu::Field::F64("sigma3", 1, s3));
            }
        }
        if want("broken") {
            cell.push(vtu::Field::F64(
                "broken",
                1,
                m.fracture
                    .as_ref()
                    .map_or_else(|| vec![0.0; m.tri.len()], |fr| fr.broken_fraction()),
            ));
        }
        if want("velocity") {
            point.push(vtu::Field::F64(
                "velocity",
                3,
                m.v.iter().flat_map(|v| [v[0], v[1], 0.0]).collect(),
            ));
        }
        if want("displacement") {
            point.push(vtu::Field::F64(
                "displacement",
                3,
                m.x.iter()
                    .zip(&m.x_ref)
                    .flat_map(|(x, r)| [x[0] - r[0], x[1] - r[1], 0.0])
                    .collect(),
            ));
        }
        vtu::write_triangles(&self.dir.join(&rel), &m.x, &m.tri, cell, point)?;
        if let Some(fr) = &m.fracture {
            let jrel = format!("frames/{}_joints_{idx:06}.vtu", self.name);
            write_joints(&self.dir.join(jrel), m, fr)?;
        }
        self.frames.push((s.state.time, rel));
        vtu::write_pvd(&self.dir.join(format!("{}.pvd", self.name)), &self.frames)?;
        if m.fracture.is_some() {
            self.write_joint_pvd()?;
        }
        Ok(())
    }

    /// The `.pvd` collection of the joint frames (`NAME_joints.pvd`), when there are joints.
    pub fn write_joint_pvd(&self) -> Result<(), RunError> {
        let frames: Vec<(f64, String)> = self
            .frames
            .iter()
            .map(|(t, f)| {
                (
                    *t,
                    f.replacen(
                        &format!("frames/{}_", self.name),
                        &format!("frames/{}_joints_", self.name),
                        1,
                    ),
                )
            })
            .collect();
        vtu::write_pvd(&self.dir.join(format!("{}_joints.pvd", self.name)), &frames)
    }

    /// Writes the CSV files (atomically).
    pub fn flush(&self, energy: bool, bodies: bool) -> Result<(), RunError> {
        if energy {
            atomic::write(&self.dir.join("energy.csv"), self.energy.as_bytes())?;
        }
        if bodies {
            atomic::write(&self.dir.join("bodies.csv"), self.bodies.as_bytes())?;
        }
        if !self.stress.is_empty() {
            // the stage kind that wrote the rows names the file (its header tells which)
            let file = if self.stress.starts_with(BIAXIAL_HEADER) {
                "biaxial.csv"
            } else if self.stress.starts_with(SHEAR_HEADER) {
                "shear.csv"
            } else {
                "stress_strain.csv"
            };
            atomic::write(&self.dir.join(file), self.stress.as_bytes())?;
        }
        Ok(())
    }
}

/// One joint frame: a line cell per joint between the mid-points of its two node pairs, with
/// cell data `damage` (largest damage of its three integration points; 1 once broken), `broken`
/// (0/1) and `mode` (0 intact, 1 mode I, 2 mode II, 3 mixed).
fn write_joints(
    path: &Path,
    m: &crate::model::Model,
    fr: &crate::fracture::Fracture,
) -> Result<(), RunError> {
    use crate::fracture::FailureMode;
    let nj = fr.len();
    let mut pts = Vec::with_capacity(2 * nj);
    let mut cells = Vec::with_capacity(nj);
    let mut damage = Vec::with_capacity(nj);
    let mut broken = Vec::with_capacity(nj);
    let mut mode = Vec::with_capacity(nj);
    let mid = |a: u32, b: u32| {
        let (p, q) = (m.x[a as usize], m.x[b as usize]);
        [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])]
    };
    for (j, n) in fr.nodes.iter().enumerate() {
        let st = &fr.state[j];
        let k = pts.len() as u32;
        pts.push(mid(n[0], n[3]));
        pts.push(mid(n[1], n[2]));
        cells.push([k, k + 1]);
        damage.push(if st.broken {
            1.0
        } else {
            st.damage[0].max(st.damage[1]).max(st.damage[2])
        });
        broken.push(st.broken as i32);
        mode.push(match (st.broken, st.mode) {
            (false, _) => 0,
            (true, Some(FailureMode::I)) => 1,
            (true, Some(FailureMode::II)) => 2,
            (true, _) => 3,
        });
    }
    let bytes = vtu::encode(
        &pts,
        &cells,
        vec![
            vtu::Field::F64("damage", 1, damage),
            vtu::Field::I32("broken", broken),
            vtu::Field::I32("mode", mode),
        ],
        Vec::new(),
    )?;
    atomic::write(path, &bytes)
}
