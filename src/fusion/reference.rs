//! The autopilot's own altitude estimate, resampled onto the fused epochs and put in the fused
//! frame, for the `h_ref` column and the comparison plots.

use super::{FusedEpoch, TakeoffPlane};
use crate::logs::{AltFrame, FlightLog};
use crate::params::Params;
use crate::stats::robust_mean;

/// Floor of the robust spread of the reference's offset (m; see [`crate::stats`]).
const REFERENCE_OFFSET_FLOOR_M: f64 = 2.0;

/// The reference stream to compare with (MSL preferred when the GPS is MSL), resampled onto
/// the times of `epochs` and put in the fused frame, into their `h_ref` (the fused altitude
/// there is the smoothed one, else the filtered one). Returns its description; `None`, and
/// every `h_ref` `None`, without a reference.
pub(super) fn reference_on(
    log: &FlightLog,
    params: &Params,
    epochs: &mut [FusedEpoch],
    takeoff: Option<&TakeoffPlane>,
) -> Option<String> {
    let how = resample(log, params, epochs, takeoff);
    if how.is_none() {
        for e in epochs.iter_mut() {
            e.h_ref = None;
        }
    }
    how
}

/// [`reference_on`], which leaves the `h_ref` as they are when it returns `None`.
fn resample(
    log: &FlightLog,
    params: &Params,
    epochs: &mut [FusedEpoch],
    takeoff: Option<&TakeoffPlane>,
) -> Option<String> {
    let gps_msl = log.gps.first().is_some_and(|g| g.meta == AltFrame::Msl);
    // A height above ground (frame `Ground`, PX4 `dist_bottom`) is no altitude reference.
    let altitude = || {
        log.reference
            .iter()
            .filter(|r| r.meta.frame != AltFrame::Ground)
    };
    let r = altitude()
        .find(|r| gps_msl && r.meta.frame == AltFrame::Msl && !r.samples.is_empty())
        .or_else(|| altitude().find(|r| !r.samples.is_empty()))?;
    let max_gap = params.fusion.reference_max_gap;
    let s = &r.samples;
    let mut j = 0usize;
    for e in epochs.iter_mut() {
        let t = e.t;
        while j + 1 < s.len() && s[j + 1].t <= t {
            j += 1;
        }
        let a = s[j];
        e.h_ref = if t == a.t {
            Some(a.alt)
        } else {
            s.get(j + 1)
                .filter(|b| !(t < a.t || b.t - a.t > max_gap))
                .map(|b| a.alt + (t - a.t) / (b.t - a.t) * (b.alt - a.alt))
        };
    }
    let same_frame = gps_msl && r.meta.frame == AltFrame::Msl;
    let how = if same_frame {
        "MSL, as logged".to_owned()
    } else {
        // Shift so that the reference equals H_b over the take-off window, or, when it has no
        // sample there, the fused altitude on average over the overlap.
        // Not for a log that starts in the air: its window is no take-off.
        let window = takeoff
            .filter(|tk| tk.on_ground)
            .map(|tk| (tk.t_start, tk.t_end, tk.plane.altitude));
        // Robust means: one corrupt reference value does not shift the whole stream.
        let robust = |v: Vec<f64>| robust_mean(&v, REFERENCE_OFFSET_FLOOR_M).map(|r| r.mean);
        let in_window = window.and_then(|(a, b, hb)| {
            robust(
                epochs
                    .iter()
                    .filter(|e| e.t >= a && e.t <= b)
                    .filter_map(|e| e.h_ref)
                    .collect(),
            )
            .map(|m| (hb - m, "shifted to equal H_b over the take-off window"))
        });
        let (offset, how) = match in_window {
            Some(o) => o,
            None => (
                robust(
                    epochs
                        .iter()
                        .filter_map(|e| e.h_ref.map(|v| e.h_smooth.unwrap_or(e.h) - v))
                        .collect(),
                )?,
                "shifted to the fused altitude's mean over the overlap (no sample at take-off)",
            ),
        };
        for v in epochs.iter_mut().filter_map(|e| e.h_ref.as_mut()) {
            *v += offset;
        }
        format!(
            "{:?} ({}), {how} ({offset:+.2} m)",
            r.meta.frame, r.meta.name
        )
    };
    Some(format!("{}: {how}", r.name))
}
