//! Plots as data, drawn by one function generic over the plotters backend.
//!
//! A [`Figure`] holds everything a chart shows: title, axis labels, lines and shaded bands,
//! already reduced to a few points per pixel column ([`decimate`]). [`draw`] puts it on any
//! `DrawingArea<DB: DrawingBackend>`: the browser passes a canvas, the native tests an SVG string.
//! Drawing cost therefore depends on the plot's width in pixels, not on the number of samples.
//! `draw` maps the data to device pixels, clips every line and band at the plotting area
//! ([`clip`]: a value out of range is cut at the edge, never drawn along it) and simplifies in
//! pixel space ([`simplify`]); the axes carry round ticks that are exact multiples of their step
//! ([`ticks`]).
//!
//! [`figures`] builds the paper's figures (Figs. 3–6) and the others the dashboard shows.

pub mod clip;
pub mod decimate;
pub mod figures;
pub mod log_events;
pub mod log_figures;
pub mod log_photos;
pub mod packed;
pub mod ticks;

pub use clip::{clip_band, clip_polyline, PixelMap, Rect};
pub use decimate::{decimate, decimate_band, log10_line, simplify, simplify_into, Columns};

use crate::error::{Error, Result};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use ticks::Ticks;

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// A polyline, possibly broken into segments where data is missing.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Line {
    /// Legend label.
    pub label: String,
    /// Colour.
    pub color: Rgb,
    /// Stroke width in CSS pixels.
    pub width: f64,
    /// Opacity 0–1.
    pub alpha: f64,
    /// Segments of (x, y) points.
    pub segments: Vec<Vec<(f64, f64)>>,
}

/// A shaded band between a lower and an upper curve (same x values).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Band {
    /// Legend label.
    pub label: String,
    /// Fill colour (drawn translucent).
    pub color: Rgb,
    /// (x, lower, upper) points.
    pub points: Vec<(f64, f64, f64)>,
}

/// A stretch of x shaded over the whole height of the plot, behind everything, with its label
/// written at its top (a flight mode).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Span {
    /// Where it starts (x).
    pub x0: f64,
    /// Where it ends (x).
    pub x1: f64,
    /// Written at its top-left corner when it is wide enough.
    pub label: String,
    /// Fill colour (drawn light).
    pub color: Rgb,
}

/// A mark at one x along an edge of the plot: a tick from the frame into the plot. Logged
/// messages are ticks down from the top (longer for the more severe); camera triggers are
/// ticks up from the bottom ([`log_photos`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mark {
    /// Where (x).
    pub x: f64,
    /// Colour.
    pub color: Rgb,
    /// Tick length (CSS px) from the edge into the plot.
    pub length: f64,
    /// What it says (for a tooltip or a list).
    pub label: String,
    /// The edge it stands on (the top unless said).
    #[serde(default)]
    pub edge: Edge,
}

/// The edge of the plotting area a [`Mark`] stands on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Edge {
    /// A tick down from the top (logged messages).
    #[default]
    Top,
    /// A tick up from the bottom, thinner (camera triggers, which come every few seconds).
    Bottom,
}

/// Everything one chart shows.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Figure {
    /// Caption.
    pub title: String,
    /// x-axis description.
    pub x_label: String,
    /// y-axis description.
    pub y_label: String,
    /// The y values are log10 of the quantity; axis labels show 10^y.
    pub log_y: bool,
    /// x range.
    pub x_range: (f64, f64),
    /// y range.
    pub y_range: (f64, f64),
    /// Bands, drawn first.
    pub bands: Vec<Band>,
    /// Lines, drawn in order.
    pub lines: Vec<Line>,
    /// Horizontal reference lines: (y, colour, label).
    pub rules: Vec<(f64, Rgb, String)>,
    /// Shaded stretches of x (flight modes), drawn before everything else.
    #[serde(default)]
    pub spans: Vec<Span>,
    /// Marks along the top (logged messages) or the bottom (camera triggers), drawn last;
    /// `(label, colour)` legend entries for them in `mark_legend`.
    #[serde(default)]
    pub marks: Vec<Mark>,
    /// Legend entries of the marks: label and colour.
    #[serde(default)]
    pub mark_legend: Vec<(String, Rgb)>,
}

impl Line {
    /// A line: legend label, colour, stroke width (CSS px), opacity and reduced segments.
    pub fn new(
        label: impl Into<String>,
        color: Rgb,
        width: f64,
        alpha: f64,
        segments: Vec<Vec<(f64, f64)>>,
    ) -> Line {
        Line {
            label: label.into(),
            color,
            width,
            alpha,
            segments,
        }
    }
}

impl Figure {
    /// Adds `K` lines, each described by (label, colour, width in CSS px, opacity), with their
    /// reduced segments (as [`Columns::lines`] returns them).
    pub fn push_lines<const K: usize>(
        &mut self,
        specs: [(&str, Rgb, f64, f64); K],
        segments: [Vec<Vec<(f64, f64)>>; K],
    ) {
        for ((label, color, width, alpha), segs) in specs.into_iter().zip(segments) {
            self.lines.push(Line::new(label, color, width, alpha, segs));
        }
    }

    /// An empty figure over time (s) on `x_range`, to be filled in; the y range is set last,
    /// from the data ([`auto_range`]).
    pub fn over_time(x_range: (f64, f64), y_label: &str) -> Figure {
        Figure {
            title: String::new(),
            x_label: "time (s)".into(),
            y_label: y_label.into(),
            log_y: false,
            x_range,
            y_range: (0.0, 1.0),
            bands: vec![],
            lines: vec![],
            rules: vec![],
            spans: vec![],
            marks: vec![],
            mark_legend: vec![],
        }
    }
}

/// Where the plotting area of a drawn figure ended up, for mapping the cursor back to data.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Frame {
    /// Left and right pixel of the plotting area.
    pub px: (i32, i32),
    /// Top and bottom pixel of the plotting area.
    pub py: (i32, i32),
    /// The x range shown.
    pub x_range: (f64, f64),
    /// The y range shown.
    pub y_range: (f64, f64),
}

impl Frame {
    /// The x value under pixel column `px`, or None outside the plotting area.
    pub fn x_at(&self, px: f64) -> Option<f64> {
        let (l, r) = (self.px.0 as f64, self.px.1 as f64);
        if px < l || px > r || r <= l {
            return None;
        }
        Some(self.x_range.0 + (px - l) / (r - l) * (self.x_range.1 - self.x_range.0))
    }
}

/// The index in `0..len` whose time `t_of(i)` (increasing) is nearest to `t`; 0 when `len` is 0.
pub fn nearest_index(len: usize, t_of: impl Fn(usize) -> f64, t: f64) -> usize {
    if len == 0 {
        return 0;
    }
    // First index with t_of(i) >= t.
    let (mut lo, mut hi) = (0, len);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if t_of(mid) < t {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    if lo == 0 {
        0
    } else if lo == len || (t - t_of(lo - 1)) <= (t_of(lo) - t) {
        lo - 1
    } else {
        lo
    }
}

/// Drawing style: `scale` is the device-pixel ratio (fonts and strokes grow with it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    /// Device pixels per CSS pixel.
    pub scale: f64,
}

impl Default for Style {
    fn default() -> Self {
        Style { scale: 1.0 }
    }
}

fn plot_err(e: impl std::fmt::Display) -> Error {
    Error::Plot(e.to_string())
}

fn color(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// The label of tick `v` of an axis with ticks `ticks`: on a log axis (`v` is log10 of the
/// value) the value 10^v, otherwise `v` to the step's precision ([`Ticks::label`]).
fn tick_label(v: f64, log: bool, ticks: &Ticks) -> String {
    if log {
        let p = 10f64.powf(v);
        if (1e-3..1e4).contains(&p) {
            format!("{}", (p * 1e3).round() / 1e3)
        } else {
            format!("{p:.0e}")
        }
    } else {
        ticks.label(v)
    }
}

/// At most this many labelled ticks on the x axis, and on the y axis; up to ten times as many
/// light grid lines.
const X_TICKS: usize = 8;
const Y_TICKS: usize = 6;

/// How far (in device pixels, vertically) a drawn line may pass from a point it leaves out.
const SIMPLIFY_PX: f64 = 0.25;

/// Draws `fig` filling `area`; returns where the plotting area is.
pub fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &Figure,
    style: &Style,
) -> Result<Frame> {
    let s = style.scale.clamp(0.5, 4.0);
    let px = |v: f64| (v * s).round() as i32;
    area.fill(&WHITE).map_err(plot_err)?;
    let (x0, x1) = fig.x_range;
    let (mut y0, mut y1) = fig.y_range;
    if !(x0.is_finite() && x1.is_finite() && x1 > x0) {
        return Err(Error::Plot(format!("`{}`: empty x range", fig.title)));
    }
    if !(y0.is_finite() && y1.is_finite()) {
        return Err(Error::Plot(format!("`{}`: non-finite y range", fig.title)));
    }
    if y1 <= y0 {
        let pad = if y0 == 0.0 { 1.0 } else { y0.abs() * 0.05 };
        y0 -= pad;
        y1 += pad;
    }
    let font = ("sans-serif", 12.0 * s).into_font();
    // Our own ticks, exact multiples of a round step (plotters adds its steps up, which leaves
    // residues such as -4e-17 where the tick is zero).
    let (x_ticks, y_ticks) = (ticks::ticks(x0, x1, X_TICKS), ticks::ticks(y0, y1, Y_TICKS));
    let x_spec = Axis::new((x0, x1), &x_ticks, 10 * X_TICKS);
    let y_spec = Axis::new((y0, y1), &y_ticks, 10 * Y_TICKS);
    let mut chart = ChartBuilder::on(area)
        .caption(&fig.title, ("sans-serif", 14.0 * s).into_font())
        .margin(px(8.0))
        .x_label_area_size(px(34.0))
        .y_label_area_size(px(58.0))
        .build_cartesian_2d(x_spec, y_spec)
        .map_err(plot_err)?;
    let log = fig.log_y;
    chart
        .configure_mesh()
        .x_desc(fig.x_label.as_str())
        .y_desc(fig.y_label.as_str())
        .label_style(font.clone())
        .axis_desc_style(font.clone())
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .x_label_formatter(&|v| tick_label(*v, false, &x_ticks))
        .y_label_formatter(&|v| tick_label(*v, log, &y_ticks))
        .draw()
        .map_err(plot_err)?;
    // Lines and bands are drawn in pixel space on the plotting area: clipped to it (a value out
    // of range is cut at the edge, not moved onto it, [`clip`]), then simplified: points the
    // drawn line passes within a quarter of a device pixel of anyway are left out
    // ([`simplify`]), so smooth curves cost a few points per bend.
    let plot = chart.plotting_area();
    let (xr, yr) = plot.get_pixel_range();
    let size = (xr.end - xr.start, yr.end - yr.start);
    let pixels = Pixels {
        map: PixelMap::new((x0, x1), (y0, y1), size),
        area: plot.strip_coord_spec(),
        rows: size.1,
    };
    let mut bufs = Buffers::default();
    let mut legend: Vec<(&str, LegendMark)> = Vec::new();
    draw_spans(&pixels, &fig.spans, s)?;
    for b in &fig.bands {
        pixels.band(&b.points, color(b.color).mix(0.25).filled(), &mut bufs)?;
        legend.push((b.label.as_str(), LegendMark::Band(b.color)));
    }
    for (y, c, label) in &fig.rules {
        let st = ShapeStyle::from(&color(*c)).stroke_width(px(1.0).max(1) as u32);
        pixels.line(&[(x0, *y), (x1, *y)], st, &mut bufs)?;
        legend.push((label.as_str(), LegendMark::Line(*c, 1.0, 1.0)));
    }
    for l in &fig.lines {
        let st =
            ShapeStyle::from(&color(l.color).mix(l.alpha)).stroke_width(px(l.width).max(1) as u32);
        for seg in &l.segments {
            pixels.line(seg, st, &mut bufs)?;
        }
        legend.push((
            l.label.as_str(),
            LegendMark::Line(l.color, l.width, l.alpha),
        ));
    }
    draw_marks(&pixels, &fig.marks, s)?;
    for (label, c) in &fig.mark_legend {
        legend.push((label.as_str(), LegendMark::Line(*c, 2.0, 1.0)));
    }
    draw_legend(area, &legend, (xr.end, yr.start), s)?;
    area.present().map_err(plot_err)?;
    Ok(Frame {
        px: (xr.start, xr.end),
        py: (yr.start, yr.end),
        x_range: (x0, x1),
        y_range: (y0, y1),
    })
}

/// One axis as plotters sees it: the range, mapped as plotters maps any `f64` range, with our
/// ticks ([`ticks::ticks`]) as its bold key points and the light grid lines between them.
struct Axis {
    range: RangedCoordf64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Axis {
    /// The axis over `range` with the ticks `ticks` and at most `light` light grid lines.
    fn new(range: (f64, f64), ticks: &Ticks, light: usize) -> Axis {
        Axis {
            range: (range.0..range.1).into(),
            bold: ticks.values.clone(),
            light: ticks.light(range.0, range.1, light),
        }
    }
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.range.map(value, limit)
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.range.range()
    }
}

/// The buffers drawing reuses from one polyline to the next.
#[derive(Default)]
struct Buffers {
    /// The current clipped piece (of a line, or a band's upper edge).
    piece: Vec<clip::Px>,
    /// A band's lower edge.
    lower: Vec<clip::Px>,
    /// The simplified piece.
    kept: Vec<clip::Px>,
}

/// Drawing in pixel space on a figure's plotting area.
struct Pixels<DB: DrawingBackend> {
    /// Data to device pixels on the area.
    map: PixelMap,
    /// The plotting area, in device pixels from its top-left corner.
    area: DrawingArea<DB, Shift>,
    /// Its height in pixels.
    rows: i32,
}

/// The device pixel of `p`, rounded as plotters rounds its own coordinates (so a line at a
/// tick's value lies on its grid line).
fn pixel(p: clip::Px) -> (i32, i32) {
    ((p.0 + 1e-3).floor() as i32, (p.1 - 1e-3).ceil() as i32)
}

impl<DB: DrawingBackend> Pixels<DB> {
    /// Draws the polyline through the data points `points`, clipped to the area. The area's top
    /// and bottom rows are kept for where a line crosses out of it: a point inside that would
    /// round onto them is drawn one row in, so a line along the frame is never data.
    fn line(&self, points: &[(f64, f64)], style: ShapeStyle, bufs: &mut Buffers) -> Result<()> {
        let rect = self.map.rect();
        let (top, bottom) = (0, self.rows - 1);
        let inner = |y: i32| {
            if bottom - top >= 2 {
                y.clamp(top + 1, bottom - 1)
            } else {
                y
            }
        };
        let Buffers { piece, kept, .. } = bufs;
        let points = points.iter().map(|&p| self.map.point(p));
        clip::clip_polyline_with(points, &rect, piece, |p| {
            simplify_into(p.points, SIMPLIFY_PX, kept);
            let last = kept.len() - 1;
            let mut path: Vec<(i32, i32)> = Vec::with_capacity(kept.len());
            for (i, &q) in kept.iter().enumerate() {
                let (x, y) = pixel(q);
                let crossing = (i == 0 && p.enters) || (i == last && p.leaves);
                let at = (x, if crossing { y } else { inner(y) });
                if path.last() != Some(&at) {
                    path.push(at);
                }
            }
            if path.len() < 2 {
                return Ok(());
            }
            self.area
                .draw(&PathElement::new(path, style))
                .map_err(plot_err)
        })
    }

    /// Fills the band through the data points `points`, clipped to the area.
    fn band(
        &self,
        points: &[(f64, f64, f64)],
        style: ShapeStyle,
        bufs: &mut Buffers,
    ) -> Result<()> {
        let rect = self.map.rect();
        let Buffers { piece, lower, kept } = bufs;
        let m = &self.map;
        let points = points.iter().map(|&(x, a, b)| (m.x(x), m.y(a), m.y(b)));
        clip::clip_band_with(points, &rect, piece, lower, |upper, lower| {
            let mut poly: Vec<(i32, i32)> = Vec::with_capacity(upper.len() + lower.len());
            simplify_into(upper, SIMPLIFY_PX, kept);
            poly.extend(kept.iter().map(|&q| pixel(q)));
            simplify_into(lower, SIMPLIFY_PX, kept);
            poly.extend(kept.iter().rev().map(|&q| pixel(q)));
            self.area.draw(&Polygon::new(poly, style)).map_err(plot_err)
        })
    }
}

/// Shades each span over the plot's height (light, so the lines read over it) and writes its
/// label at its top where it fits.
fn draw_spans<DB: DrawingBackend>(p: &Pixels<DB>, spans: &[Span], s: f64) -> Result<()> {
    let rect = p.map.rect();
    let (top, bottom) = (rect.top.round() as i32, rect.bottom.round() as i32);
    let font = ("sans-serif", 11.0 * s)
        .into_font()
        .color(&RGBColor(60, 60, 60));
    for sp in spans {
        let (a, b) = (p.map.x(sp.x0), p.map.x(sp.x1));
        if !(a.is_finite() && b.is_finite()) {
            continue;
        }
        let (a, b) = (a.max(rect.left), b.min(rect.right));
        if b <= a {
            continue;
        }
        let (a, b) = (a.round() as i32, b.round() as i32);
        p.area
            .draw(&Rectangle::new(
                [(a, top), (b.max(a + 1), bottom)],
                color(sp.color).mix(0.22).filled(),
            ))
            .map_err(plot_err)?;
        let (w, _) = p
            .area
            .estimate_text_size(&sp.label, &font)
            .map_err(plot_err)?;
        if (b - a) as u32 > w + (6.0 * s) as u32 {
            p.area
                .draw(&Text::new(
                    sp.label.clone(),
                    (a + (3.0 * s) as i32, top + (16.0 * s) as i32),
                    font.clone(),
                ))
                .map_err(plot_err)?;
        }
    }
    Ok(())
}

/// Draws each mark as a tick from its edge of the plot into it: 2 CSS px wide from the top,
/// 1 px from the bottom (triggers come a few pixels apart on a whole survey).
fn draw_marks<DB: DrawingBackend>(p: &Pixels<DB>, marks: &[Mark], s: f64) -> Result<()> {
    let rect = p.map.rect();
    let (top, bottom) = (rect.top.round() as i32, rect.bottom.round() as i32);
    for m in marks {
        let x = p.map.x(m.x);
        if !(x.is_finite() && x >= rect.left && x <= rect.right) {
            continue;
        }
        let x = x.round() as i32;
        let len = (m.length.clamp(2.0, 40.0) * s).round() as i32;
        let (from, to, width) = match m.edge {
            Edge::Top => (top, top + len, 2.0),
            Edge::Bottom => (bottom, bottom - len, 1.0),
        };
        let st =
            ShapeStyle::from(&color(m.color)).stroke_width((width * s).round().max(1.0) as u32);
        p.area
            .draw(&PathElement::new(vec![(x, from), (x, to)], st))
            .map_err(plot_err)?;
    }
    Ok(())
}

/// What a legend entry shows beside its label.
#[derive(Debug, Clone, Copy)]
enum LegendMark {
    /// A stroke: colour, width (CSS px), opacity.
    Line(Rgb, f64, f64),
    /// A translucent fill.
    Band(Rgb),
}

/// Draws the legend in the upper-right corner of the plotting area, whose top-right pixel is
/// `corner`. Text is measured through the drawing area, i.e. by the backend (the browser's canvas
/// measures it without touching the page layout).
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(&str, LegendMark)],
    corner: (i32, i32),
    s: f64,
) -> Result<()> {
    let entries: Vec<&(&str, LegendMark)> = entries.iter().filter(|(l, _)| !l.is_empty()).collect();
    if entries.is_empty() {
        return Ok(());
    }
    let px = |v: f64| (v * s).round() as i32;
    let font = ("sans-serif", 12.0 * s).into_font();
    let mut text_w = 0;
    for (label, _) in &entries {
        let (w, _) = area
            .estimate_text_size(label, &TextStyle::from(font.clone()))
            .map_err(plot_err)?;
        text_w = text_w.max(w as i32);
    }
    let (pad, mark_w, row_h) = (px(6.0), px(20.0), px(16.0));
    let width = pad * 3 + mark_w + text_w;
    let height = pad * 2 + row_h * entries.len() as i32;
    let (x0, y0) = (corner.0 - width - px(6.0), corner.1 + px(6.0));
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + width, y0 + height)],
        WHITE.mix(0.85).filled(),
    ))
    .map_err(plot_err)?;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + width, y0 + height)],
        RGBColor(180, 180, 180),
    ))
    .map_err(plot_err)?;
    for (i, (label, mark)) in entries.iter().enumerate() {
        let yc = y0 + pad + row_h * i as i32 + row_h / 2;
        let xm = x0 + pad;
        match *mark {
            LegendMark::Line(c, w, a) => {
                let st = ShapeStyle::from(&color(c).mix(a)).stroke_width(px(w).max(1) as u32);
                area.draw(&PathElement::new(vec![(xm, yc), (xm + mark_w, yc)], st))
                    .map_err(plot_err)?;
            }
            LegendMark::Band(c) => {
                area.draw(&Rectangle::new(
                    [(xm, yc - px(5.0)), (xm + mark_w, yc + px(5.0))],
                    color(c).mix(0.25).filled(),
                ))
                .map_err(plot_err)?;
            }
        }
        let style = TextStyle::from(font.clone()).pos(Pos::new(HPos::Left, VPos::Center));
        area.draw(&Text::new(
            label.to_string(),
            (xm + mark_w + pad, yc),
            style,
        ))
        .map_err(plot_err)?;
    }
    Ok(())
}

/// Draws `fig` into an SVG document of `width`×`height` pixels (native use and tests).
pub fn to_svg(fig: &Figure, width: u32, height: u32) -> Result<String> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (width, height)).into_drawing_area();
        draw(&root, fig, &Style::default())?;
    }
    Ok(out)
}

/// A y range covering every line and band point with x ≥ `from` (all points when none
/// qualifies), padded by 5 %.
pub fn auto_range(fig: &Figure, from: f64) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut take = |x: f64, y: f64| {
        if x >= from && y.is_finite() {
            lo = lo.min(y);
            hi = hi.max(y);
        }
    };
    for l in &fig.lines {
        for p in l.segments.iter().flatten() {
            take(p.0, p.1);
        }
    }
    for b in &fig.bands {
        for p in &b.points {
            take(p.0, p.1);
            take(p.0, p.2);
        }
    }
    for r in &fig.rules {
        take(f64::INFINITY, r.0);
    }
    if !lo.is_finite() {
        if from > f64::NEG_INFINITY {
            return auto_range(fig, f64::NEG_INFINITY);
        }
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fig() -> Figure {
        Figure {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            log_y: false,
            x_range: (0.0, 10.0),
            y_range: (0.0, 1.0),
            bands: vec![Band {
                label: "b".into(),
                color: (0, 0, 255),
                points: vec![(0.0, 0.1, 0.3), (10.0, 0.2, 0.4)],
            }],
            lines: vec![Line {
                label: "line".into(),
                color: (255, 0, 0),
                width: 1.5,
                alpha: 1.0,
                segments: vec![vec![(0.0, 0.0), (5.0, 0.5)], vec![(6.0, 0.6), (10.0, 1.0)]],
            }],
            rules: vec![(0.5, (0, 0, 0), "rule".into())],
            spans: vec![],
            marks: vec![],
            mark_legend: vec![],
        }
    }

    #[test]
    fn svg_has_the_lines_labels_and_frame() {
        let svg = to_svg(&fig(), 640, 360).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(
            svg.contains("<polyline") || svg.contains("<path"),
            "no lines"
        );
        assert!(
            svg.contains("\nline\n") && svg.contains("\nrule\n"),
            "legend missing"
        );
        assert!(svg.contains("<polygon"), "band missing");
    }

    #[test]
    fn frame_maps_pixels_back_to_x() {
        let mut svg = String::new();
        let frame = {
            let root = SVGBackend::with_string(&mut svg, (640, 360)).into_drawing_area();
            draw(&root, &fig(), &Style::default()).unwrap()
        };
        assert!(frame.px.0 > 0 && frame.px.1 <= 640 && frame.px.0 < frame.px.1);
        assert_eq!(frame.x_at(frame.px.0 as f64), Some(0.0));
        assert!((frame.x_at(frame.px.1 as f64).unwrap() - 10.0).abs() < 1e-9);
        assert_eq!(frame.x_at(0.0), None);
    }

    #[test]
    fn bad_ranges_are_errors_not_panics() {
        let mut f = fig();
        f.x_range = (1.0, 1.0);
        assert!(to_svg(&f, 100, 100).is_err());
        let mut f = fig();
        f.y_range = (f64::NAN, 1.0);
        assert!(to_svg(&f, 100, 100).is_err());
        let mut f = fig();
        f.y_range = (3.0, 3.0);
        assert!(to_svg(&f, 100, 100).is_ok());
    }

    #[test]
    fn auto_range_pads_and_respects_from() {
        let f = fig();
        let (lo, hi) = auto_range(&f, f64::NEG_INFINITY);
        assert!(lo < 0.0 && hi > 1.0);
        let (lo, _) = auto_range(&f, 6.0);
        assert!(lo > 0.15, "{lo}");
    }

    /// Every `<polyline>` of an SVG document: its stroke colour and points.
    fn polylines(svg: &str) -> Vec<(String, Vec<(i32, i32)>)> {
        let attr = |tag: &str, name: &str| {
            let at = tag.find(&format!(" {name}=\""))? + name.len() + 3;
            Some(tag[at..at + tag[at..].find('"')?].to_string())
        };
        svg.split("<polyline")
            .skip(1)
            .map(|rest| {
                let tag = &rest[..rest.find("/>").unwrap()];
                let points = attr(tag, "points")
                    .unwrap()
                    .split_whitespace()
                    .map(|xy| {
                        let (x, y) = xy.split_once(',').unwrap();
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect();
                (attr(tag, "stroke").unwrap(), points)
            })
            .collect()
    }

    /// A figure over [0, 10] × [−1, 1] with a sine of amplitude 3 (out of range most of the
    /// time), a line entirely above the range, a rule below it and a band wider than it; no
    /// labels, so no legend.
    fn out_of_range() -> Figure {
        let sine: Vec<(f64, f64)> = (0..=2000)
            .map(|i| {
                let x = i as f64 * 0.005;
                (x, 3.0 * (x * 1.3).sin())
            })
            .collect();
        let above: Vec<(f64, f64)> = (0..=100).map(|i| (i as f64 * 0.1, 1.5)).collect();
        Figure {
            title: String::new(),
            x_label: "x".into(),
            y_label: "y".into(),
            log_y: false,
            x_range: (0.0, 10.0),
            y_range: (-1.0, 1.0),
            bands: vec![Band {
                label: String::new(),
                color: (0, 0, 255),
                points: (0..=100)
                    .map(|i| (i as f64 * 0.1, -2.0 + i as f64 * 0.01, 2.0))
                    .collect(),
            }],
            lines: vec![
                Line::new("", (255, 0, 0), 2.0, 1.0, vec![sine]),
                Line::new("", (0, 128, 0), 2.0, 1.0, vec![above]),
            ],
            rules: vec![(-1.2, (1, 2, 3), String::new())],
            spans: vec![],
            marks: vec![],
            mark_legend: vec![],
        }
    }

    #[test]
    fn lines_out_of_range_are_cut_at_the_frame_not_drawn_along_it() {
        let fig = out_of_range();
        let mut svg = String::new();
        let frame = {
            let root = SVGBackend::with_string(&mut svg, (640, 360)).into_drawing_area();
            draw(&root, &fig, &Style::default()).unwrap()
        };
        // y1 maps to the area's top row, y0 to its bottom row (plotters' mapping).
        let (top, bottom) = (frame.py.0, frame.py.1 - 1);
        let lines = polylines(&svg);
        let sine: Vec<&Vec<(i32, i32)>> = lines
            .iter()
            .filter(|(c, _)| c == "#FF0000")
            .map(|(_, p)| p)
            .collect();
        // 3 sin(1.3 x) on [0, 10] (1.3 x up to 13 > 4π + asin(1/3)) is in [−1, 1] five times.
        assert_eq!(sine.len(), 5, "{sine:?}");
        for (k, piece) in sine.iter().enumerate() {
            assert!(piece.len() >= 2);
            for (i, &(x, y)) in piece.iter().enumerate() {
                assert!(x >= frame.px.0 && x < frame.px.1, "{x} outside");
                assert!(y >= top && y <= bottom, "{y} outside [{top}, {bottom}]");
                // Only a crossing touches the top or bottom row: the first point of every piece
                // but the one starting at x = 0, and the last of every piece (at x = 10 the sine
                // is out of range again).
                let crossing = (i == 0 && k > 0) || i == piece.len() - 1;
                if !crossing {
                    assert!(y != top && y != bottom, "piece {k} point {i} on the frame");
                }
            }
        }
        // The crossings: where 3 sin(1.3 x) = ±1, two at the top row (y = 1), two at the bottom.
        let ends: Vec<(i32, i32)> = sine
            .iter()
            .flat_map(|p| [p[0], p[p.len() - 1]])
            .skip(1)
            .collect();
        let asin = (1.0f64 / 3.0).asin();
        let pi = std::f64::consts::PI;
        let want = [
            asin,
            pi - asin,
            pi + asin,
            2.0 * pi - asin,
            2.0 * pi + asin,
            3.0 * pi - asin,
            3.0 * pi + asin,
            4.0 * pi - asin,
            4.0 * pi + asin,
        ];
        assert_eq!(ends.len(), want.len());
        let width = f64::from(frame.px.1 - 1 - frame.px.0);
        for (i, (&(x, y), phase)) in ends.iter().zip(want).enumerate() {
            let want_x = f64::from(frame.px.0) + phase / 1.3 / 10.0 * width;
            assert!((f64::from(x) - want_x).abs() <= 1.0, "{x} vs {want_x}");
            let want_y = if (i / 2) % 2 == 0 { top } else { bottom };
            assert_eq!(y, want_y, "crossing {i}");
        }
        // Entirely above: not drawn. The rule below the range: not drawn.
        assert!(!lines.iter().any(|(c, _)| c == "#008000"));
        assert!(!lines.iter().any(|(c, _)| c == "#010203"));
        // The band, wider than the range, fills the area to its edges and no further.
        let band = svg.split("<polygon").nth(1).unwrap();
        let points = band.split("points=\"").nth(1).unwrap();
        for xy in points[..points.find('"').unwrap()].split_whitespace() {
            let (x, y) = xy.split_once(',').unwrap();
            let (x, y): (i32, i32) = (x.parse().unwrap(), y.parse().unwrap());
            assert!(x >= frame.px.0 && x < frame.px.1 && y >= top && y <= bottom);
        }
    }

    #[test]
    fn log_ticks_read_as_powers_of_ten() {
        let t = ticks::ticks(-6.0, 3.0, 6);
        assert_eq!(tick_label(2.0, true, &t), "100");
        assert_eq!(tick_label(-1.0, true, &t), "0.1");
        assert_eq!(tick_label(-6.0, true, &t), "1e-6");
        assert_eq!(tick_label(0.0, true, &t), "1");
        let t = ticks::ticks(0.0, 3.0, 7);
        assert_eq!(tick_label(2.5, false, &t), "2.5");
    }

    /// The text of every `<text>` element of an SVG document.
    fn texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|rest| {
                let body = &rest[rest.find('>')? + 1..rest.find("</text>")?];
                Some(body.trim().to_string())
            })
            .collect()
    }

    #[test]
    fn a_tick_at_zero_reads_0_on_both_axes() {
        for (lo, hi) in [
            (-1.0, 1.0),
            (-0.3, 0.7),
            (-1e-3, 2e-3),
            (-0.1 - 0.2, 0.7),
            (-2.6119, 2.2004),
            (-7e-7, 3e-7),
            // Where plotters' own ticks put zero at -2.8e-17, -1.1e-16, -1.1e-19 and 1.7e-18.
            (-0.15543123447480114, 0.09461572185270614),
            (-0.58084531315886, 0.015630606617174858),
            (-0.0004008708027428765, 0.00022768611660722849),
            (-0.012380513357867898, 0.01192324099598029),
        ] {
            let mut f = out_of_range();
            f.x_range = (lo, hi);
            f.y_range = (lo, hi);
            let labels = texts(&to_svg(&f, 640, 360).unwrap());
            let zeros = labels.iter().filter(|l| *l == "0").count();
            assert_eq!(zeros, 2, "[{lo}, {hi}]: {labels:?}");
            for l in &labels {
                // No residue such as -4e-17 or 5.551115123125783e-17.
                let residue = l
                    .split_once("e-")
                    .is_some_and(|(_, x)| x.parse::<i32>().is_ok_and(|x| x >= 10));
                assert!(!residue && l.len() <= 8, "[{lo}, {hi}]: {l} in {labels:?}");
            }
        }
    }
}
