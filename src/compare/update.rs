//! `fdem compare --update`: re-mint the reference folder from the result, keeping every file of
//! the reference that the comparison does not read (`compare.toml`, a README, the case file).
//!
//! The new reference is built whole in a hidden folder beside it, then swapped in by two renames
//! (reference → `.NAME.fdem-old`, new → reference) and the old one removed: a crash leaves either
//! the old or the new reference whole (in the worst case under `.NAME.fdem-old`), never a mix.

use super::{covered, selected, walk, Options};
use crate::error::CaseError;
use std::path::{Path, PathBuf};

fn io(what: String) -> impl FnOnce(std::io::Error) -> CaseError {
    move |e| CaseError::new(format!("{what}: {e}"))
}

/// A hidden sibling of `dir` with suffix `tag`.
fn sibling(dir: &Path, tag: &str) -> Result<PathBuf, CaseError> {
    let name = dir.file_name().ok_or_else(|| {
        CaseError::new(format!("cannot re-mint {}: no folder name", dir.display()))
    })?;
    let parent = dir
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    Ok(parent.join(format!(".{}.fdem-{tag}", name.to_string_lossy())))
}

fn copy(from: &Path, to: &Path) -> Result<(), CaseError> {
    if let Some(d) = to.parent() {
        std::fs::create_dir_all(d).map_err(io(format!("cannot create {}", d.display())))?;
    }
    std::fs::copy(from, to).map_err(io(format!(
        "cannot copy {} to {}",
        from.display(),
        to.display()
    )))?;
    Ok(())
}

fn remove(dir: &Path) -> Result<(), CaseError> {
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(io(format!("cannot remove {}", dir.display())))?;
    }
    Ok(())
}

/// Replaces the files of `reference` that a comparison with `opts` covers by those it reads in
/// `result`; a missing reference folder is created (in a folder that exists). Returns the files copied from the result.
pub fn update(reference: &Path, result: &Path, opts: &Options) -> Result<Vec<String>, CaseError> {
    let res_files = walk(result)?;
    let fresh = selected(&res_files, opts);
    let kept: Vec<String> = if reference.is_dir() {
        walk(reference)?
            .into_iter()
            .filter(|f| {
                !covered(f, opts.frames) || !(opts.only.is_empty() || opts.only.contains(f))
            })
            .collect()
    } else {
        Vec::new()
    };
    let stage = sibling(reference, "new")?;
    if let Some(parent) = stage.parent().filter(|p| !p.is_dir()) {
        return Err(CaseError::new(format!(
            "cannot create the reference {}: no folder {}",
            reference.display(),
            parent.display()
        )));
    }
    remove(&stage)?;
    std::fs::create_dir_all(&stage).map_err(io(format!("cannot create {}", stage.display())))?;
    let built = (|| {
        for f in &kept {
            copy(&reference.join(f), &stage.join(f))?;
        }
        for f in &fresh {
            copy(&result.join(f), &stage.join(f))?;
        }
        Ok(())
    })();
    if let Err(e) = built {
        let _ = std::fs::remove_dir_all(&stage);
        return Err(e);
    }
    if reference.is_dir() {
        let old = sibling(reference, "old")?;
        remove(&old)?;
        std::fs::rename(reference, &old)
            .map_err(io(format!("cannot move {} aside", reference.display())))?;
        std::fs::rename(&stage, reference).map_err(io(format!(
            "cannot move the new reference into {} (the old one is in {})",
            reference.display(),
            old.display()
        )))?;
        remove(&old)?;
    } else {
        std::fs::rename(&stage, reference)
            .map_err(io(format!("cannot create {}", reference.display())))?;
    }
    Ok(fresh)
}
