//! A compress stage's results from its rows (`docs/theory.md` §8): the modulus over the stated
//! window and wall, the secant modulus, K0 and incremental K0, the seating strain, the state it
//! started from, and warnings where the test was not a quasi-static measurement.

use super::compress::{
    Compress, Row, SEATING_FRACTION, START_FORCE_RATIO_BOUND, START_IMBALANCE_BOUND,
    START_KINETIC_BOUND, WINDOW_IMBALANCE_BOUND, WINDOW_MAX_IMBALANCE_BOUND,
};
use super::modulus;
use crate::case::{ModulusFrom, ModulusWindow};
use crate::io::summary::{CompressStart, CompressSummary};

/// The stress a modulus is read from: the top platen's, the bottom wall's or their mean.
pub fn vertical(r: &Row, from: ModulusFrom) -> f64 {
    match from {
        ModulusFrom::Top => r.stress,
        ModulusFrom::Bottom => r.bottom,
        ModulusFrom::Mean => 0.5 * (r.stress + r.bottom),
    }
}

/// What the modulus protocol reads off a compress stage's rows (`docs/theory.md` §8).
#[derive(Debug, Clone, PartialEq)]
pub struct ProtocolFit {
    /// The least-squares line of `from`'s stress against strain over the window.
    pub fit: Option<modulus::Fit>,
    /// The chord between the window's first and last rows.
    pub secant: Option<f64>,
    /// The least-squares slope of the lateral stress against `from`'s stress over the window.
    pub k0_incremental: Option<f64>,
    /// The indices of the rows in the window.
    pub in_window: Vec<usize>,
}

/// The modulus, secant modulus and incremental K0 of `rows` under the protocol `window`,
/// `from`: what a compress stage reports, and what `fdem ensemble` refits from a finished
/// replica's `stress_strain.csv` under another protocol.
pub fn fit_protocol(rows: &[Row], window: ModulusWindow, from: ModulusFrom) -> ProtocolFit {
    let curve: Vec<(f64, f64)> = rows.iter().map(|r| (r.strain, vertical(r, from))).collect();
    let fit = modulus::fit_window(&curve, window);
    let idx = modulus::window(&curve, window);
    let in_window: Vec<&Row> = idx.iter().map(|&i| &rows[i]).collect();
    let secant = match (in_window.first(), in_window.last()) {
        (Some(a), Some(b)) if b.strain > a.strain => {
            Some((vertical(b, from) - vertical(a, from)) / (b.strain - a.strain))
        }
        _ => None,
    };
    let lateral: Vec<(f64, f64)> = in_window
        .iter()
        .map(|r| (vertical(r, from), r.lateral))
        .collect();
    ProtocolFit {
        fit,
        secant,
        k0_incremental: modulus::line(&lateral).map(|l| l.0),
        in_window: idx,
    }
}

/// The summary of the compress stage `c` run with the protocol `window`, `from`.
pub fn summarize(
    c: &Compress,
    name: &str,
    (window, from): (ModulusWindow, ModulusFrom),
    previous_ended_by: Option<String>,
) -> CompressSummary {
    let (rows, weight) = (&c.rows[..], c.weight);
    let ProtocolFit {
        fit,
        secant,
        k0_incremental,
        in_window,
    } = fit_protocol(rows, window, from);
    let in_window: Vec<&Row> = in_window.iter().map(|&i| &rows[i]).collect();
    let mut imbalances: Vec<f64> = in_window.iter().map(|r| r.imbalance).collect();
    imbalances.sort_by(f64::total_cmp);
    let max_imbalance = imbalances.last().copied();
    let median_imbalance = (!imbalances.is_empty()).then(|| imbalances[imbalances.len() / 2]);
    let peak = rows.iter().map(|r| r.stress).fold(0.0, f64::max);
    let seating_strain = rows
        .iter()
        .find(|r| peak > 0.0 && r.stress >= SEATING_FRACTION * peak)
        .map(|r| r.strain);
    let first = rows.first().copied();
    let last = rows.last().copied();
    let ls = last.map_or((0.0, 0.0, 0.0), |r| (r.strain, r.stress, r.lateral));
    let start = CompressStart {
        stress: first.map_or(0.0, |r| r.stress),
        bottom_stress: first.map_or(0.0, |r| r.bottom),
        lateral_stress: first.map_or(0.0, |r| r.lateral),
        imbalance: first.map_or(0.0, |r| r.imbalance),
        kinetic_ratio: c.start.kinetic_ratio,
        force_ratio: c.start.force_ratio,
        wall_imbalance: c.start.wall_imbalance,
        previous_ended_by,
    };
    let mut out = CompressSummary {
        constrained_modulus: fit.as_ref().map(|f| f.modulus),
        modulus_strain_range: fit.as_ref().map(|f| [f.strain_lo, f.strain_hi]),
        k0: if ls.1.abs() > 0.0 { ls.2 / ls.1 } else { 0.0 },
        final_stress: ls.1,
        final_lateral_stress: ls.2,
        final_strain: ls.0,
        secant_modulus: secant,
        k0_incremental,
        modulus_from: from,
        modulus_window: window,
        seating_strain,
        max_imbalance,
        median_imbalance,
        sample_weight: -weight[1],
        box_width: c.platen.width,
        initial_height: c.platen.h0,
        start,
        warnings: Vec::new(),
    };
    out.warnings = warnings(&out, name);
    for w in &out.warnings {
        log::warn!("{w}");
    }
    out
}

/// What makes the stage's numbers doubtful as a measurement, in words.
fn warnings(c: &CompressSummary, name: &str) -> Vec<String> {
    let mut w = Vec::new();
    let s = &c.start;
    let walls = s.wall_imbalance.unwrap_or(0.0);
    let forces = s.force_ratio.unwrap_or(0.0);
    if walls > START_IMBALANCE_BOUND
        || forces > START_FORCE_RATIO_BOUND
        || s.kinetic_ratio > START_KINETIC_BOUND
    {
        w.push(format!(
            "stage '{name}' started out of equilibrium: walls out of balance by {walls:.3} of their forces (bound {START_IMBALANCE_BOUND}), unbalanced-force ratio {forces:.3e} (bound {START_FORCE_RATIO_BOUND}), kinetic/stored energy {:.3e} (bound {START_KINETIC_BOUND}); bottom wall {:.4e} Pa, lateral {:.4e} Pa at the start; the stage before it ended by {}",
            s.kinetic_ratio,
            s.bottom_stress,
            s.lateral_stress,
            s.previous_ended_by.as_deref().unwrap_or("(none)")
        ));
    }
    match c.constrained_modulus {
        None => w.push(format!(
            "stage '{name}': no modulus could be fitted (fewer than 3 points in the window, or no positive stress)"
        )),
        Some(m) if m <= 0.0 => w.push(format!(
            "stage '{name}': the fitted modulus {m:.4e} Pa is not positive: the sample was not loaded quasi-statically over the window"
        )),
        _ => {}
    }
    let (median, max) = (
        c.median_imbalance.unwrap_or(0.0),
        c.max_imbalance.unwrap_or(0.0),
    );
    if median > WINDOW_IMBALANCE_BOUND || max > WINDOW_MAX_IMBALANCE_BOUND {
        w.push(format!(
            "stage '{name}': the wall forces are out of balance over the modulus window by {median:.3} of the platen force in the median row (bound {WINDOW_IMBALANCE_BOUND}) and by up to {max:.3} (bound {WINDOW_MAX_IMBALANCE_BOUND}): not quasi-static"
        ));
    }
    w
}
