//! SVG line figures (plotters, SVG backend only): title, labelled axes with units, legend; one
//! pair of axes ([`write_svg`]) or stacked panels over a logarithmic x axis ([`write_log_x_panels`]),
//! both drawn by one axes routine. Files are written only where nothing is or where the folder's
//! manifest lists a file torsion wrote (`torsion_core::output`).
//!
//! Long series are reduced for drawing by keeping, per horizontal pixel bucket, the first, minimum,
//! maximum and last sample (the drawn envelope equals the full one); the CSV keeps every sample.

use plotters::prelude::*;
use std::path::Path;

/// One line of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Legend entry.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates, one per abscissa.
    pub y: Vec<f64>,
}

/// A figure: lines on one pair of axes.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureData {
    /// File stem (a checked file name): the figure is written as `<name>.svg`.
    pub name: String,
    /// Title above the plot.
    pub title: String,
    /// Label of the x axis with its unit, e.g. `time [s]`.
    pub x_label: String,
    /// Label of the y axis with its unit, e.g. `speed [rad/s]`.
    pub y_label: String,
    /// The lines, drawn in order (colours in palette order).
    pub lines: Vec<Line>,
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// Reduce to at most ~4 points per bucket over `buckets` equal x intervals (module doc).
pub fn reduce(x: &[f64], y: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    reduce_by(x, x, y, buckets)
}

/// [`reduce`] with the buckets equal intervals of `key` (one per sample, increasing; e.g.
/// `log10 x` for a logarithmic axis).
fn reduce_by(key: &[f64], x: &[f64], y: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len()).min(key.len());
    if n <= 4 * buckets || n < 2 {
        return x.iter().zip(y).take(n).map(|(a, b)| (*a, *b)).collect();
    }
    let (x0, x1) = (key[0], key[n - 1]);
    let w = (x1 - x0) / buckets as f64;
    let mut out = Vec::with_capacity(4 * buckets + 2);
    let mut k = 0;
    while k < n {
        let b = if w > 0.0 { ((key[k] - x0) / w).floor() } else { 0.0 };
        let mut j = k;
        let (mut lo, mut hi) = (k, k);
        while j + 1 < n && (w <= 0.0 || ((key[j + 1] - x0) / w).floor() == b) {
            j += 1;
            if y[j] < y[lo] {
                lo = j;
            }
            if y[j] > y[hi] {
                hi = j;
            }
        }
        let mut idx = [k, lo, hi, j];
        idx.sort_unstable();
        let mut prev = usize::MAX;
        for i in idx {
            if i != prev {
                out.push((x[i], y[i]));
                prev = i;
            }
        }
        k = j + 1;
    }
    out
}

fn range(vals: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) =
        vals.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| (a.0.min(v), a.1.max(v)));
    if lo > hi {
        return None;
    }
    if hi - lo < 1e-12 * lo.abs().max(1.0) {
        let d = 0.5 * lo.abs().max(1.0);
        return Some((lo - d, hi + d));
    }
    Some((lo, hi))
}

/// The x axis of a figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum XAxis {
    /// Linear.
    Linear,
    /// Base-10 logarithmic (non-positive x are skipped).
    Log,
}

impl XAxis {
    fn keeps(self, x: f64) -> bool {
        x.is_finite() && (self == XAxis::Linear || x > 0.0)
    }
}

/// The y range of a figure's lines with 5 % padding.
fn y_range(fig: &FigureData) -> Option<(f64, f64)> {
    let (lo, hi) = range(fig.lines.iter().flat_map(|l| l.y.iter().copied()))?;
    let pad = 0.05 * (hi - lo);
    Some((lo - pad, hi + pad))
}

/// A caption's font size: 22 px, smaller for a long text so that it fits 1000 px.
fn caption_size(text: &str) -> u32 {
    let n = text.chars().count().max(1) as u32;
    if n <= 80 {
        22
    } else {
        (22 * 80 / n).max(12)
    }
}

/// One pair of axes on `area`: mesh with the axis labels, the lines (reduced to the pixel
/// buckets of the axis), the legend at `legend`.
fn draw_axes<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    fig: &FigureData,
    caption: Option<&str>,
    axis: XAxis,
    xr: (f64, f64),
    legend: SeriesLabelPosition,
) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let yr = y_range(fig).ok_or_else(|| format!("figure '{}': no finite y values", fig.name))?;
    let mut b = ChartBuilder::on(area);
    if let Some(c) = caption {
        b.caption(c, ("sans-serif", caption_size(c)));
    }
    b.margin(if caption.is_some() { 16 } else { 12 }).x_label_area_size(48).y_label_area_size(72);
    let points = |l: &Line| -> Vec<(f64, f64)> {
        let (x, y): (Vec<f64>, Vec<f64>) =
            l.x.iter().zip(&l.y).filter(|(x, y)| axis.keeps(**x) && y.is_finite()).map(|(x, y)| (*x, *y)).unzip();
        let key: Vec<f64> = if axis == XAxis::Log { x.iter().map(|v| v.log10()).collect() } else { x.clone() };
        reduce_by(&key, &x, &y, 1000)
    };
    macro_rules! finish {
        ($chart:expr) => {{
            let mut chart = $chart.map_err(|x| e(&x))?;
            chart
                .configure_mesh()
                .x_desc(fig.x_label.as_str())
                .y_desc(fig.y_label.as_str())
                .label_style(("sans-serif", 15))
                .axis_desc_style(("sans-serif", 17))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|x| e(&x))?;
            for (i, l) in fig.lines.iter().enumerate() {
                let c = PALETTE[i % PALETTE.len()];
                chart
                    .draw_series(LineSeries::new(points(l), c.stroke_width(2)))
                    .map_err(|x| e(&x))?
                    .label(l.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(2)));
            }
            chart
                .configure_series_labels()
                .position(legend)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 15))
                .draw()
                .map_err(|x| e(&x))?;
        }};
    }
    match axis {
        XAxis::Linear => finish!(b.build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)),
        XAxis::Log => finish!(b.build_cartesian_2d((xr.0..xr.1).log_scale(), yr.0..yr.1)),
    }
    Ok(())
}

/// The x range of `figs` on `axis`.
fn x_range(figs: &[FigureData], axis: XAxis) -> Option<(f64, f64)> {
    range(figs.iter().flat_map(|f| f.lines.iter().flat_map(|l| l.x.iter().copied())).filter(|x| axis.keeps(*x)))
}

/// The figure as SVG text (1000×560 px): title, axes, lines, legend (lower right).
pub fn render_svg(fig: &FigureData) -> Result<String, String> {
    let e = |x: &dyn std::fmt::Display| format!("figure '{}': {x}", fig.name);
    if fig.lines.is_empty() {
        return Err(e(&"no lines to draw (add some with line, series or xy)"));
    }
    let xr = x_range(std::slice::from_ref(fig), XAxis::Linear).ok_or_else(|| e(&"no finite x values"))?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        draw_axes(&root, fig, Some(&fig.title), XAxis::Linear, xr, SeriesLabelPosition::LowerRight)
            .map_err(|x| e(&x))?;
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

/// Panels stacked on one page as SVG text (1000 px wide, 300 px per panel) over one logarithmic
/// x axis (each panel's `x_label`, `y_label`, lines and legend (lower left) as in [`render_svg`];
/// `title` above the first): a frequency-response figure (magnitude, phase, coherence).
/// Non-positive x are skipped.
pub fn render_log_x_panels(title: &str, panels: &[FigureData]) -> Result<String, String> {
    let e = |x: &dyn std::fmt::Display| format!("figure '{title}': {x}");
    if panels.is_empty() || panels.iter().any(|p| p.lines.is_empty()) {
        return Err(e(&"every panel needs at least one line"));
    }
    let xr = x_range(panels, XAxis::Log).ok_or_else(|| e(&"no positive finite x values"))?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 300 * panels.len() as u32 + 40)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let root = root.titled(title, ("sans-serif", caption_size(title))).map_err(|x| e(&x))?;
        for (p, area) in panels.iter().zip(root.split_evenly((panels.len(), 1))) {
            draw_axes(&area, p, None, XAxis::Log, xr, SeriesLabelPosition::LowerLeft).map_err(|x| e(&x))?;
        }
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

fn write(path: &Path, svg: &str, what: &str) -> Result<(), String> {
    torsion_core::output::write_bytes(path, torsion_core::output::Replace::Listed, svg.as_bytes())
        .map(|_| ())
        .map_err(|x| format!("figure '{what}': {x}"))
}

/// Write [`render_svg`] to `path` (a new file or one the folder's manifest lists).
pub fn write_svg(fig: &FigureData, path: &Path) -> Result<(), String> {
    write(path, &render_svg(fig)?, &fig.name)
}

/// Write [`render_log_x_panels`] to `path` (a new file or one the folder's manifest lists).
pub fn write_log_x_panels(title: &str, panels: &[FigureData], path: &Path) -> Result<(), String> {
    write(path, &render_log_x_panels(title, panels)?, title)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reduction_keeps_the_envelope_and_the_end_points() {
        let x: Vec<f64> = (0..100_000).map(|k| k as f64 * 1e-4).collect();
        let y: Vec<f64> =
            x.iter().map(|t| (40.0 * t).sin() + if (t - 5.0).abs() < 1e-4 { 10.0 } else { 0.0 }).collect();
        let r = reduce(&x, &y, 500);
        assert!(r.len() <= 4 * 500 + 4);
        let max = r.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let true_max = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(max, true_max, "a one-sample spike survives");
        assert_eq!(r.first().unwrap().0, 0.0);
        assert_eq!(r.last().unwrap().0, x[x.len() - 1]);
        assert!(r.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn svg_has_title_axis_labels_and_legend() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f.svg");
        let fig = FigureData {
            name: "f".into(),
            title: "Step (test)".into(),
            x_label: "time [s]".into(),
            y_label: "speed [rad/s]".into(),
            lines: vec![
                Line { label: "reference".into(), x: vec![0.0, 1.0, 2.0], y: vec![0.0, 1.0, 1.0] },
                Line { label: "load speed".into(), x: vec![0.0, 1.0, 2.0], y: vec![0.0, 0.5, 1.1] },
            ],
        };
        write_svg(&fig, &p).unwrap();
        let s = std::fs::read_to_string(&p).unwrap();
        for text in ["Step (test)", "time [s]", "speed [rad/s]", "reference", "load speed", "<polyline"] {
            assert!(s.contains(text), "missing {text}");
        }
        let q = dir.path().join("g.svg");
        let mut mag = fig.clone();
        mag.y_label = "magnitude [dB]".into();
        mag.lines[0].x = vec![1.0, 10.0, 100.0];
        write_log_x_panels("Response (test)", &[mag, fig], &q).unwrap();
        let s = std::fs::read_to_string(&q).unwrap();
        for text in ["Response (test)", "magnitude [dB]", "speed [rad/s]", "reference"] {
            assert!(s.contains(text), "missing {text}");
        }
        assert!(s.contains("<polyline"));
        assert!(write_log_x_panels("empty", &[], &q).is_err());
    }
}
