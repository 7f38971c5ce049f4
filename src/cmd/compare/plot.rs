//! Log-log error curves (plotters, bitmap backend, egui's bundled font) and
//! the false-colour error images.

use crate::util::color::colour_map;
use anyhow::{anyhow, Result};
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// One curve: a method's points (x, error) of one repeat.
pub struct Curve {
    pub label: String,
    /// Index into the palette (one colour per method).
    pub colour: usize,
    /// Only the first curve of a method gets a legend entry.
    pub legend: bool,
    pub points: Vec<(f64, f64)>,
}

/// The Tableau-10 colours.
const PALETTE: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

fn register_font() -> Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| plotters::style::register_font("sans-serif", FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(anyhow!("cannot load the plot font"))
    }
}

/// A log-log line plot of `curves` written as PNG to `path`.
pub fn loglog_png(path: &Path, title: &str, x_label: &str, y_label: &str, curves: &[Curve]) -> Result<()> {
    register_font()?;
    let (w, h) = (960u32, 600u32);
    let pts = || curves.iter().flat_map(|c| c.points.iter()).filter(|p| p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts() {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (1.0, 10.0, 1.0, 10.0);
    }
    // Some room around the data (a factor in log space).
    let (x0, x1, y0, y1) = (x0 / 1.2, x1 * 1.2, y0 / 1.5, y1 * 1.5);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let err = |e: &dyn std::fmt::Display| anyhow!("plot {}: {e}", path.display());
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .x_label_formatter(&|v| format!("{v:.3}"))
            .y_label_formatter(&|v| format!("{v:.1e}"))
            .draw()
            .map_err(|e| err(&e))?;
        for c in curves {
            let (r, g, b) = PALETTE[c.colour % PALETTE.len()];
            let colour = RGBColor(r, g, b);
            let points: Vec<(f64, f64)> = c.points.iter().copied().filter(|p| p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite()).collect();
            let series = chart.draw_series(LineSeries::new(points, colour.stroke_width(2))).map_err(|e| err(&e))?;
            if c.legend {
                series.label(c.label.clone()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3)));
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    crate::output::write_png_rgb8(path, &buf, w, h)
}

/// The range of log10(relative squared error) the error images map to colour.
pub const ERROR_LOG10_RANGE: (f64, f64) = (-5.0, 1.0);

/// Per-pixel relative squared errors as a false-colour PNG on a fixed log scale
/// (the same for every method, so images compare directly).
pub fn error_png(path: &Path, width: u32, height: u32, rel_err: &[f64]) -> Result<()> {
    let (lo, hi) = ERROR_LOG10_RANGE;
    let buf: Vec<u8> = rel_err.iter().flat_map(|&e| colour_map((e.max(1e-30).log10() - lo) / (hi - lo))).collect();
    crate::output::write_png_rgb8(path, &buf, width, height)
}

/// The colour bar of the error images (left = 10^lo, right = 10^hi).
pub fn colour_bar_png(path: &Path) -> Result<()> {
    let (w, h) = (256u32, 16u32);
    let buf: Vec<u8> = (0..h).flat_map(|_| (0..w).flat_map(|x| colour_map(x as f64 / (w - 1) as f64))).collect();
    crate::output::write_png_rgb8(path, &buf, w, h)
}
