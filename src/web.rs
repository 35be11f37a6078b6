//! The browser boundary: every `#[wasm_bindgen]` item lives here, and nothing else in the crate
//! knows about JavaScript.
//!
//! One call per user interaction: [`Dashboard::update`] takes the whole parameter object,
//! simulates, filters, smooths and redraws every figure, and returns a small summary; the run
//! stays in Rust for the tooltip ([`Dashboard::hover`]) and the CSV download. Errors arrive in
//! JavaScript as `Error` exceptions whose message is the core's message and whose `field`
//! property names the offending parameter (e.g. `filter.gpsVar[0]`) when there is one. A panic
//! (which would be a bug) is reported on the page by the panic hook instead of dying silently.

use crate::error::Error;
use crate::montecarlo::MonteCarlo;
use crate::params::Params;
use crate::plot::figures::{self, FigureKind, SIMULATION_FIGURES};
use crate::plot::{draw, Figure, Frame, Style};
use crate::simulation::{simulate, simulate_timed, Draws, Run};
use plotters::prelude::{DrawingBackend, IntoDrawingArea};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind, FontTransform,
};
use plotters_canvas::CanvasBackend;
use serde::Serialize;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;

impl From<Error> for JsValue {
    fn from(e: Error) -> JsValue {
        let err = js_sys::Error::new(&e.to_string());
        if let Error::InvalidParameter { name, .. } = &e {
            let _ = js_sys::Reflect::set(&err, &"field".into(), &name.into());
        }
        err.into()
    }
}

/// The message of a JS exception (an `Error`'s message, or the thrown value as a string).
fn js_message(e: &JsValue) -> String {
    e.dyn_ref::<js_sys::Error>()
        .map(|e| String::from(e.message()))
        .or_else(|| e.as_string())
        .unwrap_or_else(|| "unknown error".into())
}

fn js_err(msg: impl std::fmt::Display) -> JsValue {
    js_sys::Error::new(&msg.to_string()).into()
}

/// Figures for [`LogView::draw`] ([`crate::plot::packed`]): `{figures, points}`, the
/// skeleton as JSON text and the points as a `Float64Array` the worker hands over without a copy.
fn figures_packed(figures: &[Figure]) -> Result<JsValue, JsValue> {
    let (skeleton, points) = crate::plot::packed::pack(figures);
    let out = js_sys::Object::new();
    let json = serde_json::to_string(&skeleton).map_err(|e| js_err(format!("log figures: {e}")))?;
    js_sys::Reflect::set(&out, &"figures".into(), &json.into())?;
    js_sys::Reflect::set(
        &out,
        &"points".into(),
        &js_sys::Float64Array::from(&points[..]),
    )?;
    Ok(out.into())
}

fn to_js<T: Serialize>(v: &T) -> Result<JsValue, JsValue> {
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .map_err(js_err)
}

/// Reads a parameter object. serde-wasm-bindgen only looks up the fields a struct declares, so
/// `deny_unknown_fields` never fires; an unknown key is found by comparing the input's keys with
/// those of the parsed parameters written back out, and named with its path.
fn params_from(v: JsValue) -> Result<Params, JsValue> {
    let p: Params =
        serde_wasm_bindgen::from_value(v.clone()).map_err(|e| Error::Params(e.to_string()))?;
    let known = to_js(&p)?;
    if let Some(path) = unknown_key(&v, &known, "") {
        return Err(Error::Params(format!("unknown field `{path}`")).into());
    }
    p.validate()?;
    Ok(p)
}

fn unknown_key(input: &JsValue, known: &JsValue, prefix: &str) -> Option<String> {
    if !input.is_object() || js_sys::Array::is_array(input) || !known.is_object() {
        return None;
    }
    let obj: &js_sys::Object = input.unchecked_ref();
    for key in js_sys::Object::keys(obj).iter() {
        let name = key.as_string().unwrap_or_default();
        let path = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        if !js_sys::Reflect::has(known, &key).unwrap_or(false) {
            return Some(path);
        }
        let (Ok(a), Ok(b)) = (
            js_sys::Reflect::get(input, &key),
            js_sys::Reflect::get(known, &key),
        ) else {
            continue;
        };
        if let Some(found) = unknown_key(&a, &b, &path) {
            return Some(found);
        }
    }
    None
}

/// Installs the panic hook: a panic is logged to the console and shown in the page's
/// `#fatal` element, so a bug is never a silent dead page.
#[wasm_bindgen(start)]
pub fn start() {
    std::panic::set_hook(Box::new(|info| {
        console_error_panic_hook::hook(info);
        let msg = format!("Internal error (please reload the page): {info}");
        if let Some(el) = web_sys::window()
            .and_then(|w| w.document())
            .and_then(|d| d.get_element_by_id("fatal"))
        {
            el.set_text_content(Some(&msg));
            let _ = el.set_attribute("class", "fatal shown");
        }
    }));
}

/// The paper's parameters (SPEC.md §6) as a plain object.
#[wasm_bindgen(js_name = defaultParams)]
pub fn default_params() -> Result<JsValue, JsValue> {
    to_js(&Params::default())
}

/// Fills in defaults and validates a parameter object; returns the complete object or throws.
#[wasm_bindgen(js_name = normalizeParams)]
pub fn normalize_params(params: JsValue) -> Result<JsValue, JsValue> {
    to_js(&params_from(params)?)
}

/// Runs the simulation once and returns its metrics, without drawing (used by tests and the
/// benchmark harness).
#[wasm_bindgen(js_name = simulateMetrics)]
pub fn simulate_metrics(params: JsValue) -> Result<JsValue, JsValue> {
    let run = simulate(&params_from(params)?)?;
    to_js(&run.metrics)
}

/// The simulation CSV for these parameters (same bytes as `altfuse simulate`).
#[wasm_bindgen(js_name = simulationCsv)]
pub fn simulation_csv(params: JsValue) -> Result<String, JsValue> {
    let run = simulate(&params_from(params)?)?;
    Ok(crate::export::simulation_csv(&run)?)
}

/// Filtered altitude of a run as a Float64Array (tests compare wasm and native numbers).
#[wasm_bindgen(js_name = simulateAltitude)]
pub fn simulate_altitude(params: JsValue) -> Result<Vec<f64>, JsValue> {
    let run = simulate(&params_from(params)?)?;
    Ok(run.output.filtered.iter().map(|e| e.x[0]).collect())
}

/// `performance.now()` on the page or in a worker (both have `performance` on their global).
fn now_ms() -> f64 {
    js_sys::Reflect::get(&js_sys::global(), &"performance".into())
        .ok()
        .and_then(|p| p.dyn_into::<web_sys::Performance>().ok())
        .map_or(0.0, |p| p.now())
}

/// The canvas backend with text measured by the 2D context's `measureText`.
///
/// plotters' web font code measures every label by adding a styled `<span>` to the document and
/// reading its layout, which forces a synchronous page layout per label (about 15 ms for the five
/// figures) and needs inline style attributes. Measuring on the canvas costs microseconds.
///
/// It also strokes runs of straight lines of one opaque colour and width (the grid, the ticks,
/// the frame: a few hundred per figure) as one path, where plotters-canvas sets the style,
/// builds a path and strokes it for every line; the pixels are the same.
struct MeasuredCanvas {
    inner: CanvasBackend,
    context: web_sys::CanvasRenderingContext2d,
    /// Lines waiting to be stroked together.
    lines: Option<LineRun>,
    /// The text state last set on the context (font, fill colour, alignment, baseline), so
    /// that a label sets only what differs from the one before; `None` where unknown.
    font: std::cell::RefCell<Option<String>>,
    text_fill: Option<String>,
    text_anchor: Option<(&'static str, &'static str)>,
}

/// Straight lines of one colour and width: `(x0, y0, x1, y1)` each.
type LineRun = (BackendColor, u32, Vec<(f64, f64, f64, f64)>);

type CanvasErr = <CanvasBackend as DrawingBackend>::ErrorType;

/// A colour as the canvas takes it (the string plotters-canvas writes).
fn css_color(c: BackendColor) -> String {
    let (r, g, b) = c.rgb;
    format!("rgba({r},{g},{b},{})", c.alpha)
}
type DrawResult<T> = Result<T, DrawingErrorKind<CanvasErr>>;

impl MeasuredCanvas {
    /// Sets the context's font to `font` unless it is already (`&self`: text is measured
    /// through a shared reference too).
    fn set_font(&self, font: String) {
        let mut current = self.font.borrow_mut();
        if current.as_ref() != Some(&font) {
            self.context.set_font(&font);
            *current = Some(font);
        }
    }

    /// Strokes the waiting lines, if any, as one path. Called before every other drawing call;
    /// those may set the fill colour, so the text's is forgotten.
    fn flush(&mut self) {
        self.text_fill = None;
        let Some((color, width, lines)) = self.lines.take() else {
            return;
        };
        self.context.set_stroke_style_str(&css_color(color));
        self.context.set_line_width(f64::from(width));
        self.context.begin_path();
        for (x0, y0, x1, y1) in lines {
            self.context.move_to(x0, y0);
            self.context.line_to(x1, y1);
        }
        self.context.stroke();
    }
}

impl DrawingBackend for MeasuredCanvas {
    type ErrorType = CanvasErr;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }
    fn ensure_prepared(&mut self) -> DrawResult<()> {
        self.inner.ensure_prepared()
    }
    fn present(&mut self) -> DrawResult<()> {
        self.flush();
        self.inner.present()
    }
    fn draw_pixel(&mut self, p: BackendCoord, c: BackendColor) -> DrawResult<()> {
        self.flush();
        self.inner.draw_pixel(p, c)
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
    ) -> DrawResult<()> {
        let color = s.color();
        if color.alpha != 1.0 {
            // Translucent lines that cross would blend differently in one path.
            self.flush();
            return self.inner.draw_line(a, b, s);
        }
        let width = s.stroke_width();
        // As plotters-canvas: horizontal and vertical lines sit on pixel centres.
        let (mut x0, mut y0, mut x1, mut y1) = (
            f64::from(a.0),
            f64::from(a.1),
            f64::from(b.0),
            f64::from(b.1),
        );
        if a.0 == b.0 {
            x0 -= 0.5;
            x1 -= 0.5;
        }
        if a.1 == b.1 {
            y0 -= 0.5;
            y1 -= 0.5;
        }
        match &mut self.lines {
            Some((c, w, lines)) if c.rgb == color.rgb && c.alpha == color.alpha && *w == width => {
                lines.push((x0, y0, x1, y1))
            }
            _ => {
                self.flush();
                self.lines = Some((color, width, vec![(x0, y0, x1, y1)]));
            }
        }
        Ok(())
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
        fill: bool,
    ) -> DrawResult<()> {
        self.flush();
        self.inner.draw_rect(a, b, s, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        s: &S,
    ) -> DrawResult<()> {
        self.flush();
        self.inner.draw_path(path, s)
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        c: BackendCoord,
        r: u32,
        s: &S,
        fill: bool,
    ) -> DrawResult<()> {
        self.flush();
        self.inner.draw_circle(c, r, s, fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        v: I,
        s: &S,
    ) -> DrawResult<()> {
        self.flush();
        self.inner.fill_polygon(v, s)
    }
    /// As plotters-canvas draws text, but setting only the parts of the text state that
    /// changed since the last label (each setter parses a string on the browser's side).
    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        s: &T,
        pos: BackendCoord,
    ) -> DrawResult<()> {
        let color = s.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        // Lines drawn before the text must be under it.
        let fill = self.text_fill.take();
        self.flush();
        let want = css_color(color);
        if fill.as_ref() != Some(&want) {
            self.context.set_fill_style_str(&want);
        }
        self.text_fill = Some(want);
        let anchor = (
            match s.anchor().v_pos {
                VPos::Top => "top",
                VPos::Center => "middle",
                VPos::Bottom => "bottom",
            },
            match s.anchor().h_pos {
                HPos::Left => "start",
                HPos::Right => "end",
                HPos::Center => "center",
            },
        );
        if self.text_anchor != Some(anchor) {
            self.context.set_text_baseline(anchor.0);
            self.context.set_text_align(anchor.1);
            self.text_anchor = Some(anchor);
        }
        self.set_font(format!(
            "{} {}px {}",
            s.style().as_str(),
            s.size(),
            s.family().as_str()
        ));
        let turn = match s.transform() {
            FontTransform::None => 0.0,
            FontTransform::Rotate90 => 0.5,
            FontTransform::Rotate180 => 1.0,
            FontTransform::Rotate270 => 1.5,
        } * std::f64::consts::PI;
        let err = |e: JsValue| DrawingErrorKind::FontError(js_message(&e).into());
        if turn == 0.0 {
            return self
                .context
                .fill_text(text, f64::from(pos.0), f64::from(pos.1))
                .map_err(err);
        }
        // The state set above is saved with the transform and comes back with `restore`.
        self.context.save();
        let drawn = self
            .context
            .translate(f64::from(pos.0), f64::from(pos.1))
            .and_then(|()| self.context.rotate(turn))
            .and_then(|()| self.context.fill_text(text, 0.0, 0.0));
        self.context.restore();
        drawn.map_err(err)
    }
    fn estimate_text_size<T: BackendTextStyle>(&self, text: &str, s: &T) -> DrawResult<(u32, u32)> {
        self.set_font(format!(
            "{} {}px {}",
            s.style().as_str(),
            s.size(),
            s.family().as_str()
        ));
        let w = self
            .context
            .measure_text(text)
            .map(|m| m.width())
            .unwrap_or(0.0);
        Ok((w.ceil().max(0.0) as u32, s.size().ceil().max(0.0) as u32))
    }
    fn blit_bitmap(&mut self, pos: BackendCoord, size: (u32, u32), src: &[u8]) -> DrawResult<()> {
        self.flush();
        self.inner.blit_bitmap(pos, size, src)
    }
}

fn canvas(canvas_id: &str) -> Result<web_sys::HtmlCanvasElement, JsValue> {
    web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.get_element_by_id(canvas_id))
        .and_then(|e| e.dyn_into::<web_sys::HtmlCanvasElement>().ok())
        .ok_or_else(|| js_err(format!("no canvas with id `{canvas_id}` on the page")))
}

fn draw_on(canvas_id: &str, fig: &Figure, scale: f64) -> Result<Frame, JsValue> {
    let el = canvas(canvas_id)?;
    let context = el
        .get_context("2d")?
        .and_then(|c| c.dyn_into::<web_sys::CanvasRenderingContext2d>().ok())
        .ok_or_else(|| js_err(format!("canvas `{canvas_id}` has no 2D context")))?;
    let inner = CanvasBackend::with_canvas_object(el)
        .ok_or_else(|| js_err(format!("canvas `{canvas_id}` cannot be drawn on")))?;
    let area = MeasuredCanvas {
        inner,
        context,
        lines: None,
        font: Default::default(),
        text_fill: None,
        text_anchor: None,
    }
    .into_drawing_area();
    Ok(draw(&area, fig, &Style { scale })?)
}

/// Columns for decimation: the canvas width in device pixels.
fn canvas_width(canvas_id: &str) -> usize {
    canvas(canvas_id).map_or(800, |c| c.width() as usize)
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct UpdateSummary<'a> {
    metrics: &'a crate::simulation::Metrics,
    simulate_ms: f64,
    /// The parts of `simulate_ms`: generating the sensor samples, filtering and smoothing, the
    /// metrics.
    phases_ms: [f64; 3],
    /// Whether the sensor samples were the last run's (only what the filter assumes changed).
    reused_samples: bool,
    /// Whether the truth and noise draws were the last run's (same seed, times and trajectory).
    reused_draws: bool,
    /// Building the figures' data and drawing them.
    draw_ms: f64,
    /// The part of `draw_ms` spent building (decimating) the figures' data.
    build_ms: f64,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Hover {
    t: f64,
    rows: Vec<(String, Option<f64>, &'static str)>,
}

/// The simulation panel: owns the last good run and the canvases it draws on.
#[wasm_bindgen]
pub struct Dashboard {
    canvases: Vec<String>,
    run: Option<Run>,
    /// The truth and noise draws of the last run, replayed while only parameters that do not
    /// change them move.
    draws: Draws,
    frames: Vec<Option<Frame>>,
    mc: Option<MonteCarlo>,
    mc_canvases: Vec<String>,
}

#[wasm_bindgen]
impl Dashboard {
    /// A dashboard drawing the five simulation figures (variance, altitude, error, measurements,
    /// bias) on the canvases with these ids, and the two Monte-Carlo figures on `mc_canvases`.
    #[wasm_bindgen(constructor)]
    pub fn new(canvases: Vec<String>, mc_canvases: Vec<String>) -> Result<Dashboard, JsValue> {
        if canvases.len() != SIMULATION_FIGURES.len() || mc_canvases.len() != 2 {
            return Err(js_err(format!(
                "Dashboard needs {} simulation canvas ids and 2 Monte-Carlo canvas ids",
                SIMULATION_FIGURES.len()
            )));
        }
        Ok(Dashboard {
            canvases,
            run: None,
            draws: Draws::default(),
            frames: vec![None; SIMULATION_FIGURES.len()],
            mc: None,
            mc_canvases,
        })
    }

    /// Simulates with `params`, redraws every figure at device-pixel ratio `scale`, and returns
    /// `{metrics, simulateMs, phasesMs, reusedSamples, reusedDraws, drawMs, buildMs}`. On error
    /// nothing is replaced: the last good run and plots stay.
    pub fn update(&mut self, params: JsValue, scale: f64) -> Result<JsValue, JsValue> {
        let p = params_from(params)?;
        // A change to what the filter assumes keeps the last run's sensor samples.
        let t0 = now_ms();
        let (run, phases) = simulate_timed(&p, self.run.as_ref(), &mut self.draws, &now_ms)?;
        let t1 = now_ms();
        self.run = Some(run);
        let build_ms = self.redraw_all(scale)?;
        let t2 = now_ms();
        let run = self.run.as_ref().ok_or_else(|| js_err("no run"))?;
        to_js(&UpdateSummary {
            metrics: &run.metrics,
            simulate_ms: t1 - t0,
            phases_ms: phases.ms,
            reused_samples: phases.reused_samples,
            reused_draws: phases.reused_draws,
            draw_ms: t2 - t1,
            build_ms,
        })
    }

    /// Redraws the last run (after a resize). Does nothing before the first run.
    pub fn redraw(&mut self, scale: f64) -> Result<(), JsValue> {
        self.redraw_all(scale).map(|_| ())
    }

    /// Redraws every figure; returns the milliseconds spent building the figures' data (the
    /// rest of the time is the drawing).
    fn redraw_all(&mut self, scale: f64) -> Result<f64, JsValue> {
        let Some(run) = &self.run else { return Ok(0.0) };
        let widths: Vec<usize> = self.canvases.iter().map(|id| canvas_width(id)).collect();
        let t0 = now_ms();
        let figs = figures::build_all(&SIMULATION_FIGURES, run, &widths);
        let build_ms = now_ms() - t0;
        for (i, fig) in figs.iter().enumerate() {
            self.frames[i] = Some(draw_on(&self.canvases[i], fig, scale)?);
        }
        Ok(build_ms)
    }

    /// Tooltip data for figure `index` at canvas pixel column `px`: `{t, rows: [[label, value,
    /// unit]]}`, or `null` outside the plotting area.
    pub fn hover(&self, index: usize, px: f64) -> Result<JsValue, JsValue> {
        let (Some(run), Some(Some(frame)), Some(kind)) = (
            &self.run,
            self.frames.get(index),
            SIMULATION_FIGURES.get(index),
        ) else {
            return Ok(JsValue::NULL);
        };
        let Some(t) = frame.x_at(px) else {
            return Ok(JsValue::NULL);
        };
        let i = figures::nearest(run, t);
        to_js(&Hover {
            t: run.samples[i].t,
            rows: figures::values_at(*kind, run, i),
        })
    }

    /// The last run as CSV (same columns and bytes as `altfuse simulate`).
    pub fn csv(&self) -> Result<String, JsValue> {
        let run = self
            .run
            .as_ref()
            .ok_or_else(|| js_err("nothing has run yet"))?;
        Ok(crate::export::simulation_csv(run)?)
    }

    /// Kinds of the simulation figures in canvas order (for labels and file names).
    #[wasm_bindgen(js_name = figureKinds)]
    pub fn figure_kinds(&self) -> Result<JsValue, JsValue> {
        to_js(&SIMULATION_FIGURES.iter().collect::<Vec<&FigureKind>>())
    }

    /// Starts a Monte-Carlo batch of `runs` seeds of `params` (replacing any batch under way).
    #[wasm_bindgen(js_name = mcStart)]
    pub fn mc_start(&mut self, params: JsValue, runs: usize) -> Result<(), JsValue> {
        self.mc = Some(MonteCarlo::new(&params_from(params)?, runs)?);
        Ok(())
    }

    /// Runs Monte-Carlo seeds for about `budget_ms` milliseconds (at least one), then returns
    /// the summary so far; `runs == total` when finished.
    #[wasm_bindgen(js_name = mcStep)]
    pub fn mc_step(&mut self, budget_ms: f64) -> Result<JsValue, JsValue> {
        let mc = self
            .mc
            .as_mut()
            .ok_or_else(|| js_err("no Monte-Carlo batch started"))?;
        let t0 = now_ms();
        while mc.step()? {
            if now_ms() - t0 >= budget_ms {
                break;
            }
        }
        to_js(&mc.summary())
    }

    /// Draws the Monte-Carlo figures of the batch so far.
    #[wasm_bindgen(js_name = mcDraw)]
    pub fn mc_draw(&self, scale: f64) -> Result<(), JsValue> {
        let mc = self
            .mc
            .as_ref()
            .ok_or_else(|| js_err("no Monte-Carlo batch started"))?;
        let ids = &self.mc_canvases;
        draw_on(
            &ids[0],
            &figures::monte_carlo_error(mc, canvas_width(&ids[0])),
            scale,
        )?;
        draw_on(
            &ids[1],
            &figures::monte_carlo_nees(mc, canvas_width(&ids[1])),
            scale,
        )?;
        Ok(())
    }

    /// Drops the Monte-Carlo batch (cancel).
    #[wasm_bindgen(js_name = mcCancel)]
    pub fn mc_cancel(&mut self) {
        self.mc = None;
    }
}

/// The flight-log panel's data: the uploaded files, parsed once and kept here; every slider move
/// only re-runs the fusion. It touches no DOM, so the page runs it in a Web Worker
/// (`www/log_worker.js`) and the main thread only draws the figures it returns ([`LogView`]).
#[wasm_bindgen]
pub struct LogSession {
    log: Option<crate::logs::FlightLog>,
    track: Option<crate::fusion::FusedTrack>,
    params: Params,
    window: Option<(f64, f64)>,
}

/// The flight-log figures on the page: draws the figure data a [`LogSession`] returns and maps
/// pixels back to times (drag to zoom, hover).
#[wasm_bindgen]
pub struct LogView {
    canvases: Vec<String>,
    frames: Vec<Option<Frame>>,
}

#[wasm_bindgen]
impl LogView {
    /// A view drawing the three log figures (altitude, height, innovations) on these canvases.
    #[wasm_bindgen(constructor)]
    pub fn new(canvases: Vec<String>) -> Result<LogView, JsValue> {
        if canvases.len() != crate::plot::log_figures::LOG_FIGURES.len() {
            return Err(js_err("LogView needs 3 canvas ids"));
        }
        Ok(LogView {
            frames: vec![None; canvases.len()],
            canvases,
        })
    }

    /// The canvases' widths in device pixels (the columns the figures are reduced to).
    pub fn widths(&self) -> Vec<usize> {
        self.canvases.iter().map(|id| canvas_width(id)).collect()
    }

    /// Draws the packed figures `{figures, points}` of [`LogSession::fuse`],
    /// [`LogSession::figures`] or [`LogSession::set_window`] (`figures` and `points` here) at
    /// device-pixel ratio `scale`; returns the drawing time in ms.
    pub fn draw(&mut self, figures: &str, points: &[f64], scale: f64) -> Result<f64, JsValue> {
        let skeleton =
            serde_json::from_str(figures).map_err(|e| js_err(format!("log figures: {e}")))?;
        let figs = crate::plot::packed::unpack(skeleton, points)?;
        if figs.len() != self.canvases.len() {
            return Err(js_err(format!(
                "{} log figures for {} canvases",
                figs.len(),
                self.canvases.len()
            )));
        }
        let t0 = now_ms();
        for (i, fig) in figs.iter().enumerate() {
            self.frames[i] = Some(draw_on(&self.canvases[i], fig, scale)?);
        }
        Ok(now_ms() - t0)
    }

    /// The time under pixel column `px` of figure `index`, or null outside its plotting area.
    #[wasm_bindgen(js_name = timeAt)]
    pub fn time_at(&self, index: usize, px: f64) -> Option<f64> {
        self.frames.get(index)?.as_ref()?.x_at(px)
    }
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct LogReport<'a> {
    report: String,
    files: Vec<FileLine>,
    warnings: &'a [String],
    gps: usize,
    baro: usize,
    accel: usize,
    reference: usize,
    attitude: bool,
}

/// One recognised file, for the page's list.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct FileLine {
    name: String,
    format: String,
    topic: Option<String>,
    rows: usize,
    streams: Vec<String>,
    /// Every header of a generic table (for the column-mapping panel); empty otherwise.
    headers: Vec<String>,
    /// Columns used: (header, role keyword or description, unit symbol).
    columns: Vec<(String, String, String)>,
}

/// File `index` of a [`LogSession::read`] as a reader: each read is one call of `read_chunk`.
struct JsFile<'f> {
    read_chunk: &'f js_sys::Function,
    index: usize,
    offset: f64,
}

impl JsFile<'_> {
    fn chunk(&self, offset: f64, length: usize) -> Result<js_sys::Uint8Array, JsValue> {
        let value = self.read_chunk.call3(
            &JsValue::NULL,
            &JsValue::from(self.index as f64),
            &JsValue::from(offset),
            &JsValue::from(length as f64),
        )?;
        Ok(js_sys::Uint8Array::new(&value))
    }
}

impl std::io::Read for JsFile<'_> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let chunk = self
            .chunk(self.offset, out.len())
            .map_err(|e| std::io::Error::other(js_message(&e)))?;
        let n = (chunk.length() as usize).min(out.len());
        chunk.subarray(0, n as u32).copy_to(&mut out[..n]);
        self.offset += n as f64;
        Ok(n)
    }
}

/// The first line of file `index` (all of it when it has no new line; empty when it cannot be
/// read).
fn first_line(read_chunk: &js_sys::Function, index: usize) -> Vec<u8> {
    let mut file = JsFile {
        read_chunk,
        index,
        offset: 0.0,
    };
    let mut line = Vec::new();
    let mut buf = vec![0u8; 65_536];
    while let Ok(n @ 1..) = std::io::Read::read(&mut file, &mut buf) {
        match buf[..n].iter().position(|&b| b == b'\n') {
            Some(end) => {
                line.extend_from_slice(&buf[..end]);
                break;
            }
            None => line.extend_from_slice(&buf[..n]),
        }
    }
    line
}

/// The header names of a CSV's first line (BOM, quotes and spaces trimmed).
fn header_names(bytes: &[u8]) -> Vec<String> {
    let line = bytes.split(|b| *b == b'\n').next().unwrap_or_default();
    let text = String::from_utf8_lossy(line);
    text.trim_start_matches('\u{feff}')
        .trim_end_matches('\r')
        .split(',')
        .map(|h| h.trim().trim_matches('"').to_string())
        .filter(|h| !h.is_empty())
        .take(500)
        .collect()
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct FuseReport<'a> {
    summary: &'a crate::fusion::FusionSummary,
    sensors: &'a [crate::fusion::SensorSummary],
    warnings: &'a [String],
    window: (f64, f64),
    full: (f64, f64),
    fuse_ms: f64,
    /// Building the figures (reduced to the canvases' columns) and packing them.
    figures_ms: f64,
}

#[wasm_bindgen]
impl LogSession {
    /// An empty session.
    #[wasm_bindgen(constructor)]
    #[allow(clippy::new_without_default)]
    pub fn new() -> LogSession {
        LogSession {
            log: None,
            track: None,
            params: Params::default(),
            window: None,
        }
    }

    /// Reads the files `names` (`sizes` bytes long), whose bytes `read_chunk(i, offset, length)`
    /// returns as a `Uint8Array` (at most `length` bytes of file `i` from `offset`, empty at
    /// its end; in the worker, a slice of the `File` read with `FileReaderSync`: nothing is
    /// uploaded), with the column map `map` (`column=role[:unit], …`, may be empty), and returns
    /// what was recognised. Each file is parsed as it is read, a chunk at a time, so no file is
    /// ever in memory as a whole. `progress`, when given, is called with the number of files
    /// read so far, fractional within a file. On error the previously read log stays.
    pub fn read(
        &mut self,
        names: Vec<String>,
        sizes: Vec<f64>,
        read_chunk: js_sys::Function,
        map: &str,
        progress: Option<js_sys::Function>,
    ) -> Result<JsValue, JsValue> {
        let map = crate::logs::ColumnMap::parse(map)?;
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let reader = &read_chunk;
        let mut open = |i: usize| {
            let len = sizes.get(i).copied().unwrap_or(0.0);
            Ok::<_, Error>(crate::logs::LogStream {
                reader: Box::new(JsFile {
                    read_chunk: reader,
                    index: i,
                    offset: 0.0,
                }),
                len: if len.is_finite() && len > 0.0 {
                    len as u64
                } else {
                    0
                },
            })
        };
        let report = |x: f64| {
            if let Some(f) = &progress {
                let _ = f.call1(&JsValue::NULL, &JsValue::from(x));
            }
        };
        let log = crate::logs::read_logs_streaming(&refs, &mut open, &map, &report)?;
        self.track = None;
        self.window = None;
        let out = to_js(&LogReport {
            report: log.report(),
            files: log
                .files
                .iter()
                .map(|f| {
                    let generic = matches!(f.format, crate::logs::LogFormat::Generic);
                    // The header names, for the column-mapping panel of generic tables.
                    let headers = if generic {
                        names
                            .iter()
                            .position(|n| *n == f.name)
                            .map(|i| header_names(&first_line(reader, i)))
                            .unwrap_or_default()
                    } else {
                        Vec::new()
                    };
                    FileLine {
                        name: f.name.clone(),
                        format: format!("{:?}", f.format),
                        topic: f.topic.clone(),
                        rows: f.rows,
                        streams: f.streams.clone(),
                        headers,
                        columns: f
                            .columns
                            .iter()
                            .map(|c| {
                                (
                                    c.column.clone(),
                                    c.used_as.clone(),
                                    c.unit.symbol().to_string(),
                                )
                            })
                            .collect(),
                    }
                })
                .collect(),
            warnings: &log.warnings,
            gps: log.gps.len(),
            baro: log.baro.len(),
            accel: log.accel.len(),
            reference: log.reference.len(),
            attitude: log.attitude.is_some(),
        });
        self.log = Some(log);
        out
    }

    /// Fuses the read log with `params` and returns the fusion summary with the three figures
    /// reduced to `widths` pixel columns (for [`LogView::draw`]). On error the last good track
    /// stays.
    pub fn fuse(&mut self, params: JsValue, widths: Vec<usize>) -> Result<JsValue, JsValue> {
        let p = params_from(params)?;
        let log = self
            .log
            .as_ref()
            .ok_or_else(|| js_err("no flight log has been read yet"))?;
        let t0 = now_ms();
        let track = crate::fusion::fuse(log, &p)?;
        let t1 = now_ms();
        self.track = Some(track);
        self.params = p;
        let figures = figures_packed(&self.build_figures(&widths)?)?;
        let t2 = now_ms();
        let track = self.track.as_ref().ok_or_else(|| js_err("no track"))?;
        let full = crate::plot::log_figures::full_range(track);
        let report = to_js(&FuseReport {
            summary: &track.summary,
            sensors: &track.sensors,
            warnings: &track.warnings,
            window: self.window.unwrap_or(full),
            full,
            fuse_ms: t1 - t0,
            figures_ms: t2 - t1,
        })?;
        // `{…, figures: {figures, points}}`, as setWindow and figures return them.
        js_sys::Reflect::set(&report, &"figures".into(), &figures)?;
        Ok(report)
    }

    /// Shows the time window [t0, t1] (s) (`t1 <= t0`: the whole log) and returns the figures
    /// for it.
    #[wasm_bindgen(js_name = setWindow)]
    pub fn set_window(&mut self, t0: f64, t1: f64, widths: Vec<usize>) -> Result<JsValue, JsValue> {
        self.window = (t1 > t0 && t0.is_finite() && t1.is_finite()).then_some((t0, t1));
        figures_packed(&self.build_figures(&widths)?)
    }

    /// The figures of the current track and window, reduced to `widths` pixel columns (after a
    /// resize).
    pub fn figures(&self, widths: Vec<usize>) -> Result<JsValue, JsValue> {
        figures_packed(&self.build_figures(&widths)?)
    }

    fn build_figures(&self, widths: &[usize]) -> Result<Vec<Figure>, JsValue> {
        let (Some(log), Some(track)) = (&self.log, &self.track) else {
            return Err(js_err("nothing has been fused yet"));
        };
        let range = self
            .window
            .unwrap_or_else(|| crate::plot::log_figures::full_range(track));
        let gate = self.params.fusion.gate_sigma;
        Ok(crate::plot::log_figures::LOG_FIGURES
            .iter()
            .enumerate()
            .map(|(i, kind)| {
                let columns = widths.get(i).copied().unwrap_or(800).clamp(1, 20_000);
                crate::plot::log_figures::build(*kind, log, track, range, columns, gate)
            })
            .collect())
    }

    /// Tooltip data at time `t` (s): the nearest fused epoch, or null before any fusion.
    pub fn hover(&self, t: f64) -> Result<JsValue, JsValue> {
        let Some(track) = &self.track else {
            return Ok(JsValue::NULL);
        };
        if track.epochs.is_empty() || !t.is_finite() {
            return Ok(JsValue::NULL);
        }
        let i = crate::plot::log_figures::nearest(track, t);
        to_js(&Hover {
            t: track.epochs[i].t,
            rows: crate::plot::log_figures::values_at(track, i),
        })
    }

    /// The fused track as CSV (same columns as `altfuse fuse`).
    pub fn csv(&self) -> Result<String, JsValue> {
        let track = self
            .track
            .as_ref()
            .ok_or_else(|| js_err("nothing has been fused yet"))?;
        let mut buf = Vec::new();
        crate::fusion::write_fused_csv(track, &mut buf)?;
        String::from_utf8(buf).map_err(js_err)
    }

    /// Fits the noise to the read log by maximising the innovation likelihood, starting from
    /// `params`; returns `{params, fitted, logLikelihoodBefore, logLikelihoodAfter, iterations}`.
    pub fn fit(&self, params: JsValue) -> Result<JsValue, JsValue> {
        let p = params_from(params)?;
        let log = self
            .log
            .as_ref()
            .ok_or_else(|| js_err("no flight log has been read yet"))?;
        let fit = crate::fusion::fit_noise(log, &p)?;
        to_js(&fit)
    }
}
