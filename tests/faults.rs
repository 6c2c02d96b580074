//! Fault tolerance (issue 15 item 4): runs killed by SIGKILL resume to the uninterrupted outputs
//! byte for byte, output folders that cannot be written (or stop being writable mid-run) stop the
//! run with a clear message and leave the last checkpoint whole, and bad checkpoints are refused.

use crate::util::*;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The confined block, shortened (about 63,000 steps, a few seconds), with frames and a
/// checkpoint every 2,000 steps.
fn block_case(d: &Dir, name: &str) {
    let path = format!("{}/configs/block_confined.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("output = \"../out/block_confined\"", "output = \"out\"")
        .replace("until_strain = 0.0002", "until_strain = 0.0001")
        .replace(
            "frame_every = 0\n",
            "frame_every = 0.0002\ncheckpoint_every = 2000\n",
        );
    assert!(text.contains("checkpoint_every = 2000"));
    d.write(name, &text);
}

/// Starts `fdem run CASE --quiet --output OUT [--resume]` in `d` without waiting.
fn spawn(d: &Dir, case: &str, out: &str, resume: bool) -> Child {
    let mut args = vec!["run", case, "--quiet", "--output", out];
    if resume {
        args.push("--resume");
    }
    Command::new(env!("CARGO_BIN_EXE_fdem"))
        .args(&args)
        .current_dir(d.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Every file of output folder `out` (relative path → bytes), but the checkpoint and temporary
/// files, and summary.json without its wall times (the checkpoint holds the finished stages'
/// timings).
fn outputs(d: &Dir, out: &str) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, map: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let name = p.strip_prefix(base).unwrap().display().to_string();
            let file = p.file_name().unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                walk(base, &p, map);
            } else if file == "summary.json" {
                let text = std::fs::read_to_string(&p).unwrap();
                let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
                strip_timings(&mut v, &[]);
                map.insert(name, v.to_string().into_bytes());
            } else if file != "checkpoint.json" && !file.starts_with('.') {
                map.insert(name, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut map = BTreeMap::new();
    walk(&d.path().join(out), &d.path().join(out), &mut map);
    map
}

fn assert_same_outputs(d: &Dir, a: &str, b: &str) {
    let (x, y) = (outputs(d, a), outputs(d, b));
    assert_eq!(
        x.keys().collect::<Vec<_>>(),
        y.keys().collect::<Vec<_>>(),
        "different files in {a} and {b}"
    );
    assert!(x.len() >= 8, "the run writes its outputs: {:?}", x.keys());
    for (k, v) in &x {
        assert!(*v == y[k], "{k} differs between {a} and {b}");
    }
}

/// A small seeded generator (xorshift64*) for the kill times.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Waits for `child` up to `limit`; None if it is still running.
fn wait_for(child: &mut Child, limit: Duration) -> Option<i32> {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if let Some(st) = child.try_wait().unwrap() {
            return Some(st.code().unwrap_or(-1));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    None
}

/// SIGKILL at seeded random times (so at random steps), then at the moment a checkpoint's
/// temporary file appears (during its write); each restart resumes from the last checkpoint
/// (or starts afresh before the first). The finished run's outputs equal the uninterrupted
/// run's byte for byte.
#[test]
fn killed_runs_resume_to_identical_outputs() {
    let d = Dir::new();
    block_case(&d, "b.toml");
    let t0 = Instant::now();
    let full = d.fdem(&["run", "b.toml", "--quiet", "--output", "full"]);
    assert_eq!(full.status.code(), Some(0), "{}", stderr(&full));
    let t_full = t0.elapsed().as_secs_f64();
    let cut = d.path().join("cut");
    let checkpoint = cut.join("checkpoint.json");
    let tmp = cut.join(".checkpoint.json.tmp");
    let mut rng = Rng(0x5eed_f00d_1234_5678);
    let (mut kills, mut in_write) = (0, 0);
    // random kill times, each 3–15 % of a whole run (so the chain stays short of the end)
    for _ in 0..4 {
        let mut c = spawn(&d, "b.toml", "cut", checkpoint.exists());
        let at = Duration::from_secs_f64((0.03 + 0.12 * rng.uniform()) * t_full);
        match wait_for(&mut c, at) {
            None => {
                c.kill().unwrap();
                c.wait().unwrap();
                kills += 1;
            }
            Some(code) => panic!("ended with {code} before its kill"),
        }
    }
    // kills during a checkpoint write: as soon as the temporary file is seen
    for _ in 0..6 {
        let mut c = spawn(&d, "b.toml", "cut", checkpoint.exists());
        let started = Instant::now();
        let mut seen = false;
        while started.elapsed() < Duration::from_secs(60) {
            if std::fs::symlink_metadata(&tmp).is_ok() {
                seen = true;
                break;
            }
            if c.try_wait().unwrap().is_some() {
                break;
            }
        }
        if !seen {
            let code = c.wait().unwrap().code();
            assert_eq!(code, Some(0), "a run without a kill finishes");
            break;
        }
        c.kill().unwrap();
        c.wait().unwrap();
        kills += 1;
        if tmp.exists() {
            in_write += 1; // killed before the rename: a partial temporary is left
        }
    }
    let last = d.fdem(&["run", "b.toml", "--quiet", "--output", "cut", "--resume"]);
    assert_eq!(last.status.code(), Some(0), "{}", stderr(&last));
    assert!(kills >= 6, "{kills} kills");
    assert!(in_write >= 1, "no kill landed inside a checkpoint write");
    eprintln!("{kills} kills, {in_write} during a checkpoint write");
    assert_same_outputs(&d, "full", "cut");
}

/// Runs `cmd` (a system tool) quietly; whether it succeeded.
fn tool(cmd: &str, args: &[&str]) -> bool {
    Command::new(cmd)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Clears the immutable attribute on drop (so the temporary folder can be removed).
struct Immutable(std::path::PathBuf);
impl Drop for Immutable {
    fn drop(&mut self) {
        tool("chattr", &["-i", self.0.to_str().unwrap()]);
    }
}

/// An output folder that cannot be written from the start is refused before the run (exit 2,
/// naming `run.output`); one that becomes unwritable mid-run (made immutable, which stops root
/// too) stops the run with exit 1 and a message naming the file, and the last checkpoint stays
/// whole: once writable again, `--resume` finishes with the uninterrupted outputs. Skipped
/// where `chattr +i` is not available (not root, or a file system without the attribute).
#[test]
fn unwritable_output_folder_stops_cleanly() {
    let d = Dir::new();
    block_case(&d, "b.toml");
    // a plain file where the folder should be
    d.write("taken", "a file");
    let o = d.fdem(&["run", "b.toml", "--quiet", "--output", "taken"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("cannot write the output folder"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let probe = d.path().join("probe");
    std::fs::create_dir(&probe).unwrap();
    if !tool("chattr", &["+i", probe.to_str().unwrap()]) {
        eprintln!("skipped the mid-run part: chattr +i is not available here");
        return;
    }
    let blocked = std::fs::write(probe.join("x"), "x").is_err();
    tool("chattr", &["-i", probe.to_str().unwrap()]);
    assert!(blocked, "an immutable folder refuses new files");

    let full = d.fdem(&["run", "b.toml", "--quiet", "--output", "full"]);
    assert_eq!(full.status.code(), Some(0), "{}", stderr(&full));
    let cut = d.path().join("cut");
    let checkpoint = cut.join("checkpoint.json");
    let mut c = spawn(&d, "b.toml", "cut", false);
    let t0 = Instant::now();
    while !checkpoint.exists() && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(checkpoint.exists(), "a checkpoint is written");
    let guard = Immutable(cut.clone());
    assert!(tool("chattr", &["+i", cut.to_str().unwrap()]));
    let saved = std::fs::read(&checkpoint).unwrap();
    let code = wait_for(&mut c, Duration::from_secs(60)).expect("the run stops");
    let mut err = String::new();
    std::io::Read::read_to_string(c.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("error: cannot write "), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        std::fs::read(&checkpoint).unwrap(),
        saved,
        "the last checkpoint is untouched"
    );
    drop(guard);
    let resumed = d.fdem(&["run", "b.toml", "--quiet", "--output", "cut", "--resume"]);
    assert_eq!(resumed.status.code(), Some(0), "{}", stderr(&resumed));
    assert_same_outputs(&d, "full", "cut");
}

/// Copies the regular files of `from` into `to`, recursively.
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let target = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_tree(&p, &target);
        } else {
            std::fs::copy(&p, &target).unwrap();
        }
    }
}

/// Unmounts on drop.
struct Mount(std::path::PathBuf);
impl Drop for Mount {
    fn drop(&mut self) {
        tool("umount", &[self.0.to_str().unwrap()]);
    }
}

/// A full disk (a 1 MiB tmpfs: the run's frames fill it mid-run) stops the run with exit 1 and
/// "No space left"; the checkpoint left there is whole, and resumed elsewhere it finishes with
/// the uninterrupted outputs. Skipped where a tmpfs cannot be mounted (not root, no
/// CAP_SYS_ADMIN).
#[test]
fn full_disk_stops_cleanly_and_keeps_the_checkpoint() {
    let d = Dir::new();
    block_case(&d, "b.toml");
    let disk = d.path().join("disk");
    std::fs::create_dir(&disk).unwrap();
    if !tool(
        "mount",
        &[
            "-t",
            "tmpfs",
            "-o",
            "size=1m",
            "tmpfs",
            disk.to_str().unwrap(),
        ],
    ) {
        eprintln!("skipped: cannot mount a tmpfs here");
        return;
    }
    let _mount = Mount(disk.clone());
    let o = d.fdem(&["run", "b.toml", "--quiet", "--output", "disk/out"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("error: cannot write "), "{err}");
    assert!(err.contains("No space left"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // the checkpoint left on the full disk resumes, elsewhere, to the full outputs
    assert!(
        disk.join("out/checkpoint.json").exists(),
        "a checkpoint was left"
    );
    copy_tree(&disk.join("out"), &d.path().join("cut"));
    let resumed = d.fdem(&["run", "b.toml", "--quiet", "--output", "cut", "--resume"]);
    assert_eq!(resumed.status.code(), Some(0), "{}", stderr(&resumed));
    let full = d.fdem(&["run", "b.toml", "--quiet", "--output", "full"]);
    assert_eq!(full.status.code(), Some(0), "{}", stderr(&full));
    assert_same_outputs(&d, "full", "cut");
}

/// Bad checkpoints are refused with exit 2 and a message that says why, never continued:
/// another case's, another fdem version's, an older format's, a truncated one and a corrupted
/// one.
#[test]
fn bad_checkpoints_are_refused() {
    let d = Dir::new();
    block_case(&d, "b.toml");
    let first = d.fdem(&["run", "b.toml", "--quiet", "--output", "good"]);
    assert_eq!(first.status.code(), Some(0), "{}", stderr(&first));
    let good = std::fs::read(d.path().join("good/checkpoint.json")).unwrap();
    let text = String::from_utf8(good.clone()).unwrap();
    let nl = text.find('\n').unwrap();
    let n = good.len();
    let mut corrupted = good.clone();
    // one digit of the payload changed, length unchanged
    let mut at = nl + 1 + text[nl + 1..].find("\"time\":").unwrap() + 7;
    while !corrupted[at].is_ascii_digit() || corrupted[at] == b'0' {
        at += 1;
    }
    corrupted[at] = if corrupted[at] == b'1' { b'2' } else { b'1' };
    let other_version = text.replacen(
        &format!("\"fdem\":\"{}\"", env!("CARGO_PKG_VERSION")),
        "\"fdem\":\"0.0.1\"",
        1,
    );
    assert_ne!(other_version, text);
    // a checkpoint of the previous format (3: before the last step's pair results were kept);
    // the header's checksum still matches its payload
    let old_format = text.replacen("\"format_version\":4,", "\"format_version\":3,", 1);
    assert_ne!(old_format, text);
    let cases: [(&str, Vec<u8>, &str); 5] = [
        ("truncated", good[..n / 2].to_vec(), "truncated"),
        ("corrupted", corrupted, "corrupted"),
        (
            "version",
            other_version.into_bytes(),
            "written by fdem 0.0.1",
        ),
        (
            "old_format",
            old_format.into_bytes(),
            "(checkpoint format 3); this is fdem",
        ),
        (
            "headerless",
            good[nl + 1..].to_vec(),
            "not an fdem checkpoint",
        ),
    ];
    for (name, bytes, why) in cases {
        std::fs::create_dir(d.path().join(name)).unwrap();
        std::fs::write(d.path().join(name).join("checkpoint.json"), bytes).unwrap();
        let o = d.fdem(&["run", "b.toml", "--quiet", "--output", name, "--resume"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(why), "{name}: {err}");
        assert!(
            err.contains("checkpoint.json"),
            "{name} names the file: {err}"
        );
        assert!(
            !d.path().join(name).join("stress_strain.csv").exists(),
            "{name}: nothing continued"
        );
    }
    // another case's checkpoint (another platen speed)
    let text = std::fs::read_to_string(d.path().join("b.toml")).unwrap();
    d.write(
        "other.toml",
        &text.replace("platen_velocity = 0.005", "platen_velocity = 0.004"),
    );
    let o = d.fdem(&[
        "run",
        "other.toml",
        "--quiet",
        "--output",
        "good",
        "--resume",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("belongs to another case"),
        "{}",
        stderr(&o)
    );
}
