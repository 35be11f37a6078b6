//! The photo table of the fused log for the page ([`LogSession::photos`]): the rows of
//! [`crate::photos::photo_table`] and the photo CSV and OpenDroneMap `geo.txt` as the CLI's
//! `altfuse photos` writes them (the same functions, default naming), so the page's downloads
//! are the CLI's bytes and the page formats no number of its own files.

use super::log_session::LogSession;
use super::*;
use crate::photos::{PhotoOptions, PhotoRow, PhotoTable};

/// The photo table of `log` on `track`, when the log has camera triggers (`None` otherwise);
/// an error (a bug upstream: a non-finite height) as its message, for the page to show.
pub(super) fn table(
    log: &crate::logs::FlightLog,
    track: &crate::fusion::FusedTrack,
) -> Option<std::result::Result<PhotoTable, String>> {
    if log.photos.iter().all(|s| s.samples.is_empty()) {
        return None;
    }
    Some(
        crate::photos::photo_table(log, track, &PhotoOptions::default()).map_err(|e| e.to_string()),
    )
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct PhotosReport<'a> {
    rows: &'a [PhotoRow],
    warnings: &'a [String],
    /// Photos without a fused height (their `note` says why).
    flagged: usize,
    /// Photos `geo.txt` holds (a fused MSL height, a latitude and a longitude).
    placed: usize,
    /// The photo CSV (`altfuse photos --out`).
    csv: String,
    /// OpenDroneMap's `geo.txt` (`altfuse photos --geo`), or why there is none.
    geo: Option<String>,
    geo_error: Option<String>,
}

#[wasm_bindgen]
impl LogSession {
    /// The photos of the last fusion: `{rows, warnings, flagged, placed, csv, geo, geoError}`
    /// (rows as [`PhotoRow`], camelCase), or null when the log has no camera triggers. Throws
    /// before any fusion, or when the table could not be made.
    pub fn photos(&self) -> Result<JsValue, JsValue> {
        if self.track.is_none() {
            return Err(js_err("nothing has been fused yet"));
        }
        let table = match &self.photos {
            None => return Ok(JsValue::NULL),
            Some(Err(e)) => return Err(js_err(format!("photos: {e}"))),
            Some(Ok(t)) => t,
        };
        let csv = crate::photos::photos_csv(table)?;
        let (geo, geo_error) = match crate::photos::geo_txt(table, &PhotoOptions::default()) {
            Ok(g) => (Some(g), None),
            Err(e) => (None, Some(e.to_string())),
        };
        to_js(&PhotosReport {
            rows: &table.rows,
            warnings: &table.warnings,
            flagged: table.rows.iter().filter(|r| r.note.is_some()).count(),
            placed: table.placed(),
            csv,
            geo,
            geo_error,
        })
    }
}
