//! The stress at fixed strains, read off a replica's `stress_strain.csv`.

/// The strains (absolute, 0.0025 = 0.25 %) at which every replica's stress is read, and the names
/// of those quantities in `ensemble.json` and `ensemble.csv`.
pub const STRAINS: [(f64, &str); 4] = [
    (0.0025, "stress_at_0.25pct"),
    (0.005, "stress_at_0.5pct"),
    (0.01, "stress_at_1pct"),
    (0.02, "stress_at_2pct"),
];

/// Reads the `strain` and `stress` columns (found by name in the header; other columns are
/// ignored) of a `stress_strain.csv` text, in row order. On a malformed file, the error names the
/// 1-based line and what is wrong.
pub fn parse(text: &str) -> Result<Vec<(f64, f64)>, (usize, String)> {
    Ok(columns(text, &["strain", "stress"])?
        .into_iter()
        .map(|r| (r[0], r[1]))
        .collect())
}

/// Reads the columns `names` (found by name in the header, in that order) of a CSV text, one
/// vector per non-empty row. On a malformed file, the error names the 1-based line and what is
/// wrong.
pub fn columns(text: &str, names: &[&str]) -> Result<Vec<Vec<f64>>, (usize, String)> {
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let index = names
        .iter()
        .map(|name| {
            cols.iter()
                .position(|c| c == name)
                .ok_or((1, format!("the header has no `{name}` column: {header}")))
        })
        .collect::<Result<Vec<usize>, _>>()?;
    let mut out = Vec::new();
    for (k, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        let row = index
            .iter()
            .zip(names)
            .map(|(&i, name)| {
                let f = fields.get(i).map(|s| s.trim()).unwrap_or("");
                f.parse::<f64>()
                    .map_err(|_| (k + 2, format!("{name} = \"{f}\" is not a number")))
            })
            .collect::<Result<Vec<f64>, _>>()?;
        out.push(row);
    }
    Ok(out)
}

/// The stress where the curve first reaches `strain`, interpolated linearly between the two rows
/// around it: with rows (ε₀, σ₀), (ε₁, σ₁), ε₀ < ε ≤ ε₁, σ = σ₀ + (σ₁ − σ₀)(ε − ε₀)/(ε₁ − ε₀).
/// `None` where the curve never reaches it (or starts beyond it, with no row before).
pub fn stress_at(points: &[(f64, f64)], strain: f64) -> Option<f64> {
    let i = points.iter().position(|p| p.0 >= strain)?;
    let (e1, s1) = points[i];
    if e1 == strain {
        return Some(s1);
    }
    let (e0, s0) = *points.get(i.checked_sub(1)?)?;
    Some(s0 + (s1 - s0) * (strain - e0) / (e1 - e0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_between_the_rows_around_the_strain() {
        let pts = [(0.0, 0.0), (0.002, 1.0e6), (0.004, 5.0e6), (0.006, 6.0e6)];
        // 0.0025 lies a quarter of the way from 0.002 to 0.004: 1e6 + 0.25·4e6 = 2e6
        assert_eq!(stress_at(&pts, 0.0025), Some(2.0e6));
        // 0.005: halfway from 0.004 to 0.006: 5.5e6
        assert_eq!(stress_at(&pts, 0.005), Some(5.5e6));
        // on a row: that row's stress
        assert_eq!(stress_at(&pts, 0.004), Some(5.0e6));
        // past the end of the curve: none
        assert_eq!(stress_at(&pts, 0.01), None);
        // a curve that starts beyond the strain has no row before it
        assert_eq!(stress_at(&pts[1..], 0.001), None);
        assert_eq!(stress_at(&[], 0.001), None);
    }

    #[test]
    fn the_first_crossing_counts() {
        // the curve passes 0.003 twice (unloading and reloading): the first time counts
        let pts = [(0.0, 0.0), (0.004, 4.0), (0.002, 1.0), (0.006, 9.0)];
        assert_eq!(stress_at(&pts, 0.003), Some(3.0));
    }

    #[test]
    fn parses_columns_by_name_and_names_the_bad_line() {
        let text = "step,time,strain,stress,lateral_stress,bottom_stress\n\
                    1,0e0,0e0,1e3,5e2,1e3\n2,1e-3,1e-3,2.5e6,1e6,2e6\n";
        assert_eq!(parse(text).unwrap(), vec![(0.0, 1.0e3), (1.0e-3, 2.5e6)]);
        let bad = "step,time,strain,stress\n1,0,0,0\n2,1,x,3\n";
        let (line, msg) = parse(bad).unwrap_err();
        assert_eq!(line, 3);
        assert!(msg.contains("strain = \"x\""), "{msg}");
        let (line, msg) = parse("step,time,stress\n").unwrap_err();
        assert_eq!(line, 1);
        assert!(msg.contains("`strain`"), "{msg}");
    }
}
