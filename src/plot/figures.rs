//! The dashboard's figures, built from a simulated run: the paper's Fig. 3 (error variance),
//! Fig. 4 (true and estimated altitude), Fig. 5 (estimation error with its ±2σ band) and Fig. 6
//! (measured altitude before and after filtering), plus the baro bias and the Monte-Carlo plots.

use super::{auto_range, decimate, decimate_band, log10_line, Band, Columns, Figure, Line, Rgb};
use crate::montecarlo::MonteCarlo;
use crate::simulation::Run;
use serde::{Deserialize, Serialize};

/// Colours shared by every figure, so a sensor looks the same everywhere.
pub mod palette {
    use super::Rgb;
    /// The truth.
    pub const TRUTH: Rgb = (20, 20, 20);
    /// The filter's estimate.
    pub const ESTIMATE: Rgb = (31, 119, 180);
    /// The smoother's estimate.
    pub const SMOOTHED: Rgb = (148, 103, 189);
    /// GPS receiver 1.
    pub const GPS1: Rgb = (255, 127, 14);
    /// GPS receiver 2.
    pub const GPS2: Rgb = (44, 160, 44);
    /// Barometer.
    pub const BARO: Rgb = (214, 39, 40);
    /// Bounds and reference lines.
    pub const BOUND: Rgb = (120, 120, 120);
}

/// Which figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum FigureKind {
    /// Fig. 3: the filter's altitude error variance P_hh over time (log scale).
    Variance,
    /// Fig. 4: true and estimated altitude.
    Altitude,
    /// Fig. 5: estimation error with the filter's ±2σ band.
    Error,
    /// Fig. 6: measured altitudes (both GPS, baro) before and after filtering.
    Measurements,
    /// The baro bias estimate (±2σ) against the true bias.
    Bias,
}

/// The simulation panel's figures, in page order.
pub const SIMULATION_FIGURES: [FigureKind; 5] = [
    FigureKind::Variance,
    FigureKind::Altitude,
    FigureKind::Error,
    FigureKind::Measurements,
    FigureKind::Bias,
];

/// Builds figure `kind` of `run` for a plot `columns` pixels wide.
pub fn build(kind: FigureKind, run: &Run, columns: usize) -> Figure {
    let s = &run.samples;
    let cols = Columns::new(s.len(), |i: usize| s[i].t, time_range(run), columns);
    build_on(kind, run, &cols)
}

/// Builds every figure `kinds[j]` of `run` for a plot `columns[j]` pixels wide, splitting the
/// time axis into pixel columns once for all the figures of the same width.
pub fn build_all(kinds: &[FigureKind], run: &Run, columns: &[usize]) -> Vec<Figure> {
    let s = &run.samples;
    let mut splits: Vec<(usize, Columns<_>)> = Vec::new();
    kinds
        .iter()
        .zip(columns)
        .map(|(&kind, &width)| {
            let at = match splits.iter().position(|(w, _)| *w == width) {
                Some(at) => at,
                None => {
                    let cols = Columns::new(s.len(), |i: usize| s[i].t, time_range(run), width);
                    splits.push((width, cols));
                    splits.len() - 1
                }
            };
            build_on(kind, run, &splits[at].1)
        })
        .collect()
}

/// The time axis of `run`: its first and last sample.
fn time_range(run: &Run) -> (f64, f64) {
    let s = &run.samples;
    (
        s.first().map_or(0.0, |v| v.t),
        s.last().map_or(1.0, |v| v.t),
    )
}

/// Builds figure `kind` of `run` over the pixel columns `cols` of its time axis.
fn build_on(kind: FigureKind, run: &Run, cols: &Columns<impl Fn(usize) -> f64>) -> Figure {
    let s = &run.samples;
    let f = &run.output.filtered;
    let sm = &run.output.smoothed;
    let x_range = time_range(run);
    let band = |label: &str, mid: &dyn Fn(usize) -> f64, half: &dyn Fn(usize) -> f64| Band {
        label: label.into(),
        color: palette::ESTIMATE,
        points: cols.band(|i| Some((mid(i) - half(i), mid(i) + half(i)))),
    };
    let settle = run.params.scenario.settle.min(x_range.1 * 0.5);
    let mut fig = Figure::over_time(x_range, "");
    let mut focus = f64::NEG_INFINITY;
    // Each figure reads its series in one pass over the samples (`Columns::lines`).
    match kind {
        FigureKind::Variance => {
            fig.title = "Fig. 3 — altitude error variance P_hh".into();
            fig.y_label = "P_hh (m²), log scale".into();
            fig.log_y = true;
            let [filter, smoother] = cols.lines(|i| [Some(f[i].var[0]), Some(sm[i].var[0])]);
            fig.push_lines(
                [
                    ("filter P_hh", palette::ESTIMATE, 2.0, 1.0),
                    ("smoother P_hh", palette::SMOOTHED, 1.5, 0.9),
                ],
                [log10_line(filter), log10_line(smoother)],
            );
        }
        FigureKind::Altitude => {
            fig.title = "Fig. 4 — true and estimated altitude".into();
            fig.y_label = "altitude (m)".into();
            fig.push_lines(
                [
                    ("true", palette::TRUTH, 2.0, 1.0),
                    ("filter", palette::ESTIMATE, 2.0, 1.0),
                    ("smoother", palette::SMOOTHED, 1.5, 0.9),
                ],
                cols.lines(|i| [Some(s[i].truth[0]), Some(f[i].x[0]), Some(sm[i].x[0])]),
            );
        }
        FigureKind::Error => {
            fig.title = "Fig. 5 — estimation error ĥ − h with ±2σ".into();
            fig.y_label = "error (m)".into();
            fig.bands.push(band("filter ±2σ", &|_| 0.0, &|i| {
                2.0 * f[i].var[0].sqrt()
            }));
            fig.push_lines(
                [
                    ("filter error", palette::ESTIMATE, 1.5, 1.0),
                    ("smoother error", palette::SMOOTHED, 1.5, 0.9),
                ],
                cols.lines(|i| {
                    let h = s[i].truth[0];
                    [Some(f[i].x[0] - h), Some(sm[i].x[0] - h)]
                }),
            );
            fig.rules.push((0.0, palette::BOUND, "0".into()));
            focus = settle;
        }
        FigureKind::Measurements => {
            fig.title = "Fig. 6 — measured altitude before and after filtering".into();
            fig.y_label = "altitude (m)".into();
            fig.push_lines(
                [
                    ("GPS 1", palette::GPS1, 1.0, 0.55),
                    ("GPS 2", palette::GPS2, 1.0, 0.55),
                    ("baro", palette::BARO, 1.0, 0.55),
                    ("filtered", palette::ESTIMATE, 2.5, 1.0),
                ],
                cols.lines(|i| [s[i].gps[0], s[i].gps[1], s[i].baro, Some(f[i].x[0])]),
            );
            focus = settle;
        }
        FigureKind::Bias => {
            fig.title = "Baro bias b: estimate ±2σ and truth".into();
            fig.y_label = "bias (m)".into();
            fig.bands.push(band("estimate ±2σ", &|i| f[i].x[3], &|i| {
                2.0 * f[i].var[3].sqrt()
            }));
            fig.push_lines(
                [
                    ("true bias", palette::TRUTH, 2.0, 1.0),
                    ("estimate", palette::ESTIMATE, 2.0, 1.0),
                ],
                cols.lines(|i| [Some(s[i].truth[3]), Some(f[i].x[3])]),
            );
            focus = settle;
        }
    }
    fig.y_range = auto_range(&fig, focus);
    if focus > f64::NEG_INFINITY && focus > x_range.0 {
        fig.title
            .push_str(&format!("  (y range from t ≥ {focus:.0} s)"));
    }
    fig
}

/// The index of the sample nearest to time `t`.
pub fn nearest(run: &Run, t: f64) -> usize {
    super::nearest_index(run.samples.len(), |i| run.samples[i].t, t)
}

/// The values figure `kind` shows at sample `i`, as (label, value, unit) rows for a tooltip.
pub fn values_at(
    kind: FigureKind,
    run: &Run,
    i: usize,
) -> Vec<(String, Option<f64>, &'static str)> {
    let (s, f, sm) = (
        &run.samples[i],
        &run.output.filtered[i],
        &run.output.smoothed[i],
    );
    let row = |l: &str, v: Option<f64>, u: &'static str| (l.to_string(), v, u);
    match kind {
        FigureKind::Variance => vec![
            row("filter P_hh", Some(f.var[0]), "m²"),
            row("smoother P_hh", Some(sm.var[0]), "m²"),
        ],
        FigureKind::Altitude => vec![
            row("true", Some(s.truth[0]), "m"),
            row("filter", Some(f.x[0]), "m"),
            row("smoother", Some(sm.x[0]), "m"),
        ],
        FigureKind::Error => vec![
            row("filter error", Some(f.x[0] - s.truth[0]), "m"),
            row("2σ", Some(2.0 * f.var[0].sqrt()), "m"),
            row("smoother error", Some(sm.x[0] - s.truth[0]), "m"),
        ],
        FigureKind::Measurements => vec![
            row("GPS 1", s.gps[0], "m"),
            row("GPS 2", s.gps[1], "m"),
            row("baro", s.baro, "m"),
            row("filtered", Some(f.x[0]), "m"),
        ],
        FigureKind::Bias => vec![
            row("true bias", Some(s.truth[3]), "m"),
            row("estimate", Some(f.x[3]), "m"),
            row("2σ", Some(2.0 * f.var[3].sqrt()), "m"),
        ],
    }
}

/// Monte-Carlo figure 1: RMSE of ĥ across runs over time, against the filter's own σ_h, with
/// the band of mean error ± 2 standard deviations across runs.
pub fn monte_carlo_error(mc: &MonteCarlo, columns: usize) -> Figure {
    let t = mc.times();
    let n = t.len();
    let x_range = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(1.0),
    );
    let tt = |i: usize| t[i];
    let (mean, sd, rmse, sigma) = (mc.mean_error(), mc.sd_error(), mc.rmse(), mc.mean_sigma());
    let points = decimate_band(
        n,
        tt,
        |i| Some((mean[i] - 2.0 * sd[i], mean[i] + 2.0 * sd[i])),
        x_range,
        columns,
    );
    let mut fig = Figure {
        title: format!(
            "Monte Carlo, {} runs — altitude error across runs",
            mc.done()
        ),
        x_label: "time (s)".into(),
        y_label: "m".into(),
        log_y: false,
        x_range,
        y_range: (0.0, 1.0),
        bands: vec![Band {
            label: "mean error ± 2 sd".into(),
            color: palette::ESTIMATE,
            points,
        }],
        lines: vec![
            Line::new(
                "RMSE across runs",
                palette::BARO,
                2.0,
                1.0,
                decimate(n, tt, |i| Some(rmse[i]), x_range, columns),
            ),
            Line::new(
                "filter σ_h (mean)",
                palette::TRUTH,
                1.5,
                1.0,
                decimate(n, tt, |i| Some(sigma[i]), x_range, columns),
            ),
        ],
        rules: vec![],
        spans: vec![],
        marks: vec![],
        mark_legend: vec![],
    };
    let settle = mc.params().scenario.settle.min(x_range.1 * 0.5);
    fig.y_range = auto_range(&fig, settle);
    fig.title
        .push_str(&format!("  (y range from t ≥ {settle:.0} s)"));
    fig
}

/// Monte-Carlo figure 2: the average NEES across runs over time against its two-sided 95 %
/// χ² bounds (log scale).
pub fn monte_carlo_nees(mc: &MonteCarlo, columns: usize) -> Figure {
    let t = mc.times();
    let n = t.len();
    let x_range = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(1.0),
    );
    let nees = mc.mean_nees();
    let (lo, hi) = mc.nees_bounds();
    let mut fig = Figure {
        title: format!(
            "Monte Carlo — average NEES vs 95 % χ² bounds ({} runs)",
            mc.done()
        ),
        x_label: "time (s)".into(),
        y_label: "average NEES, log scale".into(),
        log_y: true,
        x_range,
        y_range: (0.0, 1.0),
        bands: vec![],
        lines: vec![Line::new(
            "average NEES",
            palette::ESTIMATE,
            2.0,
            1.0,
            decimate(
                n,
                |i| t[i],
                |i| Some(nees[i].max(1e-12).log10()),
                x_range,
                columns,
            ),
        )],
        rules: vec![
            (hi.log10(), palette::BARO, format!("upper {hi:.2}")),
            (4f64.log10(), palette::BOUND, "expected 4".into()),
            (lo.log10(), palette::BARO, format!("lower {lo:.2}")),
        ],
        spans: vec![],
        marks: vec![],
        mark_legend: vec![],
    };
    fig.y_range = auto_range(&fig, f64::NEG_INFINITY);
    fig
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::simulation::simulate;

    #[test]
    fn every_figure_draws_and_stays_small_at_one_kilohertz() {
        let mut p = Params::default();
        p.scenario.dt = 0.001;
        let run = simulate(&p).unwrap();
        for kind in SIMULATION_FIGURES {
            let fig = build(kind, &run, 600);
            let points: usize = fig
                .lines
                .iter()
                .map(|l| l.segments.iter().map(Vec::len).sum::<usize>())
                .sum();
            // 200 001 samples per series, at most 2 per column per series.
            assert!(
                points <= fig.lines.len() * 2 * 600,
                "{kind:?}: {points} points"
            );
            assert!(fig.y_range.0 < fig.y_range.1);
            let svg = super::super::to_svg(&fig, 600, 300).unwrap();
            assert!(svg.len() > 1000, "{kind:?} svg too small");
        }
    }

    #[test]
    fn nearest_sample_and_tooltip_values() {
        let run = simulate(&Params::default()).unwrap();
        assert_eq!(nearest(&run, 12.34), 123);
        assert_eq!(nearest(&run, -5.0), 0);
        assert_eq!(nearest(&run, 1e9), 2000);
        let v = values_at(FigureKind::Altitude, &run, 123);
        assert_eq!(v[0].1, Some(run.samples[123].truth[0]));
        assert_eq!(v[1].1, Some(run.output.filtered[123].x[0]));
    }

    #[test]
    fn variance_figure_is_log10_of_p_hh() {
        let run = simulate(&Params::default()).unwrap();
        let fig = build(FigureKind::Variance, &run, 10_000);
        let first = fig.lines[0].segments[0][0];
        assert_eq!(first, (0.0, run.output.filtered[0].var[0].log10()));
    }

    #[test]
    fn building_all_at_once_gives_each_figure_as_built_alone() {
        let run = simulate(&Params::default()).unwrap();
        let widths = [600, 900, 600, 900, 333];
        let all = build_all(&SIMULATION_FIGURES, &run, &widths);
        for ((kind, width), fig) in SIMULATION_FIGURES.iter().zip(widths).zip(&all) {
            assert_eq!(*fig, build(*kind, &run, width));
        }
    }
}
