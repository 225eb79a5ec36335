//! Figures of the report, drawn with plotters to PNG and SVG.
//!
//! A [`Figure`] is data (panels of labelled lines); [`write_figure`] renders it.
//! Kinds: curves against crank angle -360..360 deg with the four strokes named
//! in a strip above the panels, compression and exhaust shaded and the dead
//! centres dashed; journal orbits inside the clearance circle; amplitude
//! spectra against engine order with whole orders (dashed) and half orders
//! (dotted) marked; bar charts (friction power shares).
//!
//! Text uses DejaVu Sans bundled through the `dejavu` crate and registered with
//! plotters' `ab_glyph` renderer, so PNGs look the same on every machine and
//! need no fontconfig or system fonts.
//!
//! Architecture invariant: a figure that cannot be drawn returns an error
//! string (the report notes it); nothing here panics on data.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

const FONT: &str = "sans-serif";

/// Colours of the lines, in order (Tableau-like, readable on white and in grey print).
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(0, 0, 0),
];

/// Colour number `i` of the palette (wraps).
pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// One labelled curve, possibly in several segments (one per cycle).
#[derive(Debug, Clone)]
pub struct Line {
    pub label: String,
    pub segments: Vec<Vec<(f64, f64)>>,
    pub color: usize,
}

/// One set of axes.
#[derive(Debug, Clone)]
pub struct Panel {
    pub y_label: String,
    pub lines: Vec<Line>,
}

impl Panel {
    pub fn new(y_label: &str) -> Panel {
        Panel {
            y_label: y_label.to_string(),
            lines: Vec::new(),
        }
    }
    /// Adds a line if it has at least one segment.
    pub fn add(&mut self, label: &str, segments: Vec<Vec<(f64, f64)>>) {
        if segments.iter().any(|s| !s.is_empty()) {
            let color = self.lines.len();
            self.lines.push(Line {
                label: label.to_string(),
                segments,
                color,
            });
        }
    }
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }
}

/// What the x axis is.
#[derive(Debug, Clone)]
pub enum Kind {
    /// Cycle angle -360..360 deg, strokes marked.
    CrankAngle,
    /// Journal orbit: x and y in um inside a circle of this radius [um].
    Orbit { clearance_um: f64 },
    /// Amplitude spectrum against engine order 0..max_order.
    Orders { max_order: f64, x_label: String },
    /// Bars: each line is one bar with a single point (_, value); value labels in %.
    Bars,
    /// Scatter: each panel's points as dots against the same x quantity,
    /// panels in a grid of up to three columns.
    Scatter { x_label: String },
}

/// A figure: title, kind and panels (stacked, or side by side for orbits).
#[derive(Debug, Clone)]
pub struct Figure {
    /// File name without extension, e.g. `bearing_loads`.
    pub stem: String,
    pub title: String,
    pub kind: Kind,
    pub panels: Vec<Panel>,
}

pub(crate) fn register_fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TTF shipped by the dejavu crate; a failure would only
        // mean text-less plots, so it is ignored rather than unwrapped.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}

fn e<T: std::fmt::Debug>(x: T) -> String {
    format!("{x:?}")
}

/// Pixel size of a figure.
fn size(fig: &Figure) -> (u32, u32) {
    let n = fig.panels.len().max(1) as u32;
    match fig.kind {
        Kind::CrankAngle => (1200, 110 + 270 * n),
        Kind::Orbit { .. } => (540 * n, 600),
        Kind::Orders { .. } => (1200, 80 + 330 * n),
        Kind::Bars => (900, 520),
        Kind::Scatter { .. } => {
            let cols = n.min(3);
            (440 * cols, 60 + 330 * n.div_ceil(cols))
        }
    }
}

/// Renders `fig` to `dir/STEM.png` and `dir/STEM.svg`; returns the paths written.
pub fn write_figure(dir: &Path, fig: &Figure) -> Result<Vec<PathBuf>, String> {
    register_fonts();
    if fig.panels.iter().all(Panel::is_empty) {
        return Err(format!("{}: no data to plot", fig.stem));
    }
    std::fs::create_dir_all(dir).map_err(|x| format!("{}: {x}", dir.display()))?;
    let png = dir.join(format!("{}.png", fig.stem));
    let svg = dir.join(format!("{}.svg", fig.stem));
    let wh = size(fig);
    {
        let root = BitMapBackend::new(&png, wh).into_drawing_area();
        render(&root, fig)?;
        root.present().map_err(e)?;
    }
    {
        let root = SVGBackend::new(&svg, wh).into_drawing_area();
        render(&root, fig)?;
        root.present().map_err(e)?;
    }
    Ok(vec![png, svg])
}

fn y_range(panel: &Panel, zero: bool) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for l in &panel.lines {
        for s in &l.segments {
            for &(_, y) in s {
                if y.is_finite() {
                    lo = lo.min(y);
                    hi = hi.max(y);
                }
            }
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if zero {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    if hi - lo < 1e-12 * (hi.abs() + lo.abs()).max(1e-300) {
        let d = if hi == 0.0 { 1.0 } else { 0.1 * hi.abs() };
        return (lo - d, hi + d);
    }
    let d = hi - lo;
    (lo - 0.05 * d, hi + 0.14 * d)
}

fn render<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String> {
    root.fill(&WHITE).map_err(e)?;
    let body = root
        .titled(&fig.title, (FONT, 26).into_font().style(FontStyle::Bold))
        .map_err(e)?;
    let panels: Vec<&Panel> = fig.panels.iter().filter(|p| !p.is_empty()).collect();
    match &fig.kind {
        Kind::CrankAngle => {
            let (strip, rest) = body.split_vertically(34);
            stroke_strip(&strip)?;
            let areas = rest.split_evenly((panels.len(), 1));
            for (i, (a, p)) in areas.iter().zip(&panels).enumerate() {
                crank_panel(a, p, i + 1 == panels.len())?;
            }
        }
        Kind::Orbit { clearance_um } => {
            let areas = body.split_evenly((1, panels.len()));
            for (a, p) in areas.iter().zip(&panels) {
                orbit_panel(a, p, *clearance_um)?;
            }
        }
        Kind::Orders { max_order, x_label } => {
            let areas = body.split_evenly((panels.len(), 1));
            for (a, p) in areas.iter().zip(&panels) {
                order_panel(a, p, *max_order, x_label)?;
            }
        }
        Kind::Bars => {
            if let Some(p) = panels.first() {
                bar_panel(&body, p)?;
            }
        }
        Kind::Scatter { x_label } => {
            let cols = panels.len().clamp(1, 3);
            let areas = body.split_evenly((panels.len().div_ceil(cols), cols));
            for (a, p) in areas.iter().zip(&panels) {
                scatter_panel(a, p, x_label)?;
            }
        }
    }
    Ok(())
}

/// x range of a panel's points, padded by 5 % (a single x gets +-10 %).
fn x_range(panel: &Panel) -> (f64, f64) {
    let xs = panel.lines.iter().flat_map(|l| l.segments.iter().flatten().map(|p| p.0)).filter(|x| x.is_finite());
    let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * (hi.abs() + lo.abs()).max(1e-300) {
        let d = if hi == 0.0 { 1.0 } else { 0.1 * hi.abs() };
        return (lo - d, hi + d);
    }
    let d = hi - lo;
    (lo - 0.05 * d, hi + 0.05 * d)
}

fn scatter_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel, x_label: &str) -> Result<(), String> {
    let (x0, x1) = x_range(panel);
    let (y0, y1) = y_range(panel, false);
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .y_desc(&panel.y_label)
        .x_desc(x_label)
        .x_labels(5)
        .y_labels(6)
        .light_line_style(RGBColor(242, 242, 242))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(e)?;
    for l in &panel.lines {
        let c = color(l.color);
        chart
            .draw_series(l.segments.iter().flatten().filter(|p| p.0.is_finite() && p.1.is_finite()).map(|&p| Circle::new(p, 4, c.filled())))
            .map_err(e)?;
    }
    Ok(())
}

/// An f64 axis with fixed tick positions (multiples of 90 deg, whole orders, bar
/// centres); light grid lines halfway between ticks.
#[derive(Clone)]
struct Ticked {
    inner: plotters::coord::types::RangedCoordf64,
    ticks: Vec<f64>,
}

impl Ticked {
    fn new(lo: f64, hi: f64, ticks: Vec<f64>) -> Ticked {
        Ticked {
            inner: (lo..hi).into(),
            ticks,
        }
    }
}

impl Ranged for Ticked {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;
    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(v, limit)
    }
    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.max_num_points() == 0 {
            return Vec::new();
        }
        match hint.weight() {
            plotters::coord::ranged1d::KeyPointWeight::Bold => self.ticks.clone(),
            plotters::coord::ranged1d::KeyPointWeight::Any => {
                let mut v = self.ticks.clone();
                v.extend(self.ticks.windows(2).map(|w| 0.5 * (w[0] + w[1])));
                v
            }
        }
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

const Y_LABEL_AREA: u32 = 95;
const MARGIN: u32 = 10;
const MARGIN_RIGHT: u32 = 24;

/// The stroke names above the crank-angle panels, aligned with their x axis.
fn stroke_strip<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> Result<(), String> {
    let mut chart = ChartBuilder::on(area)
        .margin_left(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(-360f64..360f64, 0f64..1f64)
        .map_err(e)?;
    let style = (FONT, 18)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Center));
    let names = [
        (-270.0, "suction"),
        (-90.0, "compression"),
        (90.0, "power"),
        (270.0, "exhaust"),
    ];
    chart
        .draw_series(
            names
                .iter()
                .map(|(x, s)| Text::new(s.to_string(), (*x, 0.5), style.clone())),
        )
        .map_err(e)?;
    Ok(())
}

fn draw_lines<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    panel: &Panel,
) -> Result<(), String>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    for l in &panel.lines {
        let style = ShapeStyle::from(&color(l.color)).stroke_width(2);
        let mut first = true;
        for s in &l.segments {
            if s.is_empty() {
                continue;
            }
            let ann = chart
                .draw_series(LineSeries::new(s.iter().copied(), style))
                .map_err(e)?;
            if first {
                ann.label(l.label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
                first = false;
            }
        }
    }
    Ok(())
}

fn legend<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    pos: SeriesLabelPosition,
) -> Result<(), String>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font((FONT, 15))
        .draw()
        .map_err(e)
}

fn crank_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    last: bool,
) -> Result<(), String> {
    let (y0, y1) = y_range(panel, false);
    let ticks: Vec<f64> = (0..=8).map(|k| -360.0 + 90.0 * k as f64).collect();
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .x_label_area_size(if last { 50 } else { 28 })
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(Ticked::new(-360.0, 360.0, ticks), y0..y1)
        .map_err(e)?;
    let mut mesh = chart.configure_mesh();
    mesh.label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .y_desc(&panel.y_label)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .light_line_style(RGBColor(242, 242, 242))
        .max_light_lines(1)
        .bold_line_style(RGBColor(215, 215, 215));
    if last {
        mesh.x_desc("crank angle [deg]  (0 = firing TDC)");
    }
    mesh.draw().map_err(e)?;
    let shade = RGBColor(0, 0, 0).mix(0.05).filled();
    chart
        .draw_series([
            Rectangle::new([(-180.0, y0), (0.0, y1)], shade),
            Rectangle::new([(180.0, y0), (360.0, y1)], shade),
        ])
        .map_err(e)?;
    for x in [-180.0, 0.0, 180.0] {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x, y0), (x, y1)],
                6,
                4,
                ShapeStyle::from(&RGBColor(90, 90, 90)).stroke_width(1),
            ))
            .map_err(e)?;
    }
    draw_lines(&mut chart, panel)?;
    legend(&mut chart, SeriesLabelPosition::UpperRight)
}

fn orbit_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    c: f64,
) -> Result<(), String> {
    let mut reach: f64 = 0.0;
    for l in &panel.lines {
        for s in &l.segments {
            for &(x, y) in s {
                if x.is_finite() && y.is_finite() {
                    reach = reach.max(x.abs()).max(y.abs());
                }
            }
        }
    }
    let r = (1.12 * c).max(1.05 * reach).max(1e-3);
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .caption(&panel.y_label, (FONT, 19))
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(-r..r, -r..r)
        .map_err(e)?;
    chart
        .configure_mesh()
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .x_desc("x [um]  (+ = major thrust side)")
        .y_desc("y [um]  (+ = towards head)")
        .light_line_style(RGBColor(242, 242, 242))
        .max_light_lines(1)
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(e)?;
    let circle: Vec<(f64, f64)> = (0..=360)
        .map(|k| (k as f64).to_radians())
        .map(|a| (c * a.cos(), c * a.sin()))
        .collect();
    let grey = ShapeStyle::from(&RGBColor(100, 100, 100)).stroke_width(2);
    chart
        .draw_series(LineSeries::new(circle, grey))
        .map_err(e)?
        .label(format!("clearance c = {c:.1} um"))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], grey));
    draw_lines(&mut chart, panel)?;
    legend(&mut chart, SeriesLabelPosition::LowerRight)
}

fn order_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    max_order: f64,
    x_label: &str,
) -> Result<(), String> {
    let (_, y1) = y_range(panel, true);
    let y0 = 0.0;
    let step = if max_order <= 12.0 { 1.0 } else { 5.0 };
    let ticks: Vec<f64> = (0..=((max_order / step) as usize))
        .map(|k| k as f64 * step)
        .collect();
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .x_label_area_size(50)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(Ticked::new(0.0, max_order, ticks), y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .y_desc(&panel.y_label)
        .x_desc(x_label)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .disable_x_mesh()
        .light_line_style(RGBColor(242, 242, 242))
        .max_light_lines(1)
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(e)?;
    let whole = ShapeStyle::from(&RGBColor(110, 110, 110)).stroke_width(1);
    let half = ShapeStyle::from(&RGBColor(190, 190, 190)).stroke_width(1);
    let n = (2.0 * max_order).floor() as usize;
    for k in 1..=n {
        let o = 0.5 * k as f64;
        if k % 2 == 0 {
            chart
                .draw_series(DashedLineSeries::new(vec![(o, y0), (o, y1)], 6, 4, whole))
                .map_err(e)?;
        } else {
            chart
                .draw_series(DashedLineSeries::new(vec![(o, y0), (o, y1)], 2, 4, half))
                .map_err(e)?;
        }
    }
    draw_lines(&mut chart, panel)?;
    // Legend entries for the order marks.
    chart
        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
        .map_err(e)?
        .label("whole engine orders")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], whole));
    chart
        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
        .map_err(e)?
        .label("half engine orders")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], half));
    legend(&mut chart, SeriesLabelPosition::UpperRight)
}

fn bar_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), String> {
    let values: Vec<(String, f64)> = panel
        .lines
        .iter()
        .map(|l| {
            (
                l.label.clone(),
                l.segments
                    .first()
                    .and_then(|s| s.first())
                    .map_or(0.0, |p| p.1),
            )
        })
        .collect();
    let n = values.len().max(1);
    let vmax = values.iter().map(|v| v.1).fold(0.0, f64::max).max(1e-12) * 1.18;
    let names: Vec<String> = values.iter().map(|v| v.0.clone()).collect();
    let ticks: Vec<f64> = (0..n).map(|i| i as f64 + 0.5).collect();
    let fmt = move |x: &f64| {
        let i = (x - 0.5).round();
        if i >= 0.0 && (i as usize) < names.len() {
            names[i as usize].clone()
        } else {
            String::new()
        }
    };
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .x_label_area_size(50)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(Ticked::new(0.0, n as f64, ticks), 0f64..vmax)
        .map_err(e)?;
    chart
        .configure_mesh()
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .y_desc(&panel.y_label)
        .x_label_formatter(&fmt)
        .disable_x_mesh()
        .max_light_lines(1)
        .draw()
        .map_err(e)?;
    let total: f64 = values.iter().map(|v| v.1).sum();
    for (i, (_, v)) in values.iter().enumerate() {
        let x = i as f64;
        chart
            .draw_series([Rectangle::new(
                [(x + 0.18, 0.0), (x + 0.82, *v)],
                color(i).filled(),
            )])
            .map_err(e)?;
        let pct = if total > 0.0 { 100.0 * v / total } else { 0.0 };
        let style = (FONT, 16)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Bottom));
        chart
            .draw_series([Text::new(
                format!("{v:.1} W ({pct:.1} %)"),
                (x + 0.5, *v + 0.02 * vmax),
                style,
            )])
            .map_err(e)?;
    }
    Ok(())
}
