//! The flight-log panel's figures: raw GPS and baro altitudes with the fused track (filter ±2σ,
//! smoother) and the autopilot's own estimate; height above take-off; and every height
//! measurement's normalised innovation y/√s against the gate.

use super::figures::palette;
use super::{auto_range, decimate, Band, Columns, Figure, Line, Rgb};
use crate::fusion::FusedTrack;
use crate::logs::FlightLog;
use crate::model::SensorKind;
use serde::{Deserialize, Serialize};

/// Which log figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum LogFigure {
    /// Raw GPS and baro altitudes, the fused altitude (filter ±2σ, smoother), the autopilot's.
    Altitude,
    /// Height above the take-off plane: fused and the autopilot's.
    Height,
    /// Normalised innovations of the height sensors against the gate.
    Innovations,
}

/// The log panel's figures, in page order.
pub const LOG_FIGURES: [LogFigure; 3] = [
    LogFigure::Altitude,
    LogFigure::Height,
    LogFigure::Innovations,
];

const SENSOR_COLORS: [Rgb; 6] = [
    palette::GPS1,
    palette::GPS2,
    palette::BARO,
    (140, 86, 75),
    (227, 119, 194),
    (188, 189, 34),
];

/// `name`, prefixed with `kind` unless it already says what it is (`GPS2`, `BARO`, `sensor_baro_0`).
fn labelled(kind: &str, name: &str) -> String {
    if name.to_lowercase().contains(&kind.to_lowercase()) {
        name.to_string()
    } else {
        format!("{kind} {name}")
    }
}

/// The whole time span of the fused track.
pub fn full_range(track: &FusedTrack) -> (f64, f64) {
    match (track.epochs.first(), track.epochs.last()) {
        (Some(a), Some(b)) if b.t > a.t => (a.t, b.t),
        (Some(a), _) => (a.t, a.t + 1.0),
        _ => (0.0, 1.0),
    }
}

/// Every figure of [`LOG_FIGURES`] over the whole track ([`full_range`]), each `columns` pixels
/// wide: the page's first drawing of a fused log.
pub fn build_all(
    log: &FlightLog,
    track: &FusedTrack,
    columns: usize,
    gate: Option<f64>,
) -> Vec<Figure> {
    let range = full_range(track);
    LOG_FIGURES
        .iter()
        .map(|&kind| build(kind, log, track, range, columns, gate))
        .collect()
}

/// Builds figure `kind` over the time window `x_range` for a plot `columns` pixels wide.
/// `gate` is the innovation gate in standard deviations (drawn on the innovation figure).
pub fn build(
    kind: LogFigure,
    log: &FlightLog,
    track: &FusedTrack,
    x_range: (f64, f64),
    columns: usize,
    gate: Option<f64>,
) -> Figure {
    let e = &track.epochs;
    let smoothed = |v: f64| track.smoothed.then_some(v);
    let n = e.len();
    // One split of the fused epochs into pixel columns, shared by the figure's fused series.
    let cols = Columns::new(n, |i: usize| e[i].t, x_range, columns);
    let mut fig = Figure::over_time(x_range, "m");
    let plane = track.summary.takeoff.as_ref();
    match kind {
        LogFigure::Altitude => {
            fig.title =
                "Altitude: raw sensors, fused (filter ±2σ, smoother) and the autopilot's".into();
            fig.y_label = "altitude (m, GPS frame)".into();
            for (i, g) in log.gps.iter().enumerate() {
                let s = &g.samples;
                let segs = decimate(
                    s.len(),
                    |k| s[k].t,
                    |k| s[k].fix_ok.then_some(s[k].alt),
                    x_range,
                    columns,
                );
                fig.lines.push(Line::new(
                    labelled("GPS", &g.name),
                    SENSOR_COLORS[i % 6],
                    1.0,
                    0.6,
                    segs,
                ));
            }
            for (i, b) in log.baro.iter().enumerate() {
                let s = &b.samples;
                // The same conversion the fusion used, so the plot shows what was fused.
                let alt = |k: usize| plane?.baro_altitude(&s[k]);
                let segs = decimate(s.len(), |k| s[k].t, alt, x_range, columns);
                fig.lines.push(Line::new(
                    labelled("baro", &b.name),
                    SENSOR_COLORS[(log.gps.len() + i) % 6],
                    1.0,
                    0.5,
                    segs,
                ));
            }
            let two_sigma = |i: usize| 2.0 * e[i].p_hh.sqrt();
            let points = cols.band(|i| Some((e[i].h - two_sigma(i), e[i].h + two_sigma(i))));
            fig.bands.push(Band {
                label: "filter ±2σ".into(),
                color: palette::ESTIMATE,
                points,
            });
            // The fused series in one pass over the epochs.
            let [filter, smoother, reference] =
                cols.lines(|i| [Some(e[i].h), smoothed(e[i].h_best), track.h_ref_at(i)]);
            fig.push_lines(
                [
                    ("filter", palette::ESTIMATE, 2.0, 1.0),
                    ("smoother", palette::SMOOTHED, 2.0, 1.0),
                ],
                [filter, smoother],
            );
            if track.h_ref.iter().any(Option::is_some) {
                fig.lines.push(Line::new(
                    "autopilot's estimate",
                    palette::TRUTH,
                    1.5,
                    0.9,
                    reference,
                ));
            }
        }
        LogFigure::Height => {
            fig.title = "Height above take-off".into();
            fig.y_label = "height (m)".into();
            fig.lines.push(Line::new(
                "fused",
                palette::SMOOTHED,
                2.0,
                1.0,
                cols.line(|i| Some(e[i].h_rel)),
            ));
            if track.above_ground.iter().any(Option::is_some) {
                // The terrain filter's height above ground (rangefinder), where it has one.
                fig.lines.push(Line::new(
                    "above ground (rangefinder)",
                    palette::GPS2,
                    1.5,
                    0.9,
                    cols.line(|i| track.above_ground_at(i).map(|a| a.h)),
                ));
            }
            if let Some(tp) = plane {
                let hb = tp.h_zero;
                if track.h_ref.iter().any(Option::is_some) {
                    fig.lines.push(Line::new(
                        "autopilot's estimate",
                        palette::TRUTH,
                        1.5,
                        0.9,
                        cols.line(|i| track.h_ref_at(i).map(|r| r - hb)),
                    ));
                }
            }
            fig.rules.push((0.0, palette::BOUND, "take-off".into()));
        }
        LogFigure::Innovations => {
            fig.title = "Height innovations y/√s against the gate".into();
            fig.y_label = "standard deviations".into();
            let inn = &track.innovations;
            for (si, sensor) in track.sensors.iter().enumerate() {
                if !matches!(
                    sensor.kind,
                    SensorKind::Gps | SensorKind::Baro | SensorKind::Range
                ) {
                    continue;
                }
                let idx: Vec<usize> = (0..inn.len()).filter(|&k| inn[k].sensor == si).collect();
                let segs = decimate(
                    idx.len(),
                    |k| inn[idx[k]].t,
                    |k| Some(inn[idx[k]].y / inn[idx[k]].s.sqrt()),
                    x_range,
                    columns,
                );
                fig.lines.push(Line::new(
                    sensor.name.clone(),
                    SENSOR_COLORS[si % 6],
                    1.0,
                    0.8,
                    segs,
                ));
            }
            if let Some(g) = gate {
                fig.rules.push((g, palette::BARO, format!("gate ±{g}σ")));
                fig.rules.push((-g, palette::BARO, String::new()));
            }
        }
    }
    if kind != LogFigure::Innovations {
        super::log_events::add_events(&mut fig, log, columns);
    }
    fig.y_range = auto_range(&fig, f64::NEG_INFINITY);
    if kind == LogFigure::Innovations {
        // Keep the gate in view but do not let one huge outlier flatten everything else.
        let g = gate.unwrap_or(5.0);
        fig.y_range = (fig.y_range.0.max(-4.0 * g), fig.y_range.1.min(4.0 * g));
    }
    fig
}

/// The index of the epoch nearest to time `t`.
pub fn nearest(track: &FusedTrack, t: f64) -> usize {
    super::nearest_index(track.epochs.len(), |i| track.epochs[i].t, t)
}

/// Tooltip rows (label, value, unit) at epoch `i`.
pub fn values_at(track: &FusedTrack, i: usize) -> Vec<(String, Option<f64>, &'static str)> {
    let Some(e) = track.epochs.get(i) else {
        return vec![];
    };
    vec![
        ("filter".into(), Some(e.h), "m"),
        ("2σ".into(), Some(2.0 * e.p_hh.sqrt()), "m"),
        ("smoother".into(), track.smoothed.then_some(e.h_best), "m"),
        ("autopilot".into(), track.h_ref_at(i), "m"),
        ("above take-off".into(), Some(e.h_rel), "m"),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logs::{read_logs, ColumnMap, InputFile};
    use crate::params::Params;

    #[test]
    fn log_figures_draw_on_a_real_log() {
        let dir = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/data/ap_copter346_pixhawk1_log0039"
        );
        let entries = std::fs::read_dir(dir).unwrap_or_else(|e| {
            panic!("fixture {dir} is missing: tests/data is part of the repository ({e})")
        });
        let files: Vec<(String, Vec<u8>)> = entries
            .flatten()
            .filter(|e| e.path().extension().is_some_and(|x| x == "csv"))
            .map(|e| {
                (
                    e.file_name().to_string_lossy().into_owned(),
                    std::fs::read(e.path()).unwrap(),
                )
            })
            .collect();
        let inputs: Vec<InputFile> = files
            .iter()
            .map(|(n, b)| InputFile { name: n, bytes: b })
            .collect();
        let log = read_logs(&inputs, &ColumnMap::default()).unwrap();
        let track = crate::fusion::fuse(&log, &Params::default()).unwrap();
        let range = full_range(&track);
        for kind in LOG_FIGURES {
            let fig = build(kind, &log, &track, range, 800, Some(5.0));
            assert!(
                fig.lines.iter().any(|l| !l.segments.is_empty()),
                "{kind:?} has no data"
            );
            let points: usize = fig
                .lines
                .iter()
                .map(|l| l.segments.iter().map(Vec::len).sum::<usize>())
                .sum();
            assert!(points <= fig.lines.len() * 4 * 800);
            let svg = super::super::to_svg(&fig, 800, 300).unwrap();
            assert!(svg.len() > 1000);
        }
        // A zoomed window keeps only its own points.
        let mid = (range.0 + range.1) / 2.0;
        let fig = build(
            LogFigure::Altitude,
            &log,
            &track,
            (mid, mid + 5.0),
            800,
            None,
        );
        assert!(fig
            .lines
            .iter()
            .flat_map(|l| l.segments.iter().flatten())
            .all(|p| p.0 >= mid && p.0 <= mid + 5.0));
        let i = nearest(&track, mid);
        assert!((track.epochs[i].t - mid).abs() < 1.0);
        assert_eq!(values_at(&track, i)[0].1, Some(track.epochs[i].h));
    }
}
