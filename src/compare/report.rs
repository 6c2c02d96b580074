//! What a comparison found: the largest difference of every compared column or field, the
//! structural problems (missing or extra files, columns, fields and rows), and the printed table.

use super::tolerance::Tolerance;
use std::collections::BTreeMap;
use std::fmt;

/// A structural difference between the folders: any of these fails the comparison.
#[derive(Clone, Debug, PartialEq)]
pub enum Problem {
    /// A file of the reference is not in the result.
    MissingFile(String),
    /// A file of the result is not in the reference.
    ExtraFile(String),
    /// A column (CSV), field (summary.json) or array (VTU) of the reference is not in the result.
    Missing { file: String, item: String },
    /// A column, field or array of the result is not in the reference.
    Extra { file: String, item: String },
    /// The same columns in another order.
    ColumnOrder { file: String },
    /// Another number of rows (CSV), points or cells (VTU), or array entries (summary.json).
    Count {
        file: String,
        what: String,
        reference: usize,
        result: usize,
    },
    /// A text value (or a number against a text) that differs.
    Text {
        file: String,
        item: String,
        row: Option<usize>,
        reference: String,
        result: String,
    },
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Problem::MissingFile(p) => {
                write!(f, "missing file: {p} (in the reference, not in the result)")
            }
            Problem::ExtraFile(p) => {
                write!(f, "extra file: {p} (in the result, not in the reference)")
            }
            Problem::Missing { file, item } => write!(
                f,
                "{file}: missing {item} (in the reference, not in the result)"
            ),
            Problem::Extra { file, item } => write!(
                f,
                "{file}: extra {item} (in the result, not in the reference)"
            ),
            Problem::ColumnOrder { file } => write!(f, "{file}: the same columns in another order"),
            Problem::Count {
                file,
                what,
                reference,
                result,
            } => {
                write!(
                    f,
                    "{file}: {reference} {what} in the reference, {result} in the result"
                )
            }
            Problem::Text {
                file,
                item,
                row,
                reference,
                result,
            } => {
                let at = row.map_or(String::new(), |r| format!(" row {r}"));
                write!(
                    f,
                    "{file}: {item}{at}: {reference:?} in the reference, {result:?} in the result"
                )
            }
        }
    }
}

/// The largest difference found in one column or field.
#[derive(Clone, Debug, PartialEq)]
pub struct Worst {
    pub file: String,
    /// Column (CSV), field path (summary.json) or `cell:NAME` / `point:NAME` / `points` (VTU).
    pub item: String,
    /// Data row (CSV: 1 is the first line after the header) or point or cell index (VTU).
    pub row: Option<usize>,
    pub reference: f64,
    pub result: f64,
    pub tolerance: Tolerance,
    /// |result − reference| / allowed: above 1 is outside the tolerance.
    pub excess: f64,
    /// How many values of this column are outside the tolerance.
    pub outside: usize,
    /// How many values of this column were compared.
    pub values: usize,
}

impl Worst {
    /// |result − reference|.
    pub fn abs_error(&self) -> f64 {
        (self.result - self.reference).abs()
    }
    /// |result − reference| / max(|reference|, |result|) (0 when both are 0).
    pub fn rel_error(&self) -> f64 {
        let m = self.reference.abs().max(self.result.abs());
        if m > 0.0 {
            self.abs_error() / m
        } else {
            0.0
        }
    }
}

/// Everything one comparison found.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// The files compared, relative to the folders, in order.
    pub files: Vec<String>,
    /// The largest difference of every column or field, keyed by (file, item).
    pub worst: BTreeMap<(String, String), Worst>,
    pub problems: Vec<Problem>,
    /// With `--allow-new`: the columns, fields and arrays the result adds (a newer fdem writes
    /// more), listed but not failing; without it they are [`Problem::Extra`].
    pub allow_new: bool,
    pub added: Vec<Problem>,
}

impl Report {
    /// A report that lists new columns, fields and arrays instead of failing on them.
    pub fn allowing_new(allow_new: bool) -> Report {
        Report {
            allow_new,
            ..Report::default()
        }
    }

    /// Records `item` of `file`, in the result and not in the reference. `new_key`: a column, an
    /// array, or a key of an object the reference has (not an array entry the reference lacks,
    /// such as a further stage or warning, which always fails).
    pub fn extra(&mut self, file: &str, item: String, new_key: bool) {
        let p = Problem::Extra {
            file: file.to_string(),
            item,
        };
        if self.allow_new && new_key {
            self.added.push(p);
        } else {
            self.problems.push(p);
        }
    }

    /// Records one numeric pair of `item` of `file` at `row`.
    pub fn value(
        &mut self,
        file: &str,
        item: &str,
        row: Option<usize>,
        a: f64,
        b: f64,
        t: Tolerance,
    ) {
        let excess = t.excess(a, b);
        let w = self
            .worst
            .entry((file.to_string(), item.to_string()))
            .or_insert_with(|| Worst {
                file: file.to_string(),
                item: item.to_string(),
                row,
                reference: a,
                result: b,
                tolerance: t,
                excess,
                outside: 0,
                values: 0,
            });
        w.values += 1;
        if !t.accepts(a, b) {
            w.outside += 1;
        }
        if excess > w.excess {
            (w.row, w.reference, w.result, w.tolerance, w.excess) = (row, a, b, t, excess);
        }
    }

    /// How many values lie outside their tolerance.
    pub fn outside(&self) -> usize {
        self.worst.values().map(|w| w.outside).sum()
    }

    /// How many numeric values were compared.
    pub fn values(&self) -> usize {
        self.worst.values().map(|w| w.values).sum()
    }

    /// Within tolerance, with no structural problem.
    pub fn passed(&self) -> bool {
        self.outside() == 0 && self.problems.is_empty()
    }

    /// The columns or fields whose largest difference is not zero, the worst first (outside the
    /// tolerance before inside, then by excess; ties in file and item order).
    pub fn largest(&self) -> Vec<&Worst> {
        let mut v: Vec<&Worst> = self.worst.values().filter(|w| w.excess > 0.0).collect();
        v.sort_by(|a, b| b.excess.total_cmp(&a.excess));
        v
    }

    /// One line for the end of the table.
    pub fn verdict(&self) -> String {
        let added = match self.added.len() {
            0 => String::new(),
            n => format!(" ({n} new in the result, allowed)"),
        };
        format!(
            "{} files, {} values compared: {} outside the tolerance, {} structural differences{added}",
            self.files.len(),
            self.values(),
            self.outside(),
            self.problems.len()
        )
    }
}

/// Rows of the table at most (the worst ones).
pub const TABLE_ROWS: usize = 20;

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for p in &self.problems {
            writeln!(f, "{p}")?;
        }
        for p in &self.added {
            writeln!(f, "{p}: allowed (--allow-new)")?;
        }
        let rows = self.largest();
        if rows.is_empty() {
            writeln!(f, "every compared value is identical")?;
        } else {
            writeln!(
                f,
                "{:<24} {:<28} {:>6} {:>24} {:>24} {:>10} {:>10} {:>5}",
                "file", "column", "row", "reference", "result", "rel err", "abs err", ""
            )?;
            for w in rows.iter().take(TABLE_ROWS) {
                let row = w.row.map_or("-".to_string(), |r| r.to_string());
                let flag = if w.outside > 0 { "FAIL" } else { "ok" };
                writeln!(
                    f,
                    "{:<24} {:<28} {:>6} {:>24e} {:>24e} {:>10.3e} {:>10.3e} {:>5}",
                    w.file,
                    w.item,
                    row,
                    w.reference,
                    w.result,
                    w.rel_error(),
                    w.abs_error(),
                    flag
                )?;
            }
            if rows.len() > TABLE_ROWS {
                writeln!(
                    f,
                    "... and {} more columns with smaller differences",
                    rows.len() - TABLE_ROWS
                )?;
            }
            for w in rows.iter().filter(|w| w.outside > 0) {
                writeln!(
                    f,
                    "{} {}: {} of {} values outside rtol {:e}, atol {:e}",
                    w.file, w.item, w.outside, w.values, w.tolerance.rtol, w.tolerance.atol
                )?;
            }
        }
        writeln!(f, "{}", self.verdict())
    }
}
