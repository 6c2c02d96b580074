//! Checkpoints: the whole state of a run between two steps, written atomically to
//! `checkpoint.json` every `output.checkpoint_every` steps and on an interruption. `--resume`
//! rebuilds the scene from the case (deterministic), overwrites the evolving state with the
//! checkpoint's, and continues; the outputs are byte-identical to an uninterrupted run.
//! Floats are written as shortest round-trip decimals and read back exactly.
//!
//! The file is one header line, [`Header`] as JSON (format, fdem version, payload length and
//! checksum), then the payload, the [`Checkpoint`] as JSON. `--resume` refuses (exit 2) a file
//! without a valid header, of another format or fdem version, whose payload is shorter or longer
//! than stated (truncated) or whose checksum differs (corrupted), and a checkpoint of another case.

use super::stage::{Context, Saver, StageState};
use crate::case::{Case, Motion};
use crate::error::{CaseError, Failure, RunError};
use crate::fracture::FailureMode;
use crate::geom::Vec2;
use crate::io::atomic;
use crate::io::record::Records;
use crate::io::summary::StageSummary;
use crate::solver::{Pair, Solver};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub const FILE: &str = "checkpoint.json";

/// Identifies a checkpoint file.
pub const FORMAT: &str = "fdem-checkpoint";
/// Layout version of the payload; bump it when [`Checkpoint`] or [`SolverState`] change.
pub const FORMAT_VERSION: u32 = 2;

/// The first line of a checkpoint file.
#[derive(Serialize, Deserialize, Debug, PartialEq)]
pub struct Header {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`FORMAT_VERSION`] of the writer.
    pub format_version: u32,
    /// The writer's fdem version (`CARGO_PKG_VERSION`): a checkpoint resumes only with the same.
    pub fdem: String,
    /// Payload length in bytes.
    pub bytes: u64,
    /// FNV-1a 64 of the payload, hex.
    pub checksum: String,
}

/// FNV-1a 64 of `bytes`, as 16 hex digits.
pub fn checksum(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The file's bytes: header line and payload.
fn encode(payload: &[u8]) -> Vec<u8> {
    let header = Header {
        format: FORMAT.into(),
        format_version: FORMAT_VERSION,
        fdem: env!("CARGO_PKG_VERSION").into(),
        bytes: payload.len() as u64,
        checksum: checksum(payload),
    };
    let mut out = serde_json::to_vec(&header).expect("a header encodes");
    out.push(b'\n');
    out.extend_from_slice(payload);
    out
}

/// The payload of a checkpoint file's bytes, or why it cannot be trusted.
fn decode(bytes: &[u8]) -> Result<&[u8], String> {
    let nl = bytes.iter().position(|&b| b == b'\n');
    let header: Option<Header> = nl.and_then(|i| serde_json::from_slice(&bytes[..i]).ok());
    let (Some(nl), Some(h)) = (nl, header.filter(|h| h.format == FORMAT)) else {
        return Err(
            "it is not an fdem checkpoint (no valid header line; checkpoints written \
                    before the header existed cannot be resumed either)"
                .into(),
        );
    };
    let here = env!("CARGO_PKG_VERSION");
    if h.format_version != FORMAT_VERSION || h.fdem != here {
        return Err(format!(
            "it was written by fdem {} (checkpoint format {}); this is fdem {here} (format \
             {FORMAT_VERSION}): rerun the case without --resume",
            h.fdem, h.format_version
        ));
    }
    let payload = &bytes[nl + 1..];
    if payload.len() as u64 != h.bytes {
        return Err(format!(
            "it is truncated or extended: {} bytes of payload, the header says {}",
            payload.len(),
            h.bytes
        ));
    }
    let sum = checksum(payload);
    if sum != h.checksum {
        return Err(format!(
            "it is corrupted: checksum {sum}, the header says {}",
            h.checksum
        ));
    }
    Ok(payload)
}

/// The evolving part of the solver (the rest is rebuilt from the case).
#[derive(Serialize, Deserialize)]
pub struct SolverState {
    x: Vec<Vec2>,
    x_ref: Vec<Vec2>,
    v: Vec<Vec2>,
    mass: Vec<f64>,
    inv_x0: Vec<[f64; 4]>,
    a0: Vec<f64>,
    pairs: Vec<(u32, u32, [f64; 6])>,
    buffer: f64,
    travel: f64,
    detections: u64,
    time: f64,
    step_count: u64,
    work: f64,
    dissipated: f64,
    inflation: Option<(bool, f64)>,
    mass_scale: f64,
    motion: Vec<Motion>,
    /// Joint states `(damage, broken, mode)` (mode 0 none, 1 I, 2 II, 3 mixed); absent without
    /// `[fracture]`, so such checkpoints are unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    joints: Option<Vec<([f64; 3], bool, u8)>>,
    #[serde(default)]
    joints_broken: u64,
    /// Selective mass scaling in force: the triangles' density factors and the nodal masses
    /// gravity acts on; absent when the stage has none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    selective: Option<(Vec<f64>, Vec<f64>)>,
}

fn mode_code(m: Option<FailureMode>) -> u8 {
    match m {
        None => 0,
        Some(FailureMode::I) => 1,
        Some(FailureMode::II) => 2,
        Some(FailureMode::Mixed) => 3,
    }
}

fn mode_of(c: u8) -> Option<FailureMode> {
    match c {
        1 => Some(FailureMode::I),
        2 => Some(FailureMode::II),
        3 => Some(FailureMode::Mixed),
        _ => None,
    }
}

impl SolverState {
    fn of(s: &Solver) -> SolverState {
        let m = &s.model;
        SolverState {
            x: m.x.clone(),
            x_ref: m.x_ref.clone(),
            v: m.v.clone(),
            mass: m.mass.clone(),
            inv_x0: m.inv_x0.clone(),
            a0: m.a0.clone(),
            pairs: s.pairs.iter().map(|p| (p.a, p.b, p.slip)).collect(),
            buffer: s.buffer,
            travel: s.travel.min(f64::MAX), // JSON has no infinity; both force a detection
            detections: s.detections,
            time: s.time,
            step_count: s.step_count,
            work: s.ledger.work,
            dissipated: s.ledger.dissipated,
            inflation: s.inflation.as_ref().map(|i| (i.first, i.max_radius)),
            mass_scale: s.mass_scale,
            motion: s.motion.clone(),
            joints: m.fracture.as_ref().map(|fr| {
                fr.state
                    .iter()
                    .map(|st| (st.damage, st.broken, mode_code(st.mode)))
                    .collect()
            }),
            joints_broken: s.joints_broken,
            selective: s
                .weight_mass
                .as_ref()
                .map(|w| (s.tri_mass_factor.clone(), w.clone())),
        }
    }

    fn restore(self, s: &mut Solver) {
        s.set_motion(self.motion);
        let m = &mut s.model;
        m.x = self.x;
        m.x_ref = self.x_ref;
        m.v = self.v;
        m.mass = self.mass;
        m.inv_x0 = self.inv_x0;
        m.a0 = self.a0;
        s.pairs = self
            .pairs
            .into_iter()
            .map(|(a, b, slip)| Pair {
                a,
                b,
                slip,
                near: true, // the kernel decides, as for any pair
            })
            .collect();
        s.buffer = self.buffer;
        s.travel = self.travel;
        s.detections = self.detections;
        s.time = self.time;
        s.step_count = self.step_count;
        s.ledger.work = self.work;
        s.ledger.dissipated = self.dissipated;
        if let (Some(inf), Some((first, r))) = (s.inflation.as_mut(), self.inflation) {
            inf.first = first;
            inf.max_radius = r;
        }
        s.mass_scale = self.mass_scale;
        s.joints_broken = self.joints_broken;
        (s.tri_mass_factor, s.weight_mass) = match self.selective {
            Some((f, w)) => (f, Some(w)),
            None => (Vec::new(), None),
        };
        if let (Some(fr), Some(js)) = (s.model.fracture.as_mut(), self.joints) {
            for (st, (damage, broken, mode)) in fr.state.iter_mut().zip(js) {
                st.damage = damage;
                st.broken = broken;
                st.mode = mode_of(mode);
            }
            s.model.refresh_fracture();
        }
    }
}

#[derive(Serialize, Deserialize)]
pub struct Checkpoint {
    /// Identifies the case (all validated settings but the output folder and thread count).
    fingerprint: String,
    /// Index of the stage in progress.
    pub stage: usize,
    pub stage_state: StageState,
    solver: SolverState,
    energy: String,
    bodies: String,
    stress: String,
    frames: Vec<(f64, String)>,
    pub next_frame: Option<f64>,
    pub global_step: u64,
    /// Summary entries of the stages already finished.
    pub stages_done: Vec<StageSummary>,
    /// The stress–strain curve of the last finished compress stage (for the plot).
    pub last_curve: Option<(String, Vec<(f64, f64)>)>,
}

/// A case's fingerprint: FNV-1a of the debug form of every setting that shapes the results.
pub fn fingerprint(case: &Case) -> String {
    let text = format!(
        "{} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?}",
        case.run.seed,
        case.materials,
        case.contact,
        case.sample,
        case.mesh,
        case.bodies,
        case.fracture,
        case.solver,
        case.stages,
        case.output.frame_every,
        (
            &case.output.fields,
            &case.output.body_history,
            case.output.energy_every
        )
    );
    checksum(text.as_bytes())
}

/// Writes checkpoints for the run driver; remembers the finished stages' summaries.
pub struct Writer {
    pub path: PathBuf,
    pub fingerprint: String,
    pub stage: usize,
    pub stages_done: Vec<StageSummary>,
    pub last_curve: Option<(String, Vec<(f64, f64)>)>,
}

impl Writer {
    /// A writer for `case`'s checkpoint in its output folder, before the first stage.
    pub fn new(case: &Case) -> Writer {
        Writer {
            path: case.run.output.join(FILE),
            fingerprint: fingerprint(case),
            stage: 0,
            stages_done: Vec::new(),
            last_curve: None,
        }
    }
}

impl Saver for Writer {
    fn save(&mut self, s: &Solver, st: &StageState, ctx: &Context) -> Result<(), Failure> {
        let cp = Checkpoint {
            fingerprint: self.fingerprint.clone(),
            stage: self.stage,
            stage_state: st.clone(),
            solver: SolverState::of(s),
            energy: ctx.records.energy.clone(),
            bodies: ctx.records.bodies.clone(),
            stress: ctx.records.stress.clone(),
            frames: ctx.records.frames.clone(),
            next_frame: ctx.next_frame,
            global_step: ctx.global_step,
            stages_done: self.stages_done.clone(),
            last_curve: self.last_curve.clone(),
        };
        let text = serde_json::to_vec(&cp)
            .map_err(|e| RunError::Other(format!("cannot encode the checkpoint: {e}")))?;
        atomic::write(&self.path, &encode(&text))?;
        Ok(())
    }
}

/// Reads the checkpoint of `case` from its output folder.
pub fn read(case: &Case, dir: &Path) -> Result<Checkpoint, Failure> {
    let path = dir.join(FILE);
    let bad = |m: String| -> Failure {
        CaseError {
            file: Some(path.clone()),
            ..CaseError::new(m)
        }
        .into()
    };
    let bytes = std::fs::read(&path).map_err(|e| bad(format!("--resume: no checkpoint to resume from ({e}); set output.checkpoint_every and run first")))?;
    let payload =
        decode(&bytes).map_err(|e| bad(format!("--resume: refusing the checkpoint: {e}")))?;
    let cp: Checkpoint = serde_json::from_slice(payload)
        .map_err(|e| bad(format!("--resume: the checkpoint cannot be read: {e}")))?;
    if cp.fingerprint != fingerprint(case) {
        return Err(bad(
            "--resume: the checkpoint belongs to another case (or to other settings of this one)"
                .into(),
        ));
    }
    Ok(cp)
}

/// Puts the solver state of the checkpoint in `dir`, written by a run of `case`, into `s`, a
/// solver freshly built from the same case (as `--resume` does, without the records). Returns the
/// index of the stage in progress and its state. Benchmarks use it to start from a packing that a
/// real run produced.
pub fn load_solver(
    case: &Case,
    dir: &Path,
    s: &mut Solver,
) -> Result<(usize, StageState), Failure> {
    let cp = read(case, dir)?;
    cp.solver.restore(s);
    Ok((cp.stage, cp.stage_state))
}

/// Where a restored run continues.
pub struct Restored {
    pub stage: usize,
    pub stage_state: StageState,
    pub next_frame: Option<f64>,
    pub global_step: u64,
    pub stages_done: Vec<StageSummary>,
    pub last_curve: Option<(String, Vec<(f64, f64)>)>,
}

/// Puts a checkpoint's state into a freshly built solver and records.
pub fn restore(cp: Checkpoint, s: &mut Solver, records: &mut Records) -> Restored {
    cp.solver.restore(s);
    records.energy = cp.energy;
    records.bodies = cp.bodies;
    records.stress = cp.stress;
    records.frames = cp.frames;
    Restored {
        stage: cp.stage,
        stage_state: cp.stage_state,
        next_frame: cp.next_frame,
        global_step: cp.global_step,
        stages_done: cp.stages_done,
        last_curve: cp.last_curve,
    }
}

#[cfg(test)]
mod tests {
    use super::{decode, encode};

    /// A payload round-trips; a changed byte, a cut, another version or no header are refused.
    #[test]
    fn header_guards_the_payload() {
        let payload = br#"{"a":[1.5,2.25]}"#;
        let file = encode(payload);
        assert_eq!(decode(&file).unwrap(), payload);
        let mut bad = file.clone();
        let n = bad.len();
        bad[n - 3] ^= 1;
        assert!(decode(&bad).unwrap_err().contains("corrupted"));
        assert!(decode(&file[..n - 1]).unwrap_err().contains("truncated"));
        assert!(decode(payload)
            .unwrap_err()
            .contains("not an fdem checkpoint"));
        let text = String::from_utf8(file).unwrap();
        let other = text.replacen(env!("CARGO_PKG_VERSION"), "0.0.0-other", 1);
        assert!(decode(other.as_bytes())
            .unwrap_err()
            .contains("fdem 0.0.0-other"));
    }
}
