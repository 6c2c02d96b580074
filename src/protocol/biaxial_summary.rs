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

/// Plane-strain Hooke's law fitted to rows (`docs/theory.md` §9.2, eq. 9.7): with
/// E' = E/(1 − ν²) and ν' = ν/(1 − ν), ε_a = a σ1 − b σ3 + c_a and ε_3 = a σ3 − b σ1 + c_3 with
/// a = 1/E', b = ν'/E'; the least-squares a, b of both equations together (the data centred,
/// which removes c_a, c_3) solve
/// `[A −B; B −A] [a; b] = [R1; R2]`, A = Σ(σ1² + σ3²), B = 2Σσ1σ3, R1 = Σ(σ1ε_a + σ3ε_3),
/// R2 = Σ(σ3ε_a + σ1ε_3); then ν = ν'/(1 + ν') and E = E'(1 − ν²). A fit over the rows rather
/// than the increment between two of them: the lateral response of a sample lags the platen by
/// its wave transit, a constant offset the fit leaves out.
fn hooke(rows: &[Row]) -> Option<(f64, f64)> {
    let n = rows.len() as f64;
    if n < 2.0 {
        return None;
    }
    let mean = |f: fn(&Row) -> f64| rows.iter().map(f).sum::<f64>() / n;
    let (m1, m3) = (mean(|r| r.sigma1), mean(|r| r.sigma3));
    let (ma, ml) = (mean(|r| r.axial), mean(|r| r.lateral));
    let (mut sa, mut sb, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0);
    for r in rows {
        let (s1, s3) = (r.sigma1 - m1, r.sigma3 - m3);
        let (ea, e3) = (r.axial - ma, r.lateral - ml);
        sa += s1 * s1 + s3 * s3;
        sb += 2.0 * s1 * s3;
        r1 += s1 * ea + s3 * e3;
        r2 += s3 * ea + s1 * e3;
    }
    let det = sb * sb - sa * sa;
    if det == 0.0 {
        return None;
    }
    let inv_e = (sb * r2 - sa * r1) / det;
    let nu_e = (sa * r2 - sb * r1) / det;
    if inv_e.is_nan() || inv_e <= 0.0 {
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
        consolidation_steps: b.consolidation.consolidated,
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
    (out.young, out.poisson) = hooke(upto).unzip();
    out.max_servo_error = Some(rows.iter().map(|r| r.servo_error).fold(0.0, f64::max));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of an elastic sample (E = 20 GPa, ν = 0.2) whose σ3 drifts and whose lateral strain
    /// carries a constant lag (an offset from the second row on): the fit over the rows from the
    /// second gives E and ν to rounding.
    #[test]
    fn hooke_fit_recovers_e_and_nu_through_a_lateral_lag() {
        let (e, nu) = (20e9, 0.2);
        let (e_ps, nu_ps) = (e / (1.0 - nu * nu), nu / (1.0 - nu));
        let rows: Vec<Row> = (0..40)
            .map(|i| {
                let s1 = 1e6 + 1e5 * i as f64;
                let s3 = 1e6 + 2e3 * (i as f64).sqrt();
                let (d1, d3) = (s1 - 1e6, s3 - 1e6);
                Row {
                    axial: (d1 - nu_ps * d3) / e_ps,
                    volumetric: 0.0,
                    lateral: (d3 - nu_ps * d1) / e_ps + if i > 0 { 3e-7 } else { 0.0 },
                    sigma1: s1,
                    sigma3: s3,
                    servo_error: 0.0,
                }
            })
            .collect();
        let (fe, fnu) = hooke(&rows[1..]).expect("a fit");
        assert!((fe / e - 1.0).abs() < 1e-9, "{fe}");
        assert!((fnu / nu - 1.0).abs() < 1e-9, "{fnu}");
    }
}
