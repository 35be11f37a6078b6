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
use crate::simulation::{simulate_timed, Draws, Run};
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

pub(crate) fn js_err(msg: impl std::fmt::Display) -> JsValue {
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
    // Named by its JSON path, as the CLI names a parameter file's errors.
    let p = Params::deserialize_named(serde_wasm_bindgen::Deserializer::from(v.clone()))?;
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

/// The paper's parameters (Li & Chen 2017, §3) as a plain object.
#[wasm_bindgen(js_name = defaultParams)]
pub fn default_params() -> Result<JsValue, JsValue> {
    to_js(&Params::default())
}

/// Fills in defaults and validates a parameter object; returns the complete object or throws.
#[wasm_bindgen(js_name = normalizeParams)]
pub fn normalize_params(params: JsValue) -> Result<JsValue, JsValue> {
    to_js(&params_from(params)?)
}

/// The page's sliders, choice lists, column roles and units, and figures with their canvas ids
/// ([`crate::controls::page_spec`]): the page builds its controls and canvases from it.
#[wasm_bindgen(js_name = pageSpec)]
pub fn page_spec() -> Result<JsValue, JsValue> {
    to_js(&crate::controls::page_spec())
}

/// The values under the cursor on a plot: its time and one `(label, value, unit)` row per series.
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Hover {
    t: f64,
    rows: Vec<(String, Option<f64>, &'static str)>,
    /// Lines of text under the values (the flight mode, messages logged near `t`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    notes: Vec<String>,
}

mod canvas;
mod dashboard;
mod log_session;
mod log_view;
mod photos;

pub use dashboard::Dashboard;
pub use log_session::LogSession;
pub use log_view::LogView;
