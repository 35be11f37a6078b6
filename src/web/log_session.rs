//! The flight-log panel's data ([`LogSession`]): files read once in the worker and re-fused on
//! every slider move.

use super::canvas::now_ms;
use super::*;

/// The flight-log panel's data: the uploaded files, parsed once and kept here; every slider move
/// only re-runs the fusion. It touches no DOM, so the page runs it in a Web Worker
/// (`www/log_worker.js`) and the main thread only draws the figures it returns ([`LogView`]).
#[wasm_bindgen]
pub struct LogSession {
    log: Option<crate::logs::FlightLog>,
    pub(super) track: Option<crate::fusion::FusedTrack>,
    params: Params,
    window: Option<(f64, f64)>,
    /// The photo table of the track, when the log has camera triggers ([`super::photos`]).
    pub(super) photos: Option<std::result::Result<crate::photos::PhotoTable, String>>,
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
        // The callback's own array, not `new Uint8Array(value)`: that would copy the chunk once
        // more before `copy_to` copies it into the wasm memory.
        value
            .dyn_into::<js_sys::Uint8Array>()
            .map_err(|_| JsValue::from_str("the file reader returned no Uint8Array"))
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
    /// The worker's WebAssembly memory (bytes) at the end of each phase of the fusion
    /// ([`crate::fusion::fuse_marked`]): which one grows it (it never shrinks).
    memory_phases: Vec<(&'static str, f64)>,
}

/// The WebAssembly memory's size (bytes; 0 natively).
fn memory_bytes() -> f64 {
    #[cfg(target_arch = "wasm32")]
    {
        core::arch::wasm32::memory_size(0) as f64 * 65536.0
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        0.0
    }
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
            photos: None,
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
        // A log of several flights: the longest, as the CLI's default, with a warning naming
        // the others.
        let log = crate::logs::select_flight(log, None)?;
        self.track = None;
        self.photos = None;
        self.window = None;
        let out = to_js(&LogReport {
            report: log.report(),
            files: log
                .files
                .iter()
                .map(|f| FileLine {
                    name: f.name.clone(),
                    format: format!("{:?}", f.format),
                    topic: f.topic.clone(),
                    rows: f.rows,
                    streams: f.streams.clone(),
                    headers: f.headers.clone(),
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
        self.fuse_with(params_from(params)?, &widths)
    }

    /// Reads and fuses `seconds` of the synthetic flight ([`crate::logs::synthetic`]) as a
    /// dropped `.ulg` is read and fused: streamed in chunks, fused with the default settings,
    /// its photo table and figures (reduced to `widths` columns) built; then forgets it, and
    /// returns the milliseconds it took. The page's log worker calls it once at start-up, off
    /// the main thread: a browser compiles a WebAssembly function with its optimising compiler
    /// only after the function has run a while, and only for its next call, so the first log
    /// read used to run in the baseline compiler's code (its read about twice as long as the
    /// next one). The compiled code belongs to the module, which every worker shares.
    #[wasm_bindgen(js_name = warmUp)]
    pub fn warm_up(seconds: f64, widths: Vec<usize>) -> Result<f64, JsValue> {
        let t0 = now_ms();
        let mut bytes = Vec::new();
        crate::logs::synthetic::ulog::write(&mut bytes, seconds.clamp(1.0, 600.0))
            .map_err(js_err)?;
        let len = bytes.len() as u64;
        let mut bytes = Some(bytes);
        let mut open = |_: usize| {
            Ok::<_, Error>(crate::logs::LogStream {
                reader: Box::new(std::io::Cursor::new(bytes.take().unwrap_or_default())),
                len,
            })
        };
        let log = crate::logs::read_logs_streaming(
            &["warm-up.ulg"],
            &mut open,
            &crate::logs::ColumnMap::new(),
            &|_| {},
        )?;
        let mut session = LogSession::new();
        session.log = Some(crate::logs::select_flight(log, None)?);
        session.fuse_with(Params::default(), &widths)?;
        Ok(now_ms() - t0)
    }

    fn fuse_with(&mut self, p: Params, widths: &[usize]) -> Result<JsValue, JsValue> {
        let log = self
            .log
            .as_ref()
            .ok_or_else(|| js_err("no flight log has been read yet"))?;
        let t0 = now_ms();
        let mut memory_phases = vec![("before the fusion", memory_bytes())];
        let track = crate::fusion::fuse_marked(log, &p, &mut |name| {
            memory_phases.push((name, memory_bytes()));
        })?;
        let t1 = now_ms();
        self.photos = super::photos::table(log, &track);
        self.track = Some(track);
        self.params = p;
        let figures = figures_packed(&self.build_figures(widths)?)?;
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
            memory_phases,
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
                let mut fig =
                    crate::plot::log_figures::build(*kind, log, track, range, columns, gate);
                if let (crate::plot::log_figures::LogFigure::Altitude, Some(Ok(photos))) =
                    (kind, &self.photos)
                {
                    crate::plot::log_photos::add_photo_marks(&mut fig, photos, columns);
                }
                fig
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
        // Messages within about three pixels of a 1000-pixel plot of the window.
        let (w0, w1) = self
            .window
            .unwrap_or_else(|| crate::plot::log_figures::full_range(track));
        let tolerance = (w1 - w0).abs() / 300.0;
        let mut notes = match &self.log {
            Some(log) => crate::plot::log_events::events_at(log, t, tolerance),
            None => Vec::new(),
        };
        if let Some(Ok(photos)) = &self.photos {
            notes.extend(crate::plot::log_photos::photos_at(photos, t, tolerance));
        }
        to_js(&Hover {
            t: track.epochs[i].t,
            rows: crate::plot::log_figures::values_at(track, i),
            notes,
        })
    }

    /// The fused track as CSV (same columns as `altfuse fuse`).
    pub fn csv(&self) -> Result<String, JsValue> {
        let track = self
            .track
            .as_ref()
            .ok_or_else(|| js_err("nothing has been fused yet"))?;
        let mut buf = Vec::new();
        crate::export::write_fused_csv(track, &mut buf)?;
        String::from_utf8(buf).map_err(js_err)
    }

    /// Fits the noise to the first half of the read log by maximising the innovation
    /// likelihood, starting from `params`, and scores it on the second half
    /// ([`crate::fusion::FitResult`]): `{params, fitted, values, logLikelihoodBefore,
    /// logLikelihoodAfter, heldOut: {perMeasurementBefore, perMeasurementAfter, …}, accepted,
    /// converged, iterations, evaluations, notes}`; `params` are the starting ones when the fit
    /// is rejected.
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
