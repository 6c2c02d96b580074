//! `stress_strain.png`: the stress–strain curve of a compress stage with its fitted modulus line;
//! and an ensemble's curves with their mean and band ([`band_png`]).
//!
//! Drawn with `plotters` into an in-memory RGB buffer, with a bundled font (DejaVu Sans, see
//! `assets/DejaVu-LICENSE`) so that no system font library is needed, encoded as PNG in memory
//! and written whole ([`crate::io::atomic::write`]).

use crate::error::RunError;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::Once;

/// Image size in pixels.
pub const WIDTH: u32 = 900;
pub const HEIGHT: u32 = 600;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The bundled font is known to parse; a failure would only leave text undrawn.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

fn other(what: &str, e: impl std::fmt::Display) -> RunError {
    RunError::Other(format!("{what}: {e}"))
}

/// A finite, non-empty axis range covering `values` (with 5 % padding), or `fallback`.
fn axis_range(values: impl Iterator<Item = f64>, fallback: (f64, f64)) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return fallback;
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else if lo != 0.0 {
        0.05 * lo.abs()
    } else {
        0.5 * (fallback.1 - fallback.0)
    };
    let (lo, hi) = (lo - pad, hi + pad);
    if lo.is_finite() && hi.is_finite() && hi > lo {
        (lo, hi)
    } else {
        fallback
    }
}

/// Renders the curve (strain as %, stress in MPa, compression positive) with the fitted line
/// stress = modulus·strain + intercept drawn over [strain_lo, strain_hi] and a legend/title giving the
/// modulus in GPa; writes the PNG atomically via crate::io::atomic::write (render into an RGB buffer,
/// encode PNG into memory, then write). 900×600 px.
///
/// `curve` holds (strain, stress) in SI units: strain as a fraction, stress in Pa. `fit` is
/// (modulus \[Pa\], intercept \[Pa\], strain_lo, strain_hi). Non-finite points are skipped; with no
/// drawable point an empty frame with the title is written.
pub fn stress_strain_png(
    path: &Path,
    title: &str,
    curve: &[(f64, f64)],
    fit: Option<(f64, f64, f64, f64)>,
) -> Result<(), RunError> {
    let rgb = render(title, curve, fit)?;
    let png = encode_png(&rgb, WIDTH, HEIGHT)?;
    crate::io::atomic::write(path, &png)
}

/// Points in plot units (strain %, stress MPa), finite only.
fn plot_points(curve: &[(f64, f64)]) -> Vec<(f64, f64)> {
    curve
        .iter()
        .map(|&(e, s)| (e * 100.0, s * 1e-6))
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect()
}

/// The fitted line's two end points in plot units, if drawable.
fn fit_line(fit: Option<(f64, f64, f64, f64)>) -> Option<(f64, [(f64, f64); 2])> {
    let (m, c, lo, hi) = fit?;
    let at = |e: f64| (e * 100.0, (m * e + c) * 1e-6);
    let ends = [at(lo), at(hi)];
    let ok = m.is_finite() && ends.iter().all(|p| p.0.is_finite() && p.1.is_finite());
    ok.then_some((m, ends))
}

/// The chart both plots draw on: white, a title, the strain–stress axes over `xr` × `yr` (plot
/// units) with the y axis named `y_desc`, and a light grid.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn frame<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    title: &str,
    (xr, yr): ((f64, f64), (f64, f64)),
    y_desc: &str,
) -> Result<Chart<'a, 'b>, RunError> {
    root.fill(&WHITE).map_err(|e| other("plot", e))?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(|e| other("plot", e))?;
    chart
        .configure_mesh()
        .x_desc("Axial strain (%)")
        .y_desc(y_desc)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| other("plot", e))?;
    Ok(chart)
}

/// The legend box in the upper left.
fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> Result<(), RunError> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| other("plot", e))
}

fn render(
    title: &str,
    curve: &[(f64, f64)],
    fit: Option<(f64, f64, f64, f64)>,
) -> Result<Vec<u8>, RunError> {
    register_font();
    let pts = plot_points(curve);
    let line = fit_line(fit);
    let line_pts = line.iter().flat_map(|l| l.1);
    let xr = axis_range(
        pts.iter().map(|p| p.0).chain(line_pts.clone().map(|p| p.0)),
        (0.0, 1.0),
    );
    let yr = axis_range(
        pts.iter().map(|p| p.1).chain(line_pts.map(|p| p.1)),
        (0.0, 1.0),
    );
    // Keep the origin in view when the data are all of one sign.
    let xr = (xr.0.min(0.0), xr.1.max(0.0));
    let yr = (yr.0.min(0.0), yr.1.max(0.0));

    let has_series = !pts.is_empty() || line.is_some();
    let mut rgb = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (WIDTH, HEIGHT)).into_drawing_area();
        let heading = match line {
            Some((m, _)) => format!("{title} — modulus {:.3} GPa", m * 1e-9),
            None => title.to_string(),
        };
        let mut chart = frame(&root, &heading, (xr, yr), "Axial stress (MPa)")?;
        if !pts.is_empty() {
            chart
                .draw_series(LineSeries::new(pts, BLUE.stroke_width(2)))
                .map_err(|e| other("plot", e))?
                .label("measured")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE.stroke_width(2)));
        }
        // The fit dashed and on top, so that the measured curve shows through the gaps.
        if let Some((m, ends)) = line {
            chart
                .draw_series(DashedLineSeries::new(ends, 10, 6, RED.stroke_width(2)))
                .map_err(|e| other("plot", e))?
                .label(format!("fit: {:.3} GPa", m * 1e-9))
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], RED.stroke_width(2)));
        }
        if has_series {
            legend(&mut chart)?;
        }
        root.present().map_err(|e| other("plot", e))?;
    }
    Ok(rgb)
}

/// `NAME.png` of an ensemble: every replica's curve thin and grey, the mean curve over the
/// replicas in blue and the band mean ± SE shaded around it; strain as %, stress in MPa.
/// `band` holds (strain, mean, se) in SI units (se 0 where undefined); `wall` names whose
/// stress the curves are ("top platen", …). 900×600 px, written whole; with nothing drawable,
/// an empty frame with the title.
pub fn band_png(
    path: &Path,
    title: &str,
    wall: &str,
    replicas: &[&[(f64, f64)]],
    band: &[(f64, f64, f64)],
) -> Result<(), RunError> {
    register_font();
    let curves: Vec<Vec<(f64, f64)>> = replicas.iter().map(|c| plot_points(c)).collect();
    let mean = plot_points(&band.iter().map(|b| (b.0, b.1)).collect::<Vec<_>>());
    let hi = plot_points(&band.iter().map(|b| (b.0, b.1 + b.2)).collect::<Vec<_>>());
    let lo = plot_points(&band.iter().map(|b| (b.0, b.1 - b.2)).collect::<Vec<_>>());
    let all = || curves.iter().flatten().chain(&hi).chain(&lo);
    let xr = axis_range(all().map(|p| p.0), (0.0, 1.0));
    let yr = axis_range(all().map(|p| p.1), (0.0, 1.0));
    let (xr, yr) = (
        (xr.0.min(0.0), xr.1.max(0.0)),
        (yr.0.min(0.0), yr.1.max(0.0)),
    );
    let mut rgb = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let plot = |e| other("plot", e);
        let root = BitMapBackend::with_buffer(&mut rgb, (WIDTH, HEIGHT)).into_drawing_area();
        let y_label = format!("Axial stress, {wall} (MPa)");
        let mut chart = frame(&root, title, (xr, yr), &y_label)?;
        let grey = RGBColor(170, 170, 170);
        let shade = RGBColor(150, 180, 240);
        if hi.len() == lo.len() && !hi.is_empty() {
            let outline: Vec<(f64, f64)> = hi.iter().chain(lo.iter().rev()).copied().collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    outline,
                    shade.mix(0.6).filled(),
                )))
                .map_err(plot)?
                .label("mean ± SE")
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], shade.filled())
                });
        }
        for (i, c) in curves.into_iter().enumerate() {
            let s = chart
                .draw_series(LineSeries::new(c, grey.stroke_width(1)))
                .map_err(plot)?;
            if i == 0 {
                s.label("replicas")
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], grey));
            }
        }
        if !mean.is_empty() {
            chart
                .draw_series(LineSeries::new(mean, BLUE.stroke_width(2)))
                .map_err(plot)?
                .label("mean")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE.stroke_width(2)));
            legend(&mut chart)?;
        }
        root.present().map_err(plot)?;
    }
    let png = encode_png(&rgb, WIDTH, HEIGHT)?;
    crate::io::atomic::write(path, &png)
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, RunError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().map_err(|e| other("png", e))?;
        wr.write_image_data(rgb).map_err(|e| other("png", e))?;
        wr.finish().map_err(|e| other("png", e))?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";

    fn decoded_size(p: &Path) -> (u32, u32) {
        let bytes = std::fs::read(p).unwrap();
        assert!(bytes.starts_with(SIGNATURE));
        let dec = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut r = dec.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size()];
        let info = r.next_frame(&mut buf).unwrap();
        (info.width, info.height)
    }

    fn toe_curve() -> Vec<(f64, f64)> {
        (0..=200)
            .map(|i| {
                let e = i as f64 * 1e-4;
                let s = if e < 0.005 {
                    2e9 * e * e / 0.01
                } else {
                    2e9 * (e - 0.0025)
                };
                (e, s)
            })
            .collect()
    }

    #[test]
    fn renders_a_curve_with_its_fit_as_a_900_by_600_png() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("stress_strain.png");
        let fit = Some((2e9, -5e6, 0.005, 0.02));
        stress_strain_png(&p, "compress", &toe_curve(), fit).unwrap();
        assert_eq!(decoded_size(&p), (WIDTH, HEIGHT));
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn empty_and_degenerate_curves_still_give_a_frame() {
        let d = tempfile::tempdir().unwrap();
        type Case = (Vec<(f64, f64)>, Option<(f64, f64, f64, f64)>);
        let cases: Vec<Case> = vec![
            (vec![], None),
            (vec![], Some((1e9, 0.0, 0.0, 0.01))),
            (vec![(0.0, 0.0); 5], None),
            (vec![(0.01, 3e6)], None),
            (vec![(f64::NAN, 1.0), (0.01, f64::INFINITY)], None),
            (toe_curve(), Some((f64::NAN, 0.0, 0.0, 0.01))),
            (
                vec![(1e300, 1e300), (-1e300, -1e300)],
                Some((1e300, 0.0, -1e300, 1e300)),
            ),
        ];
        for (i, (curve, fit)) in cases.into_iter().enumerate() {
            let p = d.path().join(format!("c{i}.png"));
            stress_strain_png(&p, "empty", &curve, fit).unwrap();
            assert_eq!(decoded_size(&p), (WIDTH, HEIGHT), "case {i}");
        }
    }

    #[test]
    fn renders_an_ensemble_band() {
        let d = tempfile::tempdir().unwrap();
        let (a, b) = (
            toe_curve(),
            toe_curve()
                .iter()
                .map(|p| (p.0, 1.2 * p.1))
                .collect::<Vec<_>>(),
        );
        let band: Vec<(f64, f64, f64)> = a
            .iter()
            .zip(&b)
            .map(|(p, q)| (p.0, 0.5 * (p.1 + q.1), 0.1 * p.1))
            .collect();
        let p = d.path().join("ensemble.png");
        band_png(&p, "2 replicas", "top platen", &[&a, &b], &band).unwrap();
        assert_eq!(decoded_size(&p), (WIDTH, HEIGHT));
        let q = d.path().join("empty.png");
        band_png(&q, "none", "top platen", &[], &[]).unwrap();
        assert_eq!(decoded_size(&q), (WIDTH, HEIGHT));
    }

    #[test]
    fn write_errors_are_returned() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("missing/x.png");
        assert!(stress_strain_png(&p, "t", &toe_curve(), None).is_err());
    }
}
