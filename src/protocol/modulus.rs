//! The constrained modulus of a compress stage: the slope of stress against strain fitted over
//! the linear part of the curve.
//!
//! The curve of a granular packing starts flat (the platen has not yet closed the gaps), then
//! steepens and becomes linear. The linear part is taken as the points whose stress is at least
//! 30 % of the largest stress reached; the slope is the least-squares fit over them. The strain
//! range used is reported with the modulus.

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    pub modulus: f64,
    pub intercept: f64,
    pub strain_lo: f64,
    pub strain_hi: f64,
    pub points: usize,
}

/// Share of the peak stress above which the curve counts as its linear part.
pub const LINEAR_FROM: f64 = 0.3;

pub fn fit(curve: &[(f64, f64)]) -> Option<Fit> {
    let peak = curve.iter().map(|p| p.1).fold(0.0, f64::max);
    if peak <= 0.0 {
        return None;
    }
    let pts: Vec<(f64, f64)> = curve
        .iter()
        .copied()
        .filter(|p| p.1 >= LINEAR_FROM * peak)
        .collect();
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
    let modulus = sxy / sxx;
    Some(Fit {
        modulus,
        intercept: my - modulus * mx,
        strain_lo: pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min),
        strain_hi: pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max),
        points: pts.len(),
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn fits_the_linear_tail_of_a_toe_curve() {
        // flat toe up to 0.005, quadratic to 0.01, then linear with slope 5e9
        let curve: Vec<(f64, f64)> = (0..=250)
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
            .collect();
        let f = super::fit(&curve).unwrap();
        assert!((f.modulus - 5e9).abs() / 5e9 < 1e-9, "{f:?}");
        assert!(f.strain_lo >= 0.01);
    }
}
