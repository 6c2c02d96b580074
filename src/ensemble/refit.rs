//! The modulus of finished replicas read again under another protocol (`fdem ensemble
//! --modulus-window … --modulus-from …`, `docs/replicas.md` §3): the compress stage's
//! `stress_strain.csv` rows go through the same fit as the stage's own summary
//! ([`crate::protocol::compress_summary::fit_protocol`], `docs/theory.md` §8), so a refit under
//! the protocol a replica ran with gives its summary's values exactly (the CSV holds
//! shortest round-trip decimals).

use super::curve;
use crate::case::{ModulusFrom, ModulusWindow};
use crate::protocol::compress::Row;
use crate::protocol::compress_summary::{fit_protocol, vertical};

/// A modulus protocol: the strain window and the wall.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Protocol {
    /// The strain window of the fit.
    pub window: ModulusWindow,
    /// The wall whose stress is fitted.
    pub from: ModulusFrom,
}

/// The columns a refit reads from `stress_strain.csv`.
const COLUMNS: [&str; 4] = ["strain", "stress", "lateral_stress", "bottom_stress"];

/// The quantities a refit replaces, by their `summary.json` names, in [`refit`]'s order.
pub const REFITTED: [&str; 3] = ["constrained_modulus", "secant_modulus", "k0_incremental"];

/// The rows of a compress stage's `stress_strain.csv` text, with the columns a refit reads
/// (the others zero); the error is the 1-based line and what is wrong.
pub fn rows(csv: &str) -> Result<Vec<Row>, (usize, String)> {
    Ok(curve::columns(csv, &COLUMNS)?
        .into_iter()
        .map(|c| Row {
            strain: c[0],
            stress: c[1],
            lateral: c[2],
            bottom: c[3],
            left: 0.0,
            right: 0.0,
            shear: 0.0,
            imbalance: 0.0,
        })
        .collect())
}

/// [`REFITTED`] of a compress stage's rows under `p`.
pub fn refit(rows: &[Row], p: Protocol) -> [Option<f64>; 3] {
    let f = fit_protocol(rows, p.window, p.from);
    [f.fit.map(|f| f.modulus), f.secant, f.k0_incremental]
}

/// The curve (strain, stress) of the wall `p.from` reads: the one the refitted modulus is the
/// slope of, and so the one the ensemble's stresses at fixed strains and its band follow.
pub fn wall_curve(rows: &[Row], p: Protocol) -> Vec<(f64, f64)> {
    rows.iter()
        .map(|r| (r.strain, vertical(r, p.from)))
        .collect()
}

/// Parses `--modulus-window`: `auto`, or `E1,E2` with 0 ≤ E1 < E2 (absolute strains).
pub fn parse_window(text: &str) -> Result<ModulusWindow, String> {
    if text.trim() == "auto" {
        return Ok(ModulusWindow::Auto);
    }
    let bad = || {
        format!(
            "--modulus-window \"{text}\": give `auto` or two absolute strains `E1,E2` with 0 ≤ E1 < E2 (e.g. 0.01,0.025)"
        )
    };
    let v: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    match v[..] {
        [a, b] if a.is_finite() && b.is_finite() && 0.0 <= a && a < b => {
            Ok(ModulusWindow::Strain([a, b]))
        }
        _ => Err(bad()),
    }
}

/// Parses `--modulus-from`: `top`, `bottom` or `mean`.
pub fn parse_from(text: &str) -> Result<ModulusFrom, String> {
    match text.trim() {
        "top" => Ok(ModulusFrom::Top),
        "bottom" => Ok(ModulusFrom::Bottom),
        "mean" => Ok(ModulusFrom::Mean),
        _ => Err(format!(
            "--modulus-from \"{text}\": give `top`, `bottom` or `mean`"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A curve with a flat toe to 0.5 % and slope 5 GPa above it on the top platen, the bottom
    /// wall at half the top's stress, the lateral stress 0.25 of the top's.
    fn csv() -> String {
        let mut t = String::from(
            "step,time,strain,stress,lateral_stress,bottom_stress,left_stress,right_stress,wall_shear,imbalance\n",
        );
        for i in 0..=25 {
            let e = i as f64 * 1e-3;
            let s = if e <= 0.005 { 0.0 } else { 5e9 * (e - 0.005) };
            t += &format!("{i},0,{e},{s},{},{},0,0,0,0\n", 0.25 * s, 0.5 * s);
        }
        t
    }

    #[test]
    fn the_window_and_the_wall_choose_the_slope() {
        let top = Protocol {
            window: ModulusWindow::Strain([0.01, 0.025]),
            from: ModulusFrom::Top,
        };
        let rows = rows(&csv()).unwrap();
        let [m, sec, k0i] = refit(&rows, top);
        let close = |a: Option<f64>, b: f64| (a.unwrap() - b).abs() <= 1e-9 * b.abs();
        assert!(
            close(m, 5e9) && close(sec, 5e9) && close(k0i, 0.25),
            "{m:?} {sec:?} {k0i:?}"
        );
        let bottom = Protocol {
            from: ModulusFrom::Bottom,
            ..top
        };
        let [m, _, k0i] = refit(&rows, bottom);
        assert!(close(m, 2.5e9) && close(k0i, 0.5), "{m:?} {k0i:?}");
        // the curve is the wall's: the bottom's stress at 2 % is half the top's
        let at = |p: Protocol| curve::stress_at(&wall_curve(&rows, p), 0.02).unwrap();
        assert!(close(Some(at(top)), 7.5e7) && close(Some(at(bottom)), 3.75e7));
        let mean = Protocol {
            from: ModulusFrom::Mean,
            ..top
        };
        assert!(close(refit(&rows, mean)[0], 3.75e9));
        assert!(close(Some(at(mean)), 5.625e7));
        // a window over the toe and the bend is flatter
        let bend = Protocol {
            window: ModulusWindow::Strain([0.0, 0.01]),
            ..top
        };
        assert!(refit(&rows, bend)[0].unwrap() < 4e9);
    }

    #[test]
    fn bad_protocol_arguments_say_what_is_allowed() {
        assert_eq!(parse_window("auto"), Ok(ModulusWindow::Auto));
        assert_eq!(
            parse_window("0.01, 0.025"),
            Ok(ModulusWindow::Strain([0.01, 0.025]))
        );
        for bad in [
            "0.02,0.01",
            "-0.1,0.2",
            "0.01",
            "a,b",
            "0.01,0.02,0.03",
            "0.01,inf",
        ] {
            let e = parse_window(bad).unwrap_err();
            assert!(e.contains("E1 < E2"), "{bad}: {e}");
        }
        assert_eq!(parse_from("bottom"), Ok(ModulusFrom::Bottom));
        assert!(parse_from("side")
            .unwrap_err()
            .contains("`top`, `bottom` or `mean`"));
        // a file without the lateral column names it
        let (line, msg) = rows("step,strain,stress,bottom_stress\n").unwrap_err();
        assert_eq!(line, 1);
        assert!(msg.contains("lateral_stress"), "{msg}");
    }
}
