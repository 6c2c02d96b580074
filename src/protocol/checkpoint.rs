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
use crate::case::Case;
use crate::error::{CaseError, Failure, RunError};
use crate::io::atomic;
use crate::io::record::Records;
use crate::io::summary::StageSummary;
use crate::model::Model;
use crate::solver::step::PairResult;
use crate::solver::{Solver, State};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The checkpoint's file name in the output folder.
pub const FILE: &str = "checkpoint.json";

/// Identifies a checkpoint file.
pub const FORMAT: &str = "fdem-checkpoint";
/// Layout version of the payload; bump it when [`Checkpoint`], [`State`] or [`Model`] change
/// (3: the model and the solver state serialized as they are; 4: and the last step's pair
/// results).
pub const FORMAT_VERSION: u32 = 4;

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

/// The whole evolving state of the solver: the model's arrays and the [`State`], serialized as
/// they are (the model's topology travels with its arrays), and the last step's pair results
/// that are not blank. Restoring rebuilds the rest ([`Solver::from_parts`]).
#[derive(Serialize, Deserialize)]
struct Evolving {
    model: Model,
    state: State,
    /// (pair index, result) of the last step, blank ones left out. The stages read them before
    /// the next step (settle's growth pause looks at the last step's overlaps, an energy
    /// reference takes its tangential energy), so a resumed run needs them as they were.
    pair_out: Vec<(u32, PairResult)>,
}

impl Evolving {
    fn of(s: &Solver) -> Evolving {
        let pair_out = (0u32..)
            .zip(s.pair_results())
            .filter(|(_, (_, r))| !r.is_blank())
            .map(|(i, (_, r))| (i, r))
            .collect();
        Evolving {
            model: s.model.clone(),
            state: s.state.clone(),
            pair_out,
        }
    }

    /// Replaces the evolving state of `s`, a solver freshly built from the same case (its
    /// configuration stays), and rebuilds the derived lists.
    fn restore(self, s: &mut Solver) {
        let config = s.config.clone();
        *s = Solver::from_parts(self.model, self.state, config);
        s.set_pair_results(self.pair_out);
    }
}

#[derive(Serialize, Deserialize)]
pub struct Checkpoint {
    /// Identifies the case (all validated settings but the output folder and thread count).
    fingerprint: String,
    /// Index of the stage in progress.
    pub stage: usize,
    pub stage_state: StageState,
    solver: Evolving,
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
            solver: Evolving::of(s),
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
    use super::{decode, encode, Evolving};
    use crate::solver::{build, Modes, Solver, StepSettings};

    /// A jointed block thrown onto a floor (sliding), under gravity.
    const CASE: &str = "[materials.rock]\ndensity = 2180.0\nyoung = 20e9\npoisson = 0.2\n\
        [[body]]\nname = \"block\"\npolygon = [[0.0, 0.00002], [0.05, 0.00002], [0.05, 0.03], [0.0, 0.03]]\nelement_size = 0.01\nvelocity = [1.0, -1.0]\n\
        [[body]]\nname = \"floor\"\npolygon = [[-0.02, -0.02], [0.07, -0.02], [0.07, 0.0], [-0.02, 0.0]]\nmotion = \"fixed\"\nelement_size = 0.04\n\
        [fracture]\ntensile_strength = 1e3\n";

    fn steps(s: &mut Solver, n: usize) {
        let set = StepSettings {
            dt: 0.2 * crate::solver::timestep::critical(s).min(),
            gravity: [0.0, -9.81e3],
            track_energy: true,
            measure: false,
            local_damping: 0.0,
            modes: Modes::DEFAULT,
        };
        for _ in 0..n {
            s.step(&set);
        }
    }

    fn bits(s: &Solver) -> Vec<u64> {
        let m = &s.model;
        let broken = m.fracture.as_ref().map(|f| f.broken_count()).unwrap_or(0);
        m.x.iter()
            .chain(&m.v)
            .flat_map(|p| [p[0].to_bits(), p[1].to_bits()])
            .chain([s.state.ledger.dissipated.to_bits(), broken as u64])
            .collect()
    }

    /// The evolving state through JSON into a fresh solver of the same case, and a benchmark
    /// copy, step on exactly as the original does (the derived lists rebuilt; a sliding contact
    /// and a pending detection included).
    #[test]
    fn a_restored_state_and_a_copy_step_on_identically() {
        let case = crate::case::from_text("t.toml", CASE).unwrap();
        let scene = crate::scene::build(&case).unwrap();
        let mut s = build::for_scene(&case, &scene);
        steps(&mut s, 300);
        s.state.travel = f64::INFINITY; // a detection pending
        let text = serde_json::to_string(&Evolving::of(&s)).unwrap();
        let mut restored = build::for_scene(&case, &scene);
        serde_json::from_str::<Evolving>(&text)
            .unwrap()
            .restore(&mut restored);
        assert_eq!(restored.state, s.state);
        assert_eq!(restored.pair_out, s.pair_out);
        // every pair of a restored state is near (`Pair::near`): compare the results pair by pair
        let results = |s: &Solver| s.pair_results().map(|(_, r)| r).collect::<Vec<_>>();
        assert_eq!(results(&restored), results(&s));
        assert_eq!(restored.derived.active_tris, s.derived.active_tris);
        let mut copy = s.clone_state();
        steps(&mut s, 100);
        steps(&mut restored, 100);
        steps(&mut copy, 100);
        let touching = s.pair_out.iter().filter(|r| r.touching).count();
        let broken = s.model.fracture.as_ref().unwrap().broken_count();
        let slipping = s.state.pairs.iter().filter(|p| p.slip != [0.0; 6]).count();
        let info = format!(
            "touching {touching}, slipping {slipping}, broken {broken}, pairs {}, t {}",
            s.state.pairs.len(),
            s.state.time
        );
        assert!(touching > 0 && slipping > 0, "{info}");
        assert_eq!(bits(&restored), bits(&s));
        assert_eq!(bits(&copy), bits(&s));
        assert_eq!(restored.model.surface, s.model.surface);
    }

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
