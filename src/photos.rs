//! The **photography altitude of every photo**: each camera trigger of a log
//! ([`FlightLog::photos`]) placed on the fused, smoothed track ([`FusedTrack`]), with its 1σ,
//! beside the altitude the autopilot logged with it; written as CSV ([`write_photos_csv`]) and as
//! OpenDroneMap's image geolocation file `geo.txt` ([`write_geo_txt`]).
//!
//! ## Which triggers
//!
//! ArduPilot logs `CAM` for every photo (at the feedback pin's time where one is wired) and,
//! with a feedback pin, also `TRIG` at the trigger time: the two describe the same photos. One
//! stream is used, the first of `CAM…`, `camera_capture…`, `CAMERA_FEEDBACK` with samples, else
//! `TRIG`; the others are named in the warnings.
//!
//! ## The height at a trigger time t
//!
//! Between the two fused epochs t_k ≤ t ≤ t_{k+1} (Δ = t_{k+1} − t_k, w = (t − t_k)/Δ):
//!
//! * **mean**: `ĥ(t) = (1 − w)·ĥ_k + w·ĥ_{k+1}` from the smoothed altitudes (the filtered ones
//!   when smoothing is off);
//! * **variance**: `σ²(t) = max(P_k, P_{k+1}) + (a_max·Δ²/8)²` with P the smoothed P_hh and
//!   a_max the larger |a| of the two epochs. The first term bounds the variance of the
//!   combination `(1 − w)e_k + w e_{k+1}` of the two estimates' errors for *any* correlation
//!   between them (it is at most `((1 − w)σ_k + wσ_{k+1})² ≤ max(P_k, P_{k+1})`), so it is
//!   never below either neighbour's minimum, and a smoothed variance that bulges inside a gap
//!   (no measurement there) is not hidden by interpolating it linearly; the second is the bound
//!   `|h''|Δ²/8` on the error of linear interpolation for a path of that curvature. The
//!   process noise's own growth over a gap (the jerk PSD acting for Δ/2, ~q·Δ⁵) is below
//!   10⁻⁶ m² at the epochs' spacing (1/`fusion.accelRate`) and left out; triggers in a longer gap
//!   are refused (see below) instead.
//!
//! A trigger gets no fused height (the cells are empty, `note` says why, and `geo.txt` leaves
//! it out) when it lies **outside the fused span**, in a **gap** between epochs longer than
//! [`MAX_GAP_S`], or across a **reset** of the filter (the smoother does not smooth across one,
//! so the two neighbours belong to different estimates).
//!
//! ## The quantities
//!
//! * `h_msl`: the fused altitude, MSL, when the fusion's frame is the GPS's MSL frame (a GPS
//!   set the take-off plane); empty otherwise.
//! * `h_rel`: height above the take-off plane (the fused CSV's `h_rel`). Its σ is the
//!   altitude's: H_b is the frame's zero, not an estimate of this module.
//! * `h_agl`: height above ground, from the track's terrain filter
//!   ([`crate::fusion::terrain`]), interpolated like the altitude with the same variance bound
//!   (the larger σ² of the two epochs plus the curvature term); empty without a rangefinder,
//!   where the track has none yet (it is not made up from `h_rel`), and between two epochs
//!   that a restart of the terrain filter (a step in the ground) separates.
//! * `lat`, `lon`: as logged with the trigger (the readers keep no GPS horizontal position to
//!   interpolate from).
//! * `autopilot_*`: the altitudes the autopilot logged with the trigger, unchanged.
//!
//! ## Image names
//!
//! The image index is the logged one (ArduPilot `Img`, PX4 `seq`, MAVLink `img_idx`), or the
//! photo's number in time order from 1 where none is logged (ArduPilot 3.6 `CAM`). The name is
//! [`PhotoOptions::pattern`] with its `{}` (or `{:0N}`, zero-padded to N digits) replaced by
//! the index plus [`PhotoOptions::offset`]: `IMG_{:04}.JPG` and index 7 give `IMG_0007.JPG`.
//!
//! ```
//! use altfuse::photos::PhotoOptions;
//! let o = PhotoOptions { pattern: "DSC{:05}.JPG".into(), offset: 100, ..PhotoOptions::default() };
//! assert_eq!(o.name(7).unwrap(), "DSC00107.JPG");
//! assert!(PhotoOptions { pattern: "no-placeholder.jpg".into(), ..PhotoOptions::default() }.name(1).is_err());
//! ```

use crate::error::{Error, Result};
use crate::fusion::{AboveGround, FusedEpoch, FusedTrack};
use crate::logs::{AltFrame, FlightLog, PhotoSample, PhotoStream};
use serde::Serialize;
use std::io::Write;

/// The longest interval between two fused epochs (s) a trigger may fall in and still be given
/// an interpolated height. The epochs come at the accelerometer's bin rate (50 Hz by default);
/// a longer interval is a hole in the log.
pub const MAX_GAP_S: f64 = 1.0;

/// The columns of the photo CSV, in order.
pub const PHOTO_COLUMNS: [&str; 19] = [
    "t",
    "image",
    "image_name",
    "lat",
    "lon",
    "h_msl",
    "h_msl_sigma",
    "h_rel",
    "h_rel_sigma",
    "h_agl",
    "h_agl_sigma",
    "autopilot_alt_msl",
    "autopilot_rel_alt",
    "autopilot_gps_alt",
    "autopilot_agl",
    "stream",
    "time_from_epoch",
    "epoch_gap",
    "note",
];

/// How photos are named and what `geo.txt` says about the horizontal position.
#[derive(Debug, Clone, PartialEq)]
pub struct PhotoOptions {
    /// The image file name with `{}` or `{:0N}` where the index goes (default `IMG_{:04}.JPG`).
    pub pattern: String,
    /// Added to the index before naming (the camera's file counter may not start at the
    /// autopilot's first image).
    pub offset: i64,
    /// The horizontal 1σ accuracy (m) written to `geo.txt`. The log gives altfuse none; the
    /// default 10 m is OpenDroneMap's own `--gps-accuracy` default, what it would assume anyway.
    pub horz_accuracy: f64,
}

impl Default for PhotoOptions {
    fn default() -> Self {
        PhotoOptions {
            pattern: "IMG_{:04}.JPG".into(),
            offset: 0,
            horz_accuracy: 10.0,
        }
    }
}

impl PhotoOptions {
    /// The image name of index `index` (see the module documentation); an error when the
    /// pattern has no placeholder, a malformed one, or a name with white space (geo.txt
    /// separates its fields by white space).
    pub fn name(&self, index: i64) -> Result<String> {
        let bad = |why: &str| {
            Error::input(
                "image name pattern",
                None,
                None,
                format!("`{}`: {why}", self.pattern),
            )
        };
        let start = self
            .pattern
            .find('{')
            .ok_or_else(|| bad("has no `{}` or `{:0N}` for the image index"))?;
        let end = self.pattern[start..]
            .find('}')
            .map(|e| start + e)
            .ok_or_else(|| bad("has a `{` without its `}`"))?;
        let spec = &self.pattern[start + 1..end];
        let n = index
            .checked_add(self.offset)
            .ok_or_else(|| bad("the image index plus the offset overflows"))?;
        let num = if spec.is_empty() {
            n.to_string()
        } else {
            let width: usize = spec
                .strip_prefix(":0")
                .and_then(|w| w.parse().ok())
                .filter(|w| (1..=12).contains(w))
                .ok_or_else(|| {
                    bad("the placeholder must be `{}` or `{:0N}` with N from 1 to 12")
                })?;
            format!("{n:0width$}")
        };
        let rest = &self.pattern[end + 1..];
        if rest.contains('{') || rest.contains('}') {
            return Err(bad("has more than one placeholder"));
        }
        let name = format!("{}{num}{rest}", &self.pattern[..start]);
        if name.chars().any(char::is_whitespace) {
            return Err(bad(
                "contains white space, which geo.txt cannot hold in a name",
            ));
        }
        Ok(name)
    }
}

/// One photo: where and how high, with its 1σ, and what the autopilot logged.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct PhotoRow {
    /// Trigger time (s) from [`FlightLog::time_origin`].
    pub t: f64,
    /// The image index (logged, or the number in time order from 1).
    pub image: i64,
    /// Whether `image` was logged.
    pub image_logged: bool,
    /// The image file name ([`PhotoOptions::name`]).
    pub image_name: String,
    /// Latitude (°, WGS84) as logged with the trigger.
    pub lat: Option<f64>,
    /// Longitude (°, WGS84) as logged with the trigger.
    pub lon: Option<f64>,
    /// Fused altitude (m MSL) and its smoothed 1σ (m).
    pub h_msl: Option<f64>,
    /// 1σ of `h_msl` (m).
    pub h_msl_sigma: Option<f64>,
    /// Height above the take-off plane (m).
    pub h_rel: Option<f64>,
    /// 1σ of `h_rel` (m).
    pub h_rel_sigma: Option<f64>,
    /// Height above ground (m): empty until the track has a terrain state.
    pub h_agl: Option<f64>,
    /// 1σ of `h_agl` (m).
    pub h_agl_sigma: Option<f64>,
    /// The autopilot's altitude logged with the trigger (m MSL; ArduPilot `Alt`).
    pub autopilot_alt_msl: Option<f64>,
    /// The autopilot's height above home logged with the trigger (m; ArduPilot `RelAlt`).
    pub autopilot_rel_alt: Option<f64>,
    /// The GPS altitude logged with the trigger (m MSL; ArduPilot `GPSAlt`).
    pub autopilot_gps_alt: Option<f64>,
    /// The height above ground logged with the trigger (m; PX4 `ground_distance`).
    pub autopilot_agl: Option<f64>,
    /// The trigger stream (`CAM`, `camera_capture_0`, …).
    pub stream: String,
    /// Time (s) from the trigger to the nearest fused epoch.
    pub time_from_epoch: Option<f64>,
    /// Interval (s) between the two fused epochs around the trigger.
    pub epoch_gap: Option<f64>,
    /// Why the fused cells are empty, when they are.
    pub note: Option<String>,
}

/// Every photo of a log on its fused track.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct PhotoTable {
    /// One row per trigger, in time order.
    pub rows: Vec<PhotoRow>,
    /// Streams left out, triggers without a fused height.
    pub warnings: Vec<String>,
}

impl PhotoTable {
    /// The rows with a fused height, latitude and longitude: those `geo.txt` can hold.
    pub fn placed(&self) -> usize {
        self.rows.iter().filter(|r| geo_fields(r).is_some()).count()
    }
}

/// The trigger stream to use (see the module documentation), and the others.
fn primary(photos: &[PhotoStream]) -> (Option<&PhotoStream>, Vec<&PhotoStream>) {
    let with: Vec<&PhotoStream> = photos.iter().filter(|s| !s.samples.is_empty()).collect();
    let rank = |s: &PhotoStream| {
        let n = s.name.as_str();
        if n.starts_with("CAM") && !n.starts_with("CAMERA") {
            0
        } else if n.starts_with("camera_capture") {
            1
        } else if n.starts_with("CAMERA_FEEDBACK") {
            2
        } else {
            3
        }
    };
    let best = with
        .iter()
        .copied()
        .min_by_key(|s| (rank(s), std::cmp::Reverse(s.samples.len())));
    let others = with
        .into_iter()
        .filter(|s| best.is_none_or(|b| !std::ptr::eq(*s, b)))
        .collect();
    (best, others)
}

/// The interpolated best altitude, height above take-off and their variance at `t`, or why
/// there is none.
#[derive(Debug)]
struct AtTrigger {
    h: f64,
    h_rel: f64,
    var: f64,
    /// Height above ground and its variance, where both epochs have one.
    agl: Option<(f64, f64)>,
    from_epoch: f64,
    gap: f64,
}

fn at_trigger(
    epochs: &[FusedEpoch],
    above_ground: &[Option<AboveGround>],
    resets: &[f64],
    terrain_restarts: &[f64],
    t: f64,
) -> std::result::Result<AtTrigger, (String, Option<f64>)> {
    let (Some(first), Some(last)) = (epochs.first(), epochs.last()) else {
        return Err(("the track has no epochs".into(), None));
    };
    if t < first.t || t > last.t {
        return Err((
            format!(
                "outside the fused span {:.3}–{:.3} s: no fused height",
                first.t, last.t
            ),
            None,
        ));
    }
    // k: the last epoch at or before t.
    let k = epochs.partition_point(|e| e.t <= t).saturating_sub(1);
    let e0 = &epochs[k];
    let e1 = epochs.get(k + 1).unwrap_or(e0);
    let gap = e1.t - e0.t;
    if gap > MAX_GAP_S {
        return Err((
            format!(
                "in a {gap:.2} s gap between fused epochs (longer than {MAX_GAP_S} s): no fused height"
            ),
            Some(gap),
        ));
    }
    if resets.iter().any(|&r| r > e0.t && r <= e1.t) {
        return Err((
            "across a reset of the filter: no fused height".into(),
            Some(gap),
        ));
    }
    let w = if gap > 0.0 { (t - e0.t) / gap } else { 0.0 };
    let lin = |a: f64, b: f64| (1.0 - w) * a + w * b;
    let curvature = e0.a.abs().max(e1.a.abs()) * gap * gap / 8.0;
    // The same bound for the height above ground: the larger variance of the two epochs plus
    // the interpolation error of the height's curvature.
    // Not across a restart of the terrain filter (a step in the ground between the epochs).
    let step = terrain_restarts.iter().any(|&r| r > e0.t && r <= e1.t);
    let agl_at = |k: usize| above_ground.get(k).copied().flatten();
    let k1 = (k + 1).min(epochs.len() - 1);
    let agl = match (agl_at(k), agl_at(k1)) {
        (Some(a0), Some(a1)) if !step => Some((
            lin(a0.h, a1.h),
            a0.sigma.powi(2).max(a1.sigma.powi(2)) + curvature * curvature,
        )),
        _ => None,
    };
    Ok(AtTrigger {
        h: lin(e0.h_best, e1.h_best),
        h_rel: lin(e0.h_rel, e1.h_rel),
        var: e0.p_hh_best.max(e1.p_hh_best) + curvature * curvature,
        agl,
        from_epoch: (t - e0.t).min(e1.t - t),
        gap,
    })
}

/// Puts every photo of `log` on `track` (the fusion of that log), named with `opts`.
///
/// Errors: a malformed name pattern, a non-finite or negative interpolated variance (a bug
/// upstream, never written out).
pub fn photo_table(log: &FlightLog, track: &FusedTrack, opts: &PhotoOptions) -> Result<PhotoTable> {
    let mut warnings = Vec::new();
    let (stream, others) = primary(&log.photos);
    let Some(stream) = stream else {
        return Ok(PhotoTable {
            rows: Vec::new(),
            warnings: vec![
                "the log has no camera triggers (CAM, TRIG, camera_capture, CAMERA_FEEDBACK)"
                    .into(),
            ],
        });
    };
    for o in others {
        warnings.push(format!(
            "photos: {} trigger(s) of {} left out: the table is from {} ({} triggers)",
            o.samples.len(),
            o.name,
            stream.name,
            stream.samples.len()
        ));
    }
    let msl = track.summary.takeoff.is_some_and(|p| p.gps_samples > 0)
        && log.gps.first().is_some_and(|g| g.meta == AltFrame::Msl);
    let resets: Vec<f64> = track
        .innovations
        .iter()
        .filter(|i| i.reset)
        .map(|i| i.t)
        .collect();
    let terrain_restarts: &[f64] = track
        .summary
        .rangefinder
        .as_ref()
        .map_or(&[], |r| r.restarts.as_slice());
    let mut rows = Vec::with_capacity(stream.samples.len());
    let mut unplaced = 0usize;
    for (n, s) in stream.samples.iter().enumerate() {
        let PhotoSample {
            t,
            image,
            lat,
            lon,
            alt_msl,
            rel_alt,
            gps_alt,
            agl,
        } = *s;
        let (index, logged) = match image {
            Some(i) => (i64::from(i), true),
            None => (n as i64 + 1, false),
        };
        let mut row = PhotoRow {
            t,
            image: index,
            image_logged: logged,
            image_name: opts.name(index)?,
            lat,
            lon,
            h_msl: None,
            h_msl_sigma: None,
            h_rel: None,
            h_rel_sigma: None,
            h_agl: None,
            h_agl_sigma: None,
            autopilot_alt_msl: alt_msl,
            autopilot_rel_alt: rel_alt,
            autopilot_gps_alt: gps_alt,
            autopilot_agl: agl,
            stream: stream.name.clone(),
            time_from_epoch: None,
            epoch_gap: None,
            note: None,
        };
        match at_trigger(
            &track.epochs,
            &track.above_ground,
            &resets,
            terrain_restarts,
            t,
        ) {
            Ok(a) => {
                if !(a.var.is_finite() && a.var >= 0.0 && a.h.is_finite() && a.h_rel.is_finite()) {
                    return Err(Error::NonFinite(format!(
                        "the height of photo {} ({} at {t:.3} s)",
                        row.image_name, stream.name
                    )));
                }
                let sigma = a.var.sqrt();
                if msl {
                    row.h_msl = Some(a.h);
                    row.h_msl_sigma = Some(sigma);
                }
                row.h_rel = Some(a.h_rel);
                row.h_rel_sigma = Some(sigma);
                if let Some((h, var)) = a.agl {
                    if !(h.is_finite() && var.is_finite() && var >= 0.0) {
                        return Err(Error::NonFinite(format!(
                            "the height above ground of photo {} ({} at {t:.3} s)",
                            row.image_name, stream.name
                        )));
                    }
                    row.h_agl = Some(h);
                    row.h_agl_sigma = Some(var.sqrt());
                }
                row.time_from_epoch = Some(a.from_epoch);
                row.epoch_gap = Some(a.gap);
            }
            Err((why, gap)) => {
                unplaced += 1;
                row.epoch_gap = gap;
                row.note = Some(why);
            }
        }
        rows.push(row);
    }
    if unplaced > 0 {
        warnings.push(format!(
            "photos: {unplaced} of {} trigger(s) of {} have no fused height (see the `note` column)",
            rows.len(),
            stream.name
        ));
    }
    if !msl {
        warnings.push(
            "photos: the fusion's frame is not MSL (no GPS altitude set the take-off plane): h_msl is empty"
                .into(),
        );
    }
    Ok(PhotoTable { rows, warnings })
}

fn io_err(e: impl std::fmt::Display) -> Error {
    Error::input("output", None, None, format!("could not write: {e}"))
}

/// Writes `table` as CSV with [`PHOTO_COLUMNS`]: numbers in Rust's shortest round-trip form,
/// an empty cell where a value is absent. A non-finite number stops the writing with an
/// [`Error::NonFinite`] naming its column and row.
pub fn write_photos_csv<W: Write>(table: &PhotoTable, out: W) -> Result<()> {
    let mut w = csv::Writer::from_writer(out);
    w.write_record(PHOTO_COLUMNS).map_err(io_err)?;
    for (r, p) in table.rows.iter().enumerate() {
        let nums = [
            Some(p.t),
            p.lat,
            p.lon,
            p.h_msl,
            p.h_msl_sigma,
            p.h_rel,
            p.h_rel_sigma,
            p.h_agl,
            p.h_agl_sigma,
            p.autopilot_alt_msl,
            p.autopilot_rel_alt,
            p.autopilot_gps_alt,
            p.autopilot_agl,
            p.time_from_epoch,
            p.epoch_gap,
        ];
        if nums.iter().any(|v| v.is_some_and(|v| !v.is_finite())) {
            return Err(Error::NonFinite(format!(
                "a number of data row {} of the photo CSV",
                r + 1
            )));
        }
        let f = |v: Option<f64>| v.map_or_else(String::new, |v| v.to_string());
        let record = [
            f(Some(p.t)),
            p.image.to_string(),
            p.image_name.clone(),
            f(p.lat),
            f(p.lon),
            f(p.h_msl),
            f(p.h_msl_sigma),
            f(p.h_rel),
            f(p.h_rel_sigma),
            f(p.h_agl),
            f(p.h_agl_sigma),
            f(p.autopilot_alt_msl),
            f(p.autopilot_rel_alt),
            f(p.autopilot_gps_alt),
            f(p.autopilot_agl),
            p.stream.clone(),
            f(p.time_from_epoch),
            f(p.epoch_gap),
            p.note.clone().unwrap_or_default(),
        ];
        w.write_record(&record).map_err(io_err)?;
    }
    w.flush().map_err(io_err)?;
    Ok(())
}

/// The photo CSV as a string.
pub fn photos_csv(table: &PhotoTable) -> Result<String> {
    let mut buf = Vec::new();
    write_photos_csv(table, &mut buf)?;
    String::from_utf8(buf).map_err(io_err)
}

/// lon, lat, z, vertical 1σ of a row geo.txt can hold.
fn geo_fields(r: &PhotoRow) -> Option<(f64, f64, f64, f64)> {
    Some((r.lon?, r.lat?, r.h_msl?, r.h_msl_sigma?))
}

/// Writes OpenDroneMap's image geolocation file: the projection `EPSG:4326` on the first line,
/// then per photo `image_name lon lat h_msl 0 0 0 horz_accuracy vert_accuracy` (ODM reads
/// `image_name geo_x geo_y [geo_z] [omega phi kappa] [horz vert]`, the angles in degrees and
/// "0 if they are not available", used only for radiometric calibration; the accuracies in m).
/// The vertical accuracy is the fused `h_msl_sigma`; the horizontal one
/// [`PhotoOptions::horz_accuracy`]. A photo without a fused MSL height, latitude or longitude
/// is left out; returns how many were left out. An error when no photo can be written (a file
/// with no entries would silently mean "use the EXIF positions") or `horz_accuracy` is not a
/// positive number.
pub fn write_geo_txt<W: Write>(
    table: &PhotoTable,
    opts: &PhotoOptions,
    mut out: W,
) -> Result<usize> {
    if !(opts.horz_accuracy.is_finite() && opts.horz_accuracy > 0.0) {
        return Err(Error::InvalidParameter {
            name: "horz-accuracy".into(),
            value: opts.horz_accuracy.to_string(),
            reason: "must be a positive number of metres".into(),
        });
    }
    if table.placed() == 0 {
        return Err(Error::input(
            "geo.txt",
            None,
            None,
            format!(
                "none of the {} photo(s) has a fused MSL height with a latitude and longitude",
                table.rows.len()
            ),
        ));
    }
    let mut text = String::from("EPSG:4326\n");
    let mut left_out = 0;
    for r in &table.rows {
        let Some((lon, lat, z, vert)) = geo_fields(r) else {
            left_out += 1;
            continue;
        };
        text.push_str(&format!(
            "{} {lon} {lat} {z} 0 0 0 {} {vert}\n",
            r.image_name, opts.horz_accuracy
        ));
    }
    out.write_all(text.as_bytes()).map_err(io_err)?;
    Ok(left_out)
}

/// The geo.txt as a string (see [`write_geo_txt`]).
pub fn geo_txt(table: &PhotoTable, opts: &PhotoOptions) -> Result<String> {
    let mut buf = Vec::new();
    write_geo_txt(table, opts, &mut buf)?;
    String::from_utf8(buf).map_err(io_err)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn epoch(t: f64, h: f64, p: f64, a: f64) -> FusedEpoch {
        FusedEpoch {
            t,
            h,
            v: 0.0,
            a,
            b: 0.0,
            p_hh: p,
            h_best: h,
            p_hh_best: p,
            h_rel: h - 100.0,
        }
    }

    #[test]
    fn interpolation_is_linear_and_variance_the_larger_neighbour() {
        let e = [epoch(0.0, 100.0, 4.0, 0.0), epoch(0.5, 101.0, 1.0, 0.0)];
        let a = at_trigger(&e, &[], &[], &[], 0.125).unwrap();
        assert!((a.h - 100.25).abs() < 1e-12);
        assert!((a.h_rel - 0.25).abs() < 1e-12);
        assert_eq!(a.var, 4.0);
        assert!((a.from_epoch - 0.125).abs() < 1e-12);
        // Curvature: |a| = 2 m/s², Δ = 0.5 s → 2·0.25/8 = 0.0625 m.
        let e = [epoch(0.0, 100.0, 1.0, 2.0), epoch(0.5, 101.0, 1.0, -1.0)];
        let a = at_trigger(&e, &[], &[], &[], 0.25).unwrap();
        assert!((a.var - (1.0 + 0.0625 * 0.0625)).abs() < 1e-12);
    }

    #[test]
    fn refuses_outside_span_gaps_and_resets() {
        let e = [
            epoch(0.0, 100.0, 1.0, 0.0),
            epoch(0.5, 100.0, 1.0, 0.0),
            epoch(3.0, 100.0, 1.0, 0.0),
        ];
        assert!(at_trigger(&e, &[], &[], &[], -0.1)
            .unwrap_err()
            .0
            .contains("outside"));
        assert!(at_trigger(&e, &[], &[], &[], 3.1)
            .unwrap_err()
            .0
            .contains("outside"));
        assert!(at_trigger(&e, &[], &[], &[], 1.0)
            .unwrap_err()
            .0
            .contains("gap"));
        assert!(at_trigger(&e, &[], &[0.4], &[], 0.2)
            .unwrap_err()
            .0
            .contains("reset"));
        // The ends of the span are inside it.
        assert!(at_trigger(&e, &[], &[], &[], 0.0).is_ok());
        assert!(at_trigger(&e, &[], &[], &[], 3.0).is_ok());
    }

    #[test]
    fn names_follow_the_pattern() {
        let o = PhotoOptions::default();
        assert_eq!(o.name(7).unwrap(), "IMG_0007.JPG");
        let o = PhotoOptions {
            pattern: "DJI_{}.jpg".into(),
            offset: -1,
            ..PhotoOptions::default()
        };
        assert_eq!(o.name(12).unwrap(), "DJI_11.jpg");
        for bad in ["x{", "x{:5}", "a{}{}", "a b{}", "x{:013}"] {
            let o = PhotoOptions {
                pattern: bad.into(),
                ..PhotoOptions::default()
            };
            assert!(o.name(1).is_err(), "{bad}");
        }
    }
}
