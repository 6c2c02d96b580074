//! CSV files by column and row: the same header, the same number of rows, every number within
//! its column's tolerance, every text field (a body name) equal. fdem's CSV files are plain:
//! a header line, comma-separated fields, no quoting.

use super::report::{Problem, Report};
use super::tolerance::Tolerances;
use crate::error::CaseError;

/// One parsed CSV file: its header and its data rows.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

/// Splits `text` (the file `path`) into header and rows; a row with another number of fields
/// than the header is an unreadable file (exit 2), named with its line.
fn parse(path: &str, text: &str) -> Result<Table, CaseError> {
    let mut lines = text.lines();
    let header: Vec<String> = match lines.next() {
        Some(h) if !h.trim().is_empty() => h.split(',').map(|s| s.trim().to_string()).collect(),
        _ => Vec::new(),
    };
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let row: Vec<String> = line.split(',').map(|s| s.trim().to_string()).collect();
        if row.len() != header.len() {
            return Err(CaseError::new(format!(
                "{path}:{}: {} fields, the header has {}",
                i + 2,
                row.len(),
                header.len()
            )));
        }
        rows.push(row);
    }
    Ok(Table { header, rows })
}

/// Compares the CSV file `name` (relative path) of the two folders, given as text;
/// `ref_path` and `res_path` name them in errors.
pub fn compare(
    name: &str,
    (ref_path, reference): (&str, &str),
    (res_path, result): (&str, &str),
    tol: &Tolerances,
    report: &mut Report,
) -> Result<(), CaseError> {
    let (a, b) = (parse(ref_path, reference)?, parse(res_path, result)?);
    let pos = |h: &[String], c: &str| h.iter().position(|x| x == c);
    for c in a.header.iter().filter(|c| pos(&b.header, c).is_none()) {
        report.problems.push(Problem::Missing {
            file: name.to_string(),
            item: format!("column {c}"),
        });
    }
    for c in b.header.iter().filter(|c| pos(&a.header, c).is_none()) {
        report.extra(name, format!("column {c}"), true);
    }
    let common: Vec<(usize, usize, &String)> = a
        .header
        .iter()
        .enumerate()
        .filter_map(|(i, c)| pos(&b.header, c).map(|j| (i, j, c)))
        .collect();
    if common.windows(2).any(|w| w[1].1 < w[0].1) {
        report.problems.push(Problem::ColumnOrder {
            file: name.to_string(),
        });
    }
    if a.rows.len() != b.rows.len() {
        report.problems.push(Problem::Count {
            file: name.to_string(),
            what: "rows".to_string(),
            reference: a.rows.len(),
            result: b.rows.len(),
        });
    }
    for &(i, j, col) in &common {
        if tol.ignored(name, col) {
            continue;
        }
        let t = tol.get(name, col);
        for (r, (ra, rb)) in a.rows.iter().zip(&b.rows).enumerate() {
            let (x, y) = (&ra[i], &rb[j]);
            match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(x), Ok(y)) => report.value(name, col, Some(r + 1), x, y, t),
                _ if x == y => {}
                _ => report.problems.push(Problem::Text {
                    file: name.to_string(),
                    item: col.clone(),
                    row: Some(r + 1),
                    reference: x.clone(),
                    result: y.clone(),
                }),
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::tolerance::Tolerance;

    fn run(a: &str, b: &str) -> Report {
        let mut r = Report::default();
        let t = Tolerances::uniform(Tolerance::default());
        compare("s.csv", ("ref/s.csv", a), ("res/s.csv", b), &t, &mut r).unwrap();
        r
    }

    #[test]
    fn names_the_column_and_row_of_the_largest_difference() {
        let r = run(
            "step,stress,body\n0,1.0,top\n1,2.0,top\n2,3.0,top\n",
            "step,stress,body\n0,1.0,top\n1,2.5,top\n2,3.000000001,top\n",
        );
        assert!(!r.passed());
        let w = &r.largest()[0];
        assert_eq!((w.item.as_str(), w.row), ("stress", Some(2)));
        assert_eq!((w.reference, w.result, w.outside), (2.0, 2.5, 1));
        assert_eq!(r.values(), 6);
    }

    #[test]
    fn header_rows_and_text_differences_are_problems() {
        let r = run("a,b\n1,2\n", "a,c\n1,2\n3,4\n");
        assert!(r.problems.contains(&Problem::Missing {
            file: "s.csv".into(),
            item: "column b".into()
        }));
        assert!(r.problems.contains(&Problem::Extra {
            file: "s.csv".into(),
            item: "column c".into()
        }));
        assert!(r.problems.iter().any(|p| matches!(
            p,
            Problem::Count {
                reference: 1,
                result: 2,
                ..
            }
        )));
        let r = run("a,b\n1,top\n", "b,a\n1,wall\n");
        assert!(r.problems.contains(&Problem::ColumnOrder {
            file: "s.csv".into()
        }));
        assert!(r
            .problems
            .iter()
            .any(|p| matches!(p, Problem::Text { row: Some(1), .. })));
        let mut r = Report::default();
        let t = Tolerances::uniform(Tolerance::default());
        let e = compare(
            "s.csv",
            ("ref/s.csv", "a,b\n1\n"),
            ("x", "a,b\n"),
            &t,
            &mut r,
        );
        assert!(e.unwrap_err().to_string().contains("ref/s.csv:2: 1 fields"));
    }
}
