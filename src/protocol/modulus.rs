//! The constrained modulus of a compress stage: the least-squares slope of stress against strain
//! over a strain window (`docs/theory.md` §8).
//!
//! The curve of a granular packing starts flat (the platen has not yet closed the gaps), then
//! steepens. With `modulus_window = "auto"` (the default) the window is the points whose stress is
//! at least [`LINEAR_FROM`] of the largest stress reached; with `[e1, e2]` it is the points with
//! e1 ≤ strain ≤ e2. The strain range used is reported with the modulus.

use crate::case::ModulusWindow;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    pub modulus: f64,
    pub intercept: f64,
    pub strain_lo: f64,
    pub strain_hi: f64,
    pub points: usize,
}

/// Share of the peak stress above which the curve counts as its linear part (`"auto"`).
pub const LINEAR_FROM: f64 = 0.3;

/// The indices of the points of `curve` (strain, stress) in the window; empty if none.
pub fn window(curve: &[(f64, f64)], w: ModulusWindow) -> Vec<usize> {
    match w {
        ModulusWindow::Auto => {
            let peak = curve.iter().map(|p| p.1).fold(0.0, f64::max);
            if peak <= 0.0 {
                return Vec::new();
            }
            (0..curve.len())
                .filter(|&i| curve[i].1 >= LINEAR_FROM * peak)
                .collect()
        }
        ModulusWindow::Strain([lo, hi]) => (0..curve.len())
            .filter(|&i| curve[i].0 >= lo && curve[i].0 <= hi)
            .collect(),
    }
}

/// The least-squares line through `pts` (x, y): (slope, intercept), `None` below 3 points or
/// without spread in x.
pub fn line(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    Some((slope, my - slope * mx))
}

/// The fit over the window `w` of `curve` (strain, stress).
pub fn fit_window(curve: &[(f64, f64)], w: ModulusWindow) -> Option<Fit> {
    let pts: Vec<(f64, f64)> = window(curve, w).into_iter().map(|i| curve[i]).collect();
    let (modulus, intercept) = line(&pts)?;
    Some(Fit {
        modulus,
        intercept,
        strain_lo: pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min),
        strain_hi: pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max),
        points: pts.len(),
    })
}

/// The fit over the default (`"auto"`) window.
pub fn fit(curve: &[(f64, f64)]) -> Option<Fit> {
    fit_window(curve, ModulusWindow::Auto)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// flat toe up to 0.005, quadratic to 0.01, then linear with slope 5e9
    fn toe_curve() -> Vec<(f64, f64)> {
        (0..=250)
            .map(|i| {
                let e = i as f64 * 1e-4;
                let s = if e < 0.005 {
                    0.0
                } else if e < 0.01 {
                    5e9 * (e - 0.005).powi(2) / 0.01
                } else {
                    5e9 * (e - 0.0075)
                };
                (e, s)
            })
            .collect()
    }

    #[test]
    fn fits_the_linear_tail_of_a_toe_curve() {
        let f = fit(&toe_curve()).unwrap();
        assert!((f.modulus - 5e9).abs() / 5e9 < 1e-9, "{f:?}");
        assert!(f.strain_lo >= 0.01);
    }

    #[test]
    fn an_explicit_window_fits_only_its_strains() {
        let c = toe_curve();
        // the straight part alone: the exact slope and intercept
        let f = fit_window(&c, ModulusWindow::Strain([0.012, 0.02])).unwrap();
        assert!((f.modulus - 5e9).abs() / 5e9 < 1e-9, "{f:?}");
        assert!((f.intercept + 5e9 * 0.0075).abs() < 1e-3 * 5e9 * 0.0075);
        assert_eq!((f.strain_lo, f.strain_hi), (c[120].0, c[200].0));
        assert_eq!(f.points, 81);
        // the toe alone: flat, zero slope
        let toe = fit_window(&c, ModulusWindow::Strain([0.0, 0.0045])).unwrap();
        assert_eq!(toe.modulus, 0.0);
        // a window across the bend is flatter than the straight part
        let bend = fit_window(&c, ModulusWindow::Strain([0.005, 0.015])).unwrap();
        assert!(bend.modulus < 0.9 * 5e9 && bend.modulus > 0.0, "{bend:?}");
        // a window with fewer than three points gives none
        assert!(fit_window(&c, ModulusWindow::Strain([0.03, 0.04])).is_none());
    }
}
