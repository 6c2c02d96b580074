//! The module graph has no cycles (`docs/architecture.md`): a top-level module of `src/` may use
//! another only if that one does not, directly or through others, use it back. Read from the
//! sources: every `crate::NAME` outside comments and test code.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn rust_files(p: &Path, out: &mut Vec<PathBuf>) {
    if p.is_dir() {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(p)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for e in entries {
            rust_files(&e, out);
        }
    } else if p.extension().is_some_and(|e| e == "rs") {
        out.push(p.to_path_buf());
    }
}

/// Test code does not count: files named `tests.rs` or `*_tests.rs`, and everything after a
/// `#[cfg(test)]` that opens a module.
fn production_lines(path: &Path) -> Vec<String> {
    let name = path.file_name().unwrap().to_string_lossy();
    if name == "tests.rs" || name.ends_with("_tests.rs") {
        return Vec::new();
    }
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = Vec::new();
    let mut it = text.lines().peekable();
    while let Some(l) = it.next() {
        if l.trim() == "#[cfg(test)]"
            && it
                .peek()
                .is_some_and(|n| n.trim_start().starts_with("mod "))
        {
            if it.peek().is_some_and(|n| n.trim_end().ends_with(';')) {
                it.next(); // `mod tests;` — the file itself is skipped by its name
                continue;
            }
            break;
        }
        let code = l.split("//").next().unwrap_or("");
        lines.push(code.to_string());
    }
    lines
}

/// module → the modules it uses.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    let mods: Vec<String> = lib
        .lines()
        .filter_map(|l| {
            l.strip_prefix("pub mod ")
                .or_else(|| l.strip_prefix("pub(crate) mod "))
        })
        .map(|l| l.trim_end_matches(';').to_string())
        .collect();
    let mut g = BTreeMap::new();
    for m in &mods {
        let mut files = Vec::new();
        let dir = src.join(m);
        if dir.is_dir() {
            rust_files(&dir, &mut files);
        } else {
            files.push(src.join(format!("{m}.rs")));
        }
        let mut uses = BTreeSet::new();
        for f in &files {
            for l in production_lines(f) {
                for (i, _) in l.match_indices("crate::") {
                    let rest = &l[i + 7..];
                    let name: String = rest
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                        .collect();
                    if mods.contains(&name) && &name != m {
                        uses.insert(name);
                    }
                }
                // `use crate::{a, b}` groups
                if let Some(p) = l.find("crate::{") {
                    for part in l[p + 8..].split(['}', ',']) {
                        let name = part.trim().split("::").next().unwrap_or("").to_string();
                        if mods.contains(&name) && &name != m {
                            uses.insert(name);
                        }
                    }
                }
            }
        }
        g.insert(m.clone(), uses);
    }
    g
}

#[test]
fn no_cycles_between_top_level_modules() {
    let g = graph();
    assert!(g.len() > 10, "read {} modules", g.len());
    // Kahn's algorithm: repeatedly take the modules that use nothing left
    let mut left = g.clone();
    let mut order = Vec::new();
    while !left.is_empty() {
        let free: Vec<String> = left
            .iter()
            .filter(|(_, u)| u.iter().all(|x| !left.contains_key(x)))
            .map(|(m, _)| m.clone())
            .collect();
        assert!(
            !free.is_empty(),
            "a cycle among {:?} (order so far {order:?})",
            left
        );
        for m in free {
            left.remove(&m);
            order.push(m);
        }
    }
    // the pipeline's direction: the kernels never reach up to the layers that drive them
    for (low, high) in [
        ("geom", "case"),
        ("model", "solver"),
        ("fem", "solver"),
        ("contact", "solver"),
        ("solver", "protocol"),
        ("solver", "io"),
        ("protocol", "cli"),
        ("io", "protocol"),
        ("verify", "cli"),
    ] {
        assert!(!g[low].contains(high), "{low} uses {high}");
    }
}
