//! What a biaxial stage's rows give (`docs/theory.md` §9): the peak of q and the friction angle
//! there, the residual angle, the dilatancy angle at the peak, E50, and the least-squares
//! plane-strain modulus and lateral strain ratio up to the peak.

use super::biaxial::{Biaxial, Row};
use crate::io::summary::BiaxialSummary;

/// The mobilised friction angle asin((σ1 − σ3)/(σ1 + σ3)) of a row, degrees.
pub fn friction_angle(r: &Row) -> Option<f64> {
    let sum = r.sigma1 + r.sigma3;
    (sum > 0.0).then(|| (r.q() / sum).clamp(-1.0, 1.0).asin().to_degrees())
}

/// Least-squares slope of y over x.
fn slope(pts: impl Iterator<Item = (f64, f64)> + Clone) -> Option<f64> {
    let n = pts.clone().count() as f64;
    if n < 2.0 {
        return None;
    }
    let (mx, my) = pts
        .clone()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let (sxy, sxx) = pts.fold((0.0, 0.0), |(a, b), (x, y)| {
        (a + (x - mx) * (y - my), b + (x - mx) * (x - mx))
    });
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The dilatancy angle at row `i`: sin ψ = −dε_v/dγ with γ = ε_a − ε_3 = 2ε_a − ε_v, from the
/// rows on either side (degrees; positive for dilation).
fn dilatancy(rows: &[Row], i: usize) -> Option<f64> {
    let (a, b) = (i.saturating_sub(1), (i + 1).min(rows.len() - 1));
    let dv = rows[b].volumetric - rows[a].volumetric;
    let dg = 2.0 * (rows[b].axial - rows[a].axial) - dv;
    (dg != 0.0).then(|| (-dv / dg).clamp(-1.0, 1.0).asin().to_degrees())
}

/// E50: (q_peak − q0)/2 over the axial strain at which q − q0 first reaches it (interpolated).
fn e50(rows: &[Row], peak: usize) -> Option<f64> {
    let q0 = rows[0].q();
    let half = 0.5 * (rows[peak].q() - q0);
    if half <= 0.0 {
        return None;
    }
    let i = rows[..=peak].iter().position(|r| r.q() - q0 >= half)?;
    if i == 0 {
        return None;
    }
    let (a, b) = (&rows[i - 1], &rows[i]);
    let (qa, qb) = (a.q() - q0, b.q() - q0);
    let e = a.axial + (half - qa) / (qb - qa) * (b.axial - a.axial);
    (e > 0.0).then(|| half / e)
}

/// Plane-strain Hooke's law between two rows (`docs/theory.md` §9): with E' = E/(1 − ν²) and
/// ν' = ν/(1 − ν), Δε_a = (Δσ1 − ν'Δσ3)/E' and Δε_3 = (Δσ3 − ν'Δσ1)/E'; solved for a = 1/E',
/// b = ν'/E', then ν = ν'/(1 + ν') and E = E'(1 − ν²).
fn hooke(a: &Row, b: &Row) -> Option<(f64, f64)> {
    let (d1, d3) = (b.sigma1 - a.sigma1, b.sigma3 - a.sigma3);
    let (ea, e3) = (b.axial - a.axial, b.lateral - a.lateral);
    // [d1, −d3; d3, −d1] [a; b] = [ea; e3]
    let det = -d1 * d1 + d3 * d3;
    if det == 0.0 || ea <= 0.0 {
        return None;
    }
    let inv_e = (-d1 * ea + d3 * e3) / det;
    let nu_e = (-d3 * ea + d1 * e3) / det;
    if inv_e <= 0.0 {
        return None;
    }
    let (e_ps, nu_ps) = (1.0 / inv_e, nu_e / inv_e);
    let nu = nu_ps / (1.0 + nu_ps);
    Some((e_ps * (1.0 - nu * nu), nu))
}

/// The stage's summary part.
pub fn summarize(b: &Biaxial, confining_stress: f64) -> BiaxialSummary {
    let rows = &b.rows;
    let mut out = BiaxialSummary {
        confining_stress,
        consolidation_steps: b.consolidated,
        peak_q: None,
        axial_strain_at_peak: None,
        phi_peak: None,
        phi_residual: None,
        dilatancy_angle: None,
        e50: None,
        plane_strain_modulus: None,
        lateral_strain_ratio: None,
        young: None,
        poisson: None,
        max_servo_error: None,
    };
    if rows.is_empty() {
        return out;
    }
    // the first row of the largest q (rows in order: deterministic)
    let peak = (0..rows.len()).fold(0, |p, i| if rows[i].q() > rows[p].q() { i } else { p });
    let upto = &rows[..=peak];
    out.peak_q = Some(rows[peak].q());
    out.axial_strain_at_peak = Some(rows[peak].axial);
    out.phi_peak = friction_angle(&rows[peak]);
    out.phi_residual = rows.last().and_then(friction_angle);
    out.dilatancy_angle = dilatancy(rows, peak);
    out.e50 = e50(rows, peak);
    out.plane_strain_modulus = slope(upto.iter().map(|r| (r.axial, r.q())));
    out.lateral_strain_ratio = slope(upto.iter().map(|r| (r.axial, r.lateral))).map(|s| -s);
    (out.young, out.poisson) = hooke(&rows[0], &rows[peak]).unzip();
    out.max_servo_error = Some(rows.iter().map(|r| r.servo_error).fold(0.0, f64::max));
    out
}
