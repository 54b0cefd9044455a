//! SVG line figures (plotters, SVG backend only): title, labelled axes with units, legend; one
//! pair of axes ([`write_svg`]) or stacked panels over a logarithmic x axis ([`write_log_x_panels`]).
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
    let n = x.len().min(y.len());
    if n <= 4 * buckets || n < 2 {
        return x.iter().zip(y).map(|(a, b)| (*a, *b)).collect();
    }
    let (x0, x1) = (x[0], x[n - 1]);
    let w = (x1 - x0) / buckets as f64;
    let mut out = Vec::with_capacity(4 * buckets + 2);
    let mut k = 0;
    while k < n {
        let b = if w > 0.0 { ((x[k] - x0) / w).floor() } else { 0.0 };
        let mut j = k;
        let (mut lo, mut hi) = (k, k);
        while j + 1 < n && (w <= 0.0 || ((x[j + 1] - x0) / w).floor() == b) {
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

/// Write the figure as SVG (1000×560 px).
pub fn write_svg(fig: &FigureData, path: &Path) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| format!("figure '{}': {x}", fig.name);
    if fig.lines.is_empty() {
        return Err(e(&"no lines to draw (add some with line, series or xy)"));
    }
    let xr = range(fig.lines.iter().flat_map(|l| l.x.iter().copied())).ok_or_else(|| e(&"no finite x values"))?;
    let (ylo, yhi) =
        range(fig.lines.iter().flat_map(|l| l.y.iter().copied())).ok_or_else(|| e(&"no finite y values"))?;
    let pad = 0.05 * (yhi - ylo);
    let mut svg = String::new();
    draw(fig, &mut svg, xr, (ylo - pad, yhi + pad)).map_err(|x| e(&x))?;
    torsion_core::output::write_bytes(path, torsion_core::output::Replace::Listed, svg.as_bytes())
        .map_err(|x| e(&x))?;
    Ok(())
}

fn draw(fig: &FigureData, svg: &mut String, xr: (f64, f64), yr: (f64, f64)) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let root = SVGBackend::with_string(svg, (1000, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(|x| e(&x))?;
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
        let pts: Vec<(f64, f64)> =
            reduce(&l.x, &l.y, 1000).into_iter().filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(l.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    drop(root);
    Ok(())
}

/// Write panels stacked on one page (1000 px wide, 300 px per panel) over one logarithmic x axis
/// (each panel's `x_label`, `y_label`, lines and legend as in [`write_svg`]; `title` above the
/// first): a frequency-response figure (magnitude, phase, coherence). Non-positive x are skipped.
pub fn write_log_x_panels(title: &str, panels: &[FigureData], path: &Path) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| format!("figure '{title}': {x}");
    if panels.is_empty() || panels.iter().any(|p| p.lines.is_empty()) {
        return Err(e(&"every panel needs at least one line"));
    }
    let xr = range(panels.iter().flat_map(|p| p.lines.iter().flat_map(|l| l.x.iter().copied())).filter(|x| *x > 0.0))
        .ok_or_else(|| e(&"no positive finite x values"))?;
    let root = SVGBackend::new(path, (1000, 300 * panels.len() as u32 + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(|x| e(&x))?;
    for (p, area) in panels.iter().zip(root.split_evenly((panels.len(), 1))) {
        let (ylo, yhi) =
            range(p.lines.iter().flat_map(|l| l.y.iter().copied())).ok_or_else(|| e(&"no finite y values"))?;
        let pad = 0.05 * (yhi - ylo);
        let mut chart = ChartBuilder::on(&area)
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d((xr.0..xr.1).log_scale(), (ylo - pad)..(yhi + pad))
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(p.x_label.as_str())
            .y_desc(p.y_label.as_str())
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|x| e(&x))?;
        for (i, l) in p.lines.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            let pts: Vec<(f64, f64)> =
                l.x.iter()
                    .zip(&l.y)
                    .filter(|(x, y)| **x > 0.0 && x.is_finite() && y.is_finite())
                    .map(|(x, y)| (*x, *y))
                    .collect();
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                .map_err(|x| e(&x))?
                .label(l.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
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
