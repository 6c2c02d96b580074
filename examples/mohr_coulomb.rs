//! The Mohr–Coulomb envelope of biaxial runs (`docs/theory.md` §9.3): reads each run's
//! `summary.json`, takes its biaxial stage's peak (q and φ_peak, so σ1 + σ3 = q / sin φ_peak: the
//! stresses held at the peak, whether or not the side walls were on target), fits the line
//! t = c cos φ + s sin φ to the peaks in s = (σ1 + σ3)/2, t = (σ1 − σ3)/2 by least squares, prints
//! c and φ, and draws the Mohr circles at the peaks with the envelope τ = c + σ tan φ into a PNG.
//!
//! `cargo run --release --example mohr_coulomb -- OUT.png RUN_DIR...`

use plotters::prelude::*;
use std::process::ExitCode;

#[path = "common/plotting.rs"]
mod plotting;
const SIZE: (u32, u32) = (900, 600);

/// One run's peak: (σ3 target, s, t), Pa.
type Peak = (f64, f64, f64);

fn peak(dir: &str) -> Result<Peak, String> {
    let path = format!("{dir}/summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{path}: {e}"))?;
    let stage = v["stages"]
        .as_array()
        .and_then(|a| a.iter().find(|s| s["kind"] == "biaxial"))
        .ok_or(format!("{path}: no biaxial stage"))?;
    let num = |k: &str| {
        stage[k]
            .as_f64()
            .ok_or(format!("{path}: the biaxial stage has no {k}"))
    };
    let (q, phi) = (num("peak_q")?, num("phi_peak")?.to_radians());
    if !(q > 0.0 && phi > 0.0) {
        return Err(format!("{path}: no positive peak (q = {q}, φ = {phi})"));
    }
    Ok((num("confining_stress")?, q / (2.0 * phi.sin()), q / 2.0))
}

/// Least-squares t = a + b s: (c, φ) with sin φ = b, c = a / cos φ.
fn envelope(peaks: &[Peak]) -> Option<(f64, f64)> {
    let n = peaks.len() as f64;
    let (ms, mt) = peaks
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.1 / n, b + p.2 / n));
    let sxx: f64 = peaks.iter().map(|p| (p.1 - ms).powi(2)).sum();
    let sxy: f64 = peaks.iter().map(|p| (p.1 - ms) * (p.2 - mt)).sum();
    if n < 2.0 || sxx <= 0.0 {
        return None;
    }
    let phi = (sxy / sxx).clamp(-1.0, 1.0).asin();
    Some(((mt - sxy / sxx * ms) / phi.cos(), phi))
}

fn draw(path: &str, peaks: &[Peak], fit: Option<(f64, f64)>) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{path}: {e}");
    plotting::register_font();
    let mpa = 1e-6;
    let right = peaks.iter().map(|p| p.1 + p.2).fold(0.0, f64::max) * mpa * 1.1;
    let top = peaks.iter().map(|p| p.2).fold(0.0, f64::max) * mpa * 1.3;
    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let title = match fit {
            Some((c, phi)) => format!(
                "Mohr–Coulomb envelope: c = {:.1} kPa, φ = {:.1}°",
                c * 1e-3,
                phi.to_degrees()
            ),
            None => "Mohr circles at the peaks".into(),
        };
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 24))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..right, 0.0..top)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("Normal stress σ (MPa)")
            .y_desc("Shear stress τ (MPa)")
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 18))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        for (i, &(s3, s, t)) in peaks.iter().enumerate() {
            let colour = Palette99::pick(i).to_rgba();
            let arc = (0..=180).map(|k| {
                let a = (k as f64).to_radians();
                ((s + t * a.cos()) * mpa, t * a.sin() * mpa)
            });
            chart
                .draw_series(LineSeries::new(arc, colour.stroke_width(2)))
                .map_err(|e| err(&e))?
                .label(format!("σ3 = {:.0} kPa", s3 * 1e-3))
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        if let Some((c, phi)) = fit {
            // ended inside the frame (plotters would pin a point beyond it to the edge)
            let end = if phi.tan() > 0.0 {
                right.min((top - c * mpa) / phi.tan())
            } else {
                right
            };
            let line = [(0.0, c * mpa), (end, c * mpa + end * phi.tan())];
            chart
                .draw_series(DashedLineSeries::new(line, 10, 6, BLACK.stroke_width(2)))
                .map_err(|e| err(&e))?
                .label("envelope τ = c + σ tan φ")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        }
        plotting::legend(&mut chart, SeriesLabelPosition::UpperLeft).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    plotting::write_png(path, &rgb, SIZE)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((out, dirs)) = args.split_first().filter(|(_, d)| !d.is_empty()) else {
        eprintln!("usage: mohr_coulomb OUT.png RUN_DIR...");
        return ExitCode::from(2);
    };
    let peaks: Result<Vec<Peak>, String> = dirs.iter().map(|d| peak(d)).collect();
    let peaks = match peaks {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    for (s3, s, t) in &peaks {
        println!(
            "sigma3 = {s3:.4e} Pa: at the peak sigma1 = {:.4e} Pa, sigma3 held = {:.4e} Pa",
            s + t,
            s - t
        );
    }
    let fit = envelope(&peaks);
    match fit {
        Some((c, phi)) => println!(
            "Mohr-Coulomb envelope: c = {c:.4e} Pa, phi = {:.2} deg",
            phi.to_degrees()
        ),
        None => println!("Mohr-Coulomb envelope: needs two or more distinct peaks"),
    }
    if let Err(e) = draw(out, &peaks, fit) {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    println!("wrote {out}");
    ExitCode::SUCCESS
}
