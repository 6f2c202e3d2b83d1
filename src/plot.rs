//! Line charts as PNG: learning curves (success and return against steps) and the paper's
//! progressive-completion figure (stages against completion, one line per method).
//!
//! Text is drawn with DejaVu Sans, embedded (assets/fonts, with its licence), so a chart
//! looks the same on every machine and needs no system font library.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::io::IoError;

static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
const FONT_NAME: &str = "sans-serif";
const WIDTH: u32 = 800;
const HEIGHT: u32 = 500;

/// One named line of (x, y) points.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// What a chart shows besides its lines.
pub struct Chart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    /// A fixed range (a rate's 0–1), or `None` for the lines' own range with room on the
    /// legend's side, so the legend does not cover them (a return's range is not known ahead).
    pub y_range: Option<(f64, f64)>,
    /// Names for integer x positions (stages), instead of numbers.
    pub x_names: Option<&'a [String]>,
    /// Where the legend goes: the corner the lines leave empty.
    pub legend: Corner,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corner {
    /// For rising lines (learning curves).
    UpperLeft,
    /// For falling lines (progressive completion).
    LowerLeft,
}

const COLOURS: [RGBColor; 6] = [RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44), RGBColor(214, 39, 40), RGBColor(148, 103, 189), RGBColor(140, 86, 75)];

/// Draws `series` as lines with points and writes the PNG to `path` atomically.
pub fn line_chart(path: &Path, chart: &Chart, series: &[Series]) -> Result<(), IoError> {
    stacked_line_charts(path, &[(chart, series)])
}

/// Draws each panel's series as its own chart, the panels one above the other on a shared
/// width (a learning curve's success over its return), and writes the PNG to `path`
/// atomically.
pub fn stacked_line_charts(path: &Path, panels: &[(&Chart, &[Series])]) -> Result<(), IoError> {
    let fail = |e: String| IoError::Encode { path: path.to_path_buf(), message: e };
    plotters::style::register_font(FONT_NAME, FontStyle::Normal, FONT).map_err(|_| fail("the embedded font does not parse".into()))?;
    let height = HEIGHT * panels.len().max(1) as u32;
    let mut pixels = vec![255u8; (WIDTH * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (WIDTH, height)).into_drawing_area();
        for (area, (chart, series)) in root.split_evenly((panels.len().max(1), 1)).iter().zip(panels) {
            draw_panel(area, chart, series).map_err(fail)?;
        }
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    let image = image::RgbImage::from_raw(WIDTH, height, pixels).ok_or_else(|| fail("the chart's buffer has the wrong size".into()))?;
    crate::io::save_rgb_png(path, &image)
}

/// One chart (its axes, lines, points and legend) on `area`; an empty title draws no caption.
fn draw_panel(area: &DrawingArea<BitMapBackend, Shift>, chart: &Chart, series: &[Series]) -> Result<(), String> {
    let fail = |e: &dyn std::fmt::Display| e.to_string();
    let (x_min, x_max) = match extent(series, |p| p.0) {
        Some((lo, hi)) if hi > lo => (lo, hi),
        _ => (0.0, 1.0),
    };
    let (y_min, y_max) = chart.y_range.unwrap_or_else(|| match extent(series, |p| p.1) {
        Some((lo, hi)) => {
            let span = if hi > lo { hi - lo } else { 1.0 };
            match chart.legend {
                Corner::UpperLeft => (lo - 0.05 * span, hi + 0.3 * span),
                Corner::LowerLeft => (lo - 0.3 * span, hi + 0.05 * span),
            }
        }
        None => (0.0, 1.0),
    });
    let pad = if chart.x_names.is_some() { 0.3 } else { 0.0 };
    let mut builder = ChartBuilder::on(area);
    if !chart.title.is_empty() {
        builder.caption(chart.title, (FONT_NAME, 22));
    }
    let mut context = builder
        .margin(15)
        .x_label_area_size(if chart.x_names.is_some() { 90 } else { 45 })
        .y_label_area_size(60)
        .build_cartesian_2d((x_min - pad)..(x_max + pad), y_min..y_max)
        .map_err(|e| fail(&e))?;
    let names = chart.x_names;
    let format_x = |x: &f64| match names {
        Some(names) if (x - x.round()).abs() < 1e-9 && x.round() >= 0.0 => names.get(x.round() as usize).cloned().unwrap_or_default(),
        Some(_) => String::new(),
        None if x.abs() >= 1e6 => format!("{:.1}M", x / 1e6),
        None if x.abs() >= 1e4 => format!("{:.0}k", x / 1e3),
        None if x.abs() >= 1e3 => format!("{:.1}k", x / 1e3),
        None if (x - x.round()).abs() < 1e-9 => format!("{x:.0}"),
        None => format!("{x:.2}"),
    };
    let mut mesh = context.configure_mesh();
    mesh.x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .label_style((FONT_NAME, 14))
        .x_label_formatter(&format_x)
        .light_line_style(RGBColor(235, 235, 235));
    if let Some(names) = names {
        mesh.x_labels(names.len() * 2 + 1);
    }
    mesh.draw().map_err(|e| fail(&e))?;
    for (i, s) in series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        context
            .draw_series(LineSeries::new(s.points.iter().copied(), colour.stroke_width(2)))
            .map_err(|e| fail(&e))?
            .label(s.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        context.draw_series(s.points.iter().map(|&p| Circle::new(p, 3, colour.filled()))).map_err(|e| fail(&e))?;
    }
    let position = match chart.legend {
        Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
        Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
    };
    context
        .configure_series_labels()
        .position(position)
        .label_font((FONT_NAME, 14))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(&e))?;
    Ok(())
}

/// The lowest and the highest `coordinate` of all the series' points; `None` without points.
fn extent(series: &[Series], coordinate: fn(&(f64, f64)) -> f64) -> Option<(f64, f64)> {
    let (lo, hi) = series
        .iter()
        .flat_map(|s| s.points.iter().map(coordinate))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    lo.is_finite().then_some((lo, hi))
}
