//! What the plotting examples share: the bundled font, the legend box, and writing an RGB
//! buffer as a PNG.

use plotters::coord::CoordTranslate;
use plotters::prelude::*;
use plotters::style::FontStyle;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the bundled DejaVu Sans as "sans-serif" (plotters has no system fonts here).
pub fn register_font() {
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
}

/// Writes `rgb` (w × h pixels, 3 bytes each) to `path` as an 8-bit RGB PNG.
pub fn write_png(path: &str, rgb: &[u8], size: (u32, u32)) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{path}: {e}");
    let mut png = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png, size.0, size.1);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        let mut w = enc.write_header().map_err(|e| err(&e))?;
        w.write_image_data(rgb).map_err(|e| err(&e))?;
        w.finish().map_err(|e| err(&e))?;
    }
    std::fs::write(path, png).map_err(|e| err(&e))
}

/// Draws the series labels in a white box with a black border at `position`.
pub fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}
