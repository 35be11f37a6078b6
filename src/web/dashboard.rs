//! The simulation panel ([`Dashboard`]): the paper's experiment re-run and redrawn on every
//! slider move, and the Monte Carlo runs.

use super::canvas::{canvas_width, draw_on, now_ms};
use super::*;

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
            notes: Vec::new(),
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
}
