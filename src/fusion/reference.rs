//! The autopilot's own altitude estimate, resampled onto the fused epochs and put in the fused
//! frame, for the `h_ref` column and the comparison plots.

use super::{FusedEpoch, TakeoffPlane};
use crate::logs::{AltFrame, FlightLog};
use crate::params::Params;
use crate::stats::robust_mean;

/// Floor of the robust spread of the reference's offset (m; see [`crate::stats`]).
const REFERENCE_OFFSET_FLOOR_M: f64 = 2.0;

/// The reference stream to compare with (MSL preferred when the GPS is MSL), resampled onto
/// the times of `epochs` and put in the fused frame (the fused altitude there is `h_best`):
/// one value per epoch, and its description; the column empty and `None` without a reference.
pub(super) fn reference_on(
    log: &FlightLog,
    params: &Params,
    epochs: &[FusedEpoch],
    takeoff: Option<&TakeoffPlane>,
) -> (Vec<Option<f64>>, Option<String>) {
    let gps_msl = log.gps.first().is_some_and(|g| g.meta == AltFrame::Msl);
    // A height above ground (frame `Ground`, PX4 `dist_bottom`) is no altitude reference.
    let altitude = || {
        log.reference
            .iter()
            .filter(|r| r.meta.frame != AltFrame::Ground)
    };
    let r = altitude()
        .find(|r| gps_msl && r.meta.frame == AltFrame::Msl && !r.samples.is_empty())
        .or_else(|| altitude().find(|r| !r.samples.is_empty()));
    let Some(r) = r else {
        return (Vec::new(), None);
    };
    let max_gap = params.fusion.reference_max_gap;
    let s = &r.samples;
    let mut j = 0usize;
    let mut h_ref: Vec<Option<f64>> = epochs
        .iter()
        .map(|e| {
            let t = e.t;
            while j + 1 < s.len() && s[j + 1].t <= t {
                j += 1;
            }
            let a = s[j];
            if t == a.t {
                Some(a.alt)
            } else {
                s.get(j + 1)
                    .filter(|b| !(t < a.t || b.t - a.t > max_gap))
                    .map(|b| a.alt + (t - a.t) / (b.t - a.t) * (b.alt - a.alt))
            }
        })
        .collect();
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
                    .zip(&h_ref)
                    .filter(|(e, _)| e.t >= a && e.t <= b)
                    .filter_map(|(_, r)| *r)
                    .collect(),
            )
            .map(|m| (hb - m, "shifted to equal H_b over the take-off window"))
        });
        let overlap = || {
            robust(
                epochs
                    .iter()
                    .zip(&h_ref)
                    .filter_map(|(e, r)| r.map(|v| e.h_best - v))
                    .collect(),
            )
            .map(|o| {
                (
                    o,
                    "shifted to the fused altitude's mean over the overlap (no sample at take-off)",
                )
            })
        };
        let Some((offset, how)) = in_window.or_else(overlap) else {
            return (Vec::new(), None);
        };
        for v in h_ref.iter_mut().flatten() {
            *v += offset;
        }
        format!(
            "{:?} ({}), {how} ({offset:+.2} m)",
            r.meta.frame, r.meta.name
        )
    };
    (h_ref, Some(format!("{}: {how}", r.name)))
}
