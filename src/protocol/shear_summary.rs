//! What a shear stage's rows give (`docs/theory.md` §10): the peak of τ/σ_n, the shear
//! displacement there, the residual τ/σ_n over the last rows, the friction angles atan of
//! each, the dilation at the end and the servo's largest error.

use super::shear::Shear;
use crate::case::defaults::SHEAR_RESIDUAL_SHARE;
use crate::io::summary::ShearSummary;

/// The stage's summary part.
pub fn summarize(sh: &Shear, normal_stress: f64) -> ShearSummary {
    let rows = &sh.rows;
    let mut out = ShearSummary {
        normal_stress,
        consolidation_steps: sh.consolidation.consolidated,
        peak_stress_ratio: None,
        shear_displacement_at_peak: None,
        residual_stress_ratio: None,
        phi_peak: None,
        phi_residual: None,
        normal_displacement: None,
        max_servo_error: None,
    };
    let ratios: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| r.ratio().map(|q| (r.displacement, q)))
        .collect();
    let Some(&(d_last, _)) = ratios.last() else {
        return out;
    };
    // the first row of the largest ratio (rows in order: deterministic)
    let peak = (0..ratios.len()).fold(0, |p, i| if ratios[i].1 > ratios[p].1 { i } else { p });
    out.peak_stress_ratio = Some(ratios[peak].1);
    out.shear_displacement_at_peak = Some(ratios[peak].0);
    let from = (1.0 - SHEAR_RESIDUAL_SHARE) * d_last;
    let tail: Vec<f64> = ratios
        .iter()
        .filter(|(d, _)| *d >= from)
        .map(|r| r.1)
        .collect();
    let residual = tail.iter().sum::<f64>() / tail.len() as f64;
    out.residual_stress_ratio = Some(residual);
    out.phi_peak = Some(ratios[peak].1.atan().to_degrees());
    out.phi_residual = Some(residual.atan().to_degrees());
    out.normal_displacement = rows.last().map(|r| r.dilation);
    out.max_servo_error = Some(rows.iter().map(|r| r.servo_error).fold(0.0, f64::max));
    out
}
