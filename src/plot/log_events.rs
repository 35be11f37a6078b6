//! The flight modes and logged messages of a log as plot elements: each mode a shaded
//! [`Span`] (one colour per mode name, the name written in it), each message a [`Mark`] along
//! the top (errors red and longest, warnings orange, the rest grey), at most one mark per pixel
//! column (the most severe there), so that the drawing stays bounded by the plot's width.

use super::{Figure, Mark, Rgb, Span};
use crate::logs::{FlightLog, LogMessage, Severity};

/// Light, distinct fills for the modes (Tableau's pastel set).
const MODE_COLORS: [Rgb; 8] = [
    (174, 199, 232),
    (255, 187, 120),
    (152, 223, 138),
    (255, 152, 150),
    (197, 176, 213),
    (196, 156, 148),
    (247, 182, 210),
    (219, 219, 141),
];

/// The colour of mode `name` in `log`: the modes in the order they first appear take the
/// colours in turn, so the first eight modes of a flight never share one, and a mode has the
/// same colour in every figure and window.
pub fn mode_color(log: &FlightLog, name: &str) -> Rgb {
    let mut seen: Vec<&str> = Vec::new();
    for m in &log.modes {
        if !seen.contains(&m.name.as_str()) {
            seen.push(&m.name);
        }
        if m.name == name {
            break;
        }
    }
    let i = seen.iter().position(|n| *n == name).unwrap_or(seen.len());
    MODE_COLORS[i % MODE_COLORS.len()]
}

/// The colour and tick length (CSS px) of a message of severity `s`.
pub fn mark_style(s: Severity) -> (Rgb, f64) {
    match s {
        Severity::Error => ((214, 39, 40), 16.0),
        Severity::Warning => ((230, 140, 0), 12.0),
        Severity::Info => ((90, 90, 90), 8.0),
        Severity::Debug => ((170, 170, 170), 5.0),
    }
}

/// The spans of the modes that show in `x_range`: each from its change to the next (the last
/// to the end of the window).
pub fn mode_spans(log: &FlightLog, x_range: (f64, f64)) -> Vec<Span> {
    let (x0, x1) = x_range;
    let m = &log.modes;
    (0..m.len())
        .filter_map(|i| {
            let a = m[i].t.max(x0);
            let b = m.get(i + 1).map_or(x1, |n| n.t).min(x1);
            (b > a).then(|| Span {
                x0: a,
                x1: b,
                label: m[i].name.clone(),
                color: mode_color(log, &m[i].name),
            })
        })
        .collect()
}

/// The marks of the messages in `x_range`, at most one per pixel column of a plot `columns`
/// wide (the most severe; the first of those), each labelled with its text.
pub fn message_marks(log: &FlightLog, x_range: (f64, f64), columns: usize) -> Vec<Mark> {
    let (x0, x1) = x_range;
    let columns = columns.max(1);
    let mut best: Vec<Option<&LogMessage>> = vec![None; columns];
    for msg in log.messages.iter().filter(|m| m.t >= x0 && m.t <= x1) {
        let c = (((msg.t - x0) / (x1 - x0)) * columns as f64) as usize;
        let slot = &mut best[c.min(columns - 1)];
        if slot.is_none_or(|b| msg.severity() < b.severity()) {
            *slot = Some(msg);
        }
    }
    best.into_iter()
        .flatten()
        .map(|m| {
            let (color, length) = mark_style(m.severity());
            Mark {
                x: m.t,
                color,
                length,
                label: format!("{}: {}", m.severity(), m.text),
                edge: super::Edge::Top,
            }
        })
        .collect()
}

/// Adds the modes and messages of `log` in the figure's x range to `fig`, with a legend entry
/// per message severity shown.
pub fn add_events(fig: &mut Figure, log: &FlightLog, columns: usize) {
    fig.spans = mode_spans(log, fig.x_range);
    fig.marks = message_marks(log, fig.x_range, columns);
    for s in [
        Severity::Error,
        Severity::Warning,
        Severity::Info,
        Severity::Debug,
    ] {
        let (color, _) = mark_style(s);
        if fig.marks.iter().any(|m| m.color == color) {
            let label = match s {
                Severity::Error => "error message",
                Severity::Warning => "warning message",
                Severity::Info => "message",
                Severity::Debug => "debug message",
            };
            fig.mark_legend.push((label.into(), color));
        }
    }
}

/// What a tooltip at time `t` says of the events: the mode then, and the messages within
/// `tolerance` s, most severe first (at most 5).
pub fn events_at(log: &FlightLog, t: f64, tolerance: f64) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(m) = log.modes.iter().rev().find(|m| m.t <= t) {
        out.push(format!("mode: {}", m.name));
    }
    let mut near: Vec<&LogMessage> = log
        .messages
        .iter()
        .filter(|m| (m.t - t).abs() <= tolerance)
        .collect();
    near.sort_by_key(|m| m.severity());
    out.extend(
        near.iter()
            .take(5)
            .map(|m| format!("{} at {:.1} s: {}", m.severity(), m.t, m.text)),
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logs::{Clock, ModeChange};

    fn log() -> FlightLog {
        let mut log = FlightLog::empty(Clock::Boot, 0.0);
        for (t, n, name) in [
            (0.0, 0, "STABILIZE"),
            (10.0, 2, "ALT_HOLD"),
            (20.0, 0, "STABILIZE"),
        ] {
            log.modes.push(ModeChange {
                t,
                number: n,
                name: name.into(),
            });
        }
        for (t, level, text) in [
            (5.0, Some(6), "a"),
            (5.01, Some(2), "b"),
            (15.0, Some(4), "c"),
        ] {
            log.messages.push(LogMessage {
                t,
                level,
                text: text.into(),
            });
        }
        log
    }

    #[test]
    fn spans_cover_each_mode_until_the_next_within_the_window() {
        let s = mode_spans(&log(), (5.0, 25.0));
        let got: Vec<(f64, f64, &str)> = s.iter().map(|s| (s.x0, s.x1, s.label.as_str())).collect();
        assert_eq!(
            got,
            [
                (5.0, 10.0, "STABILIZE"),
                (10.0, 20.0, "ALT_HOLD"),
                (20.0, 25.0, "STABILIZE")
            ]
        );
        assert_eq!(s[0].color, s[2].color);
        assert_ne!(s[0].color, s[1].color);
    }

    #[test]
    fn one_mark_per_column_the_most_severe() {
        // 100 columns over 0–25 s: 5.0 and 5.01 share column 20.
        let m = message_marks(&log(), (0.0, 25.0), 100);
        assert_eq!(m.len(), 2);
        assert!(m[0].label.starts_with("error: b"), "{}", m[0].label);
        assert_eq!(m[0].color, mark_style(Severity::Error).0);
        assert_eq!(m[1].color, mark_style(Severity::Warning).0);
        let near = events_at(&log(), 5.0, 0.5);
        assert_eq!(
            near,
            ["mode: STABILIZE", "error at 5.0 s: b", "info at 5.0 s: a"]
        );
    }

    #[test]
    fn spans_and_marks_are_drawn() {
        let mut fig = Figure::over_time((0.0, 25.0), "m");
        fig.y_range = (0.0, 1.0);
        add_events(&mut fig, &log(), 400);
        let svg = super::super::to_svg(&fig, 600, 300).unwrap();
        // The mode names written in their spans, and one tick per message.
        assert!(
            svg.contains("ALT_HOLD") && svg.contains("STABILIZE"),
            "{svg}"
        );
        assert!(svg.contains("error message") && svg.contains("warning message"));
        let (r, g, b) = mark_style(Severity::Error).0;
        assert!(svg.contains(&format!("#{r:02X}{g:02X}{b:02X}")), "{svg}");
    }
}
