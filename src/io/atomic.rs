//! Whole-or-nothing file writes: write `.NAME.tmp` in the target folder, flush, rename, then
//! flush the folder (so that the rename survives a crash where the file system allows). A write
//! that fails (folder not writable, disk full) removes its temporary and leaves the previous
//! file whole; a process killed mid-write leaves at most a stale `.NAME.tmp`, which the next
//! write of NAME replaces.

use crate::error::RunError;
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically (same-folder temporary file, then rename).
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp"));
    let res = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_data()?;
        std::fs::rename(&tmp, path)?;
        // best effort: some file systems cannot open or flush a folder
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    res.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        RunError::io(format!("cannot write {}", path.display()), e)
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn writes_whole_file_and_leaves_no_temporary() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.txt");
        super::write(&p, b"hello").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"hello");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
        assert!(super::write(&d.path().join("missing/b.txt"), b"x").is_err());
    }
}
