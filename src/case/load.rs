//! Reading a case file: TOML text → spanned table → `--set` overrides → [`RawCase`].
//!
//! The table keeps the byte span of every key and value, so that every later error — a syntax
//! error, an unknown key, a wrong type, a value out of range — can name the line and column
//! ([`Source::error`]). Values set on the command line carry no position in the file and their
//! errors name the `--set` argument instead.

use super::raw::RawCase;
use crate::error::{CaseError, Origin};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// The text of a case file and where each of its keys is.
#[derive(Debug, Clone)]
pub struct Source {
    /// The case file's path as given (a name for a case held in memory).
    pub file: PathBuf,
    /// The file's text.
    pub text: String,
    /// Display key path (`sample.porosity`, `stage.load.kind`, `stage[2].kind`) → span of the value.
    spans: BTreeMap<String, Range<usize>>,
    /// Key paths set with `--set`, with the argument as given.
    overrides: Vec<(String, String)>,
}

impl Source {
    /// A source for a case built in code (tests, `fdem verify`): no file, no positions.
    pub fn synthetic(name: &str) -> Self {
        Source {
            file: PathBuf::from(name),
            text: String::new(),
            spans: BTreeMap::new(),
            overrides: Vec::new(),
        }
    }

    fn line_col(&self, offset: usize) -> (usize, usize) {
        let before = &self.text[..offset.min(self.text.len())];
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        (line, col)
    }

    /// The value of `key` as written in the file, shortened to one line.
    fn value_text(&self, key: &str) -> Option<String> {
        let r = self.spans.get(key)?;
        let s = self.text.get(r.clone())?.trim();
        let one: String = s.split_whitespace().collect::<Vec<_>>().join(" ");
        Some(if one.chars().count() > 60 {
            format!("{}…", one.chars().take(57).collect::<String>())
        } else {
            one
        })
    }

    /// An error about `key`, located in the file (or at its `--set`), showing the written value.
    pub fn error(&self, key: &str, message: impl Into<String>) -> CaseError {
        self.error_at(key, None, message)
    }

    /// Like [`Source::error`] with a known byte span (from the TOML parser).
    pub fn error_at(
        &self,
        key: &str,
        span: Option<Range<usize>>,
        message: impl Into<String>,
    ) -> CaseError {
        let file = Some(self.file.clone());
        for (path, arg) in self.overrides.iter().rev() {
            let within = |a: &str, b: &str| {
                a.strip_prefix(b)
                    .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
            };
            if key == path || within(key, path) || within(path, key) {
                return CaseError {
                    file,
                    origin: Origin::Set(arg.clone()),
                    key: Some(key.to_string()),
                    value: None,
                    message: message.into(),
                };
            }
        }
        let span = span
            .filter(|s| s.start <= self.text.len())
            .or_else(|| self.spans.get(key).cloned());
        let (origin, value) = match span {
            Some(s) => {
                let (line, col) = self.line_col(s.start);
                (Origin::File { line, col }, self.value_text(key))
            }
            None => (Origin::Whole, None),
        };
        CaseError {
            file,
            origin,
            key: if key.is_empty() {
                None
            } else {
                Some(key.to_string())
            },
            value,
            message: message.into(),
        }
    }
}

/// A span no text has: marks keys and values that came from `--set`.
fn mark(text: &str) -> Range<usize> {
    text.len() + 1..text.len() + 1
}

/// Reads and parses `path`, applies `--set` arguments, and deserializes the raw case.
pub fn load_raw(path: &Path, sets: &[String]) -> Result<(Source, RawCase), CaseError> {
    let text = std::fs::read_to_string(path).map_err(|e| CaseError {
        file: Some(path.to_path_buf()),
        origin: Origin::Whole,
        key: None,
        value: None,
        message: format!("cannot read the case file: {e}"),
    })?;
    parse_raw(path, &text, sets)
}

/// Like [`load_raw`] for text already in memory.
pub fn parse_raw(path: &Path, text: &str, sets: &[String]) -> Result<(Source, RawCase), CaseError> {
    let mut src = Source {
        file: path.to_path_buf(),
        text: text.to_string(),
        spans: BTreeMap::new(),
        overrides: Vec::new(),
    };
    let mut root = DeTable::parse(text).map_err(|e| syntax_error(&src, &e))?;
    // Split every `--set` into key and value first, so that values borrow from one place.
    let mut pairs = Vec::new();
    for arg in sets {
        let Some((k, v)) = arg.split_once('=') else {
            return Err(set_error(
                arg,
                "expected KEY=VALUE, e.g. --set sample.porosity=0.2",
            ));
        };
        let k = k.trim();
        if k.is_empty() || k.split('.').any(|s| s.is_empty()) {
            return Err(set_error(
                arg,
                "the key must be a dotted path such as sample.porosity",
            ));
        }
        pairs.push((arg, k, v.trim()));
    }
    for (arg, key, value) in &pairs {
        for path in apply_set(root.get_mut(), text, arg, key, value)? {
            src.overrides.push((path, arg.to_string()));
        }
    }
    record_spans(&mut src.spans, "", root.get_ref(), text.len());
    let de = toml::de::Deserializer::from(root);
    let raw: RawCase = serde_path_to_error::deserialize(de).map_err(|e| {
        let key = display_path(e.path(), &src);
        let span = e.inner().span();
        src.error_at(&key, span, tidy_message(e.inner().message()))
    })?;
    Ok((src, raw))
}

fn set_error(arg: &str, message: &str) -> CaseError {
    CaseError {
        file: None,
        origin: Origin::Set(arg.to_string()),
        key: None,
        value: None,
        message: message.to_string(),
    }
}

fn syntax_error(src: &Source, e: &toml::de::Error) -> CaseError {
    let origin = match e.span() {
        Some(s) => {
            let (line, col) = src.line_col(s.start);
            Origin::File { line, col }
        }
        None => Origin::Whole,
    };
    CaseError {
        file: Some(src.file.clone()),
        origin,
        key: None,
        value: None,
        message: format!("TOML syntax error: {}", e.message().trim()),
    }
}

/// Serde's type names → words a user reads.
fn tidy_message(m: &str) -> String {
    m.trim()
        .replace("expected f64", "expected a number")
        .replace("expected u64", "expected a non-negative integer")
        .replace("expected u32", "expected a non-negative integer")
        .replace("expected i64", "expected an integer")
        .replace("expected a sequence", "expected an array")
        .replace("expected a string", "expected a string in quotes")
}

/// serde's path (`stage[1].kind`) in the form users write (`stage.load.kind` when the stage has a name).
fn display_path(p: &serde_path_to_error::Path, src: &Source) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in p.iter() {
        match seg {
            Segment::Seq { index } => {
                let indexed = format!("{out}[{index}]");
                // prefer the element's name if it has one
                let name_key = format!("{indexed}.name");
                match src
                    .spans
                    .get(&name_key)
                    .and_then(|r| src.text.get(r.clone()))
                {
                    Some(n) if out == "stage" || out == "body" => {
                        out = format!("{out}.{}", n.trim().trim_matches('"'));
                    }
                    _ => out = indexed,
                }
            }
            Segment::Map { key } | Segment::Enum { variant: key } => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(key);
            }
            Segment::Unknown => {}
        }
    }
    out
}

/// Records the span of every value under `prefix`; named elements of arrays of tables are
/// recorded both as `stage[1]…` and `stage.load…`.
fn record_spans(
    spans: &mut BTreeMap<String, Range<usize>>,
    prefix: &str,
    t: &DeTable<'_>,
    len: usize,
) {
    for (k, v) in t.iter() {
        let path = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        record_value(spans, &path, v, len);
    }
}

fn record_value(
    spans: &mut BTreeMap<String, Range<usize>>,
    path: &str,
    v: &Spanned<DeValue<'_>>,
    len: usize,
) {
    if v.span().start <= len {
        spans.insert(path.to_string(), v.span());
    }
    match v.get_ref() {
        DeValue::Table(t) => record_spans(spans, path, t, len),
        DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                let indexed = format!("{path}[{i}]");
                record_value(spans, &indexed, item, len);
                if let DeValue::Table(t) = item.get_ref() {
                    if let Some(n) = t.get("name").and_then(|n| n.get_ref().as_str()) {
                        record_value(spans, &format!("{path}.{n}"), item, len);
                    }
                }
            }
        }
        _ => {}
    }
}

/// `v` with every nested key and value marked as set on the command line ([`mark`]): the
/// parser's spans of a `--set` value are offsets into the argument, not into the file.
fn remark<'a>(v: DeValue<'a>, m: &Range<usize>) -> DeValue<'a> {
    match v {
        DeValue::Array(a) => DeValue::Array(
            a.into_iter()
                .map(|x| Spanned::new(m.clone(), remark(x.into_inner(), m)))
                .collect(),
        ),
        DeValue::Table(t) => {
            let mut out = DeTable::new();
            for (k, x) in t {
                out.insert(
                    Spanned::new(m.clone(), k.into_inner()),
                    Spanned::new(m.clone(), remark(x.into_inner(), m)),
                );
            }
            DeValue::Table(out)
        }
        other => other,
    }
}

/// Applies one `--set key=value` to the table; returns the key paths it set: as written, and
/// for an element of an array of tables also by index (`stage[0].duration`, the form errors
/// about an unnamed stage use).
fn apply_set<'a>(
    root: &mut DeTable<'a>,
    text: &str,
    arg: &'a str,
    key: &'a str,
    value: &'a str,
) -> Result<Vec<String>, CaseError> {
    let parsed = match DeValue::parse(value) {
        Ok(v) => remark(v.into_inner(), &mark(text)),
        // A bare word (`--set run.name=trial3`) is taken as a string.
        Err(_)
            if !value.is_empty()
                && value
                    .chars()
                    .all(|c| c.is_alphanumeric() || "-_./".contains(c)) =>
        {
            DeValue::String(value.into())
        }
        Err(e) => {
            return Err(set_error(
                arg,
                &format!("the value is not a TOML value: {}", e.message().trim()),
            ));
        }
    };
    let segs: Vec<&'a str> = key.split('.').collect();
    let mut indexed: Vec<String> = Vec::new();
    let mut table = root;
    let mut i = 0;
    while i + 1 < segs.len() {
        let seg = segs[i];
        let entry = table
            .entry(Spanned::new(mark(text), seg.into()))
            .or_insert_with(|| Spanned::new(mark(text), DeValue::Table(DeTable::new())));
        table = match entry.get_mut() {
            DeValue::Table(t) => t,
            DeValue::Array(a) => {
                let name = segs[i + 1];
                // a stage without a `name` is named after its kind (`docs/case-format.md`)
                let named = |t: &DeTable, field: &str| {
                    t.get(field).and_then(|n| n.get_ref().as_str()) == Some(name)
                };
                let found = a.iter_mut().enumerate().find(|(_, item)| {
                    matches!(item.get_ref(), DeValue::Table(t)
                        if named(t, "name")
                            || seg == "stage" && t.get("name").is_none() && named(t, "kind"))
                });
                let found = found.map(|(at, f)| {
                    indexed.push(format!("{}[{at}]", segs[..=i].join(".")));
                    indexed.extend(segs[i + 2..].iter().map(|s| s.to_string()));
                    f
                });
                i += 1;
                match found.map(|f| f.get_mut()) {
                    Some(DeValue::Table(t)) => t,
                    _ => {
                        return Err(set_error(
                            arg,
                            &format!("there is no [[{seg}]] with name = \"{name}\" (address an element of [[{seg}]] by its name)"),
                        ))
                    }
                }
            }
            _ => {
                return Err(set_error(
                    arg,
                    &format!("{} is a value, not a table", segs[..=i].join(".")),
                ))
            }
        };
        if i + 1 >= segs.len() {
            return Err(set_error(arg, "the key names a table, not a value"));
        }
        i += 1;
    }
    table.insert(
        Spanned::new(mark(text), segs[segs.len() - 1].into()),
        Spanned::new(mark(text), parsed),
    );
    // The normalised path: array-of-tables elements by name, as users address them.
    let mut paths = vec![segs.join(".")];
    if !indexed.is_empty() {
        paths.push(indexed.join("."));
    }
    Ok(paths)
}
