//! The camera triggers of a log ([`PhotoTable`], one row per photo) as plot marks: a thin
//! magenta tick up from the **bottom** edge of the plot at each photo (the messages' ticks hang
//! from the top, [`super::log_events`]), a longer black one where the photo has no fused
//! height;
//! at most one per pixel column (a photo without a height first), so a survey of thousands of
//! photos draws no more ticks than the plot is wide. Each mark's label, and the tooltip's note
//! ([`photos_at`]), name the image and its height.

use super::{Edge, Figure, Mark, Rgb};
use crate::photos::{PhotoRow, PhotoTable};

/// The colour of a photo's mark: magenta, none of the log figures' lines', bands', modes' or
/// messages' colours (the smoother's purple, the filter's blue, the GPS's orange and green, the
/// baro's red, and the messages' red, orange and grey are taken; a teal read as the filter's
/// blue in the legend).
pub const PHOTO_COLOR: Rgb = (204, 0, 153);
/// The colour of the mark of a photo without a fused height (outside the span, in a gap,
/// across a reset): black, and longer.
pub const UNPLACED_COLOR: Rgb = (0, 0, 0);
/// Tick lengths (CSS px) of a photo, and of a photo without a fused height.
const LENGTH: f64 = 9.0;
const UNPLACED_LENGTH: f64 = 14.0;

/// What a photo's mark says: its image name and time, and its fused heights with their 1σ
/// (MSL when the fusion's frame is MSL, above take-off, above ground when present), or why it
/// has none. Heights to the centimetre: the σ are decimetres at best.
///
/// ```
/// use altfuse::photos::PhotoRow;
/// let row = PhotoRow {
///     t: 91.0, image: 1, image_logged: true, image_name: "IMG_0001.JPG".into(),
///     lat: None, lon: None, h_msl: Some(192.434), h_msl_sigma: Some(0.211),
///     h_rel: Some(80.434), h_rel_sigma: Some(0.211), h_agl: None, h_agl_sigma: None,
///     autopilot_alt_msl: None, autopilot_rel_alt: None, autopilot_gps_alt: None,
///     autopilot_agl: None, stream: "CAM".into(), time_from_epoch: None, epoch_gap: None,
///     note: None,
/// };
/// assert_eq!(
///     altfuse::plot::log_photos::describe(&row),
///     "photo IMG_0001.JPG at 91.0 s: 192.43 ± 0.21 m MSL, 80.43 ± 0.21 m above take-off"
/// );
/// ```
pub fn describe(row: &PhotoRow) -> String {
    let mut parts = Vec::new();
    for (h, s, what) in [
        (row.h_msl, row.h_msl_sigma, "MSL"),
        (row.h_rel, row.h_rel_sigma, "above take-off"),
        (row.h_agl, row.h_agl_sigma, "above ground"),
    ] {
        if let (Some(h), Some(s)) = (h, s) {
            parts.push(format!("{h:.2} ± {s:.2} m {what}"));
        }
    }
    let what = if parts.is_empty() {
        row.note
            .clone()
            .unwrap_or_else(|| "no fused height".to_string())
    } else {
        parts.join(", ")
    };
    format!("photo {} at {:.1} s: {what}", row.image_name, row.t)
}

/// Whether a photo has a fused height.
fn placed(row: &PhotoRow) -> bool {
    row.h_rel.is_some()
}

/// The marks of the photos in `x_range` on a plot `columns` pixel columns wide: at most one
/// per column, a photo without a fused height before the others there, else the first.
pub fn photo_marks(table: &PhotoTable, x_range: (f64, f64), columns: usize) -> Vec<Mark> {
    let (x0, x1) = x_range;
    if !(x0.is_finite() && x1.is_finite() && x1 > x0) {
        return Vec::new();
    }
    let columns = columns.max(1);
    let mut best: Vec<Option<&PhotoRow>> = vec![None; columns];
    for row in table.rows.iter().filter(|r| r.t >= x0 && r.t <= x1) {
        let c = (((row.t - x0) / (x1 - x0)) * columns as f64) as usize;
        let slot = &mut best[c.min(columns - 1)];
        if slot.is_none_or(|b| placed(b) && !placed(row)) {
            *slot = Some(row);
        }
    }
    best.into_iter()
        .flatten()
        .map(|r| {
            let (color, length) = if placed(r) {
                (PHOTO_COLOR, LENGTH)
            } else {
                (UNPLACED_COLOR, UNPLACED_LENGTH)
            };
            Mark {
                x: r.t,
                color,
                length,
                label: describe(r),
                edge: Edge::Bottom,
            }
        })
        .collect()
}

/// Adds the marks of the photos in the figure's x range to `fig` (after its message marks),
/// with a legend entry for each kind shown.
pub fn add_photo_marks(fig: &mut Figure, table: &PhotoTable, columns: usize) {
    let marks = photo_marks(table, fig.x_range, columns);
    for (color, label) in [
        (PHOTO_COLOR, "photo (camera trigger)"),
        (UNPLACED_COLOR, "photo without a fused height"),
    ] {
        if marks.iter().any(|m| m.color == color) {
            fig.mark_legend.push((label.into(), color));
        }
    }
    fig.marks.extend(marks);
}

/// The tooltip's note at time `t`: the photo nearest to `t` within `tolerance` s, described
/// ([`describe`]); empty when there is none so near.
pub fn photos_at(table: &PhotoTable, t: f64, tolerance: f64) -> Vec<String> {
    table
        .rows
        .iter()
        .filter(|r| (r.t - t).abs() <= tolerance)
        .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
        .map(describe)
        .into_iter()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64, image: i64, h: Option<f64>) -> PhotoRow {
        PhotoRow {
            t,
            image,
            image_logged: true,
            image_name: format!("IMG_{image:04}.JPG"),
            lat: Some(47.0),
            lon: Some(8.0),
            h_msl: h,
            h_msl_sigma: h.map(|_| 0.5),
            h_rel: h.map(|h| h - 100.0),
            h_rel_sigma: h.map(|_| 0.5),
            h_agl: None,
            h_agl_sigma: None,
            autopilot_alt_msl: None,
            autopilot_rel_alt: None,
            autopilot_gps_alt: None,
            autopilot_agl: None,
            stream: "CAM".into(),
            time_from_epoch: None,
            epoch_gap: None,
            note: h.is_none().then(|| "outside the fused span".to_string()),
        }
    }

    fn table() -> PhotoTable {
        PhotoTable {
            rows: vec![
                row(1.0, 1, Some(180.0)),
                row(1.05, 2, None),
                row(1.1, 3, Some(180.5)),
                row(7.0, 4, Some(181.0)),
                row(20.0, 5, Some(182.0)),
            ],
            warnings: vec![],
        }
    }

    #[test]
    fn one_mark_per_column_an_unplaced_photo_first() {
        // 10 columns over 0–10 s: photos 1–3 share column 1; photo 5 is outside the window.
        let m = photo_marks(&table(), (0.0, 10.0), 10);
        assert_eq!(m.len(), 2);
        assert!(m[0]
            .label
            .starts_with("photo IMG_0002.JPG at 1.1 s: outside"));
        assert_eq!((m[0].color, m[0].edge), (UNPLACED_COLOR, Edge::Bottom));
        assert_eq!(m[1].color, PHOTO_COLOR);
        assert!(m[1]
            .label
            .contains("181.00 ± 0.50 m MSL, 81.00 ± 0.50 m above take-off"));
        // A window with no photo, and a degenerate one, have no marks.
        assert!(photo_marks(&table(), (30.0, 40.0), 10).is_empty());
        assert!(photo_marks(&table(), (5.0, 5.0), 10).is_empty());
    }

    #[test]
    fn the_tooltip_names_the_nearest_photo() {
        let t = table();
        let near = photos_at(&t, 1.08, 0.5);
        assert_eq!(near.len(), 1);
        assert!(near[0].starts_with("photo IMG_0003.JPG"), "{near:?}");
        assert!(photos_at(&t, 4.0, 0.5).is_empty());
    }

    #[test]
    fn photo_marks_are_drawn_up_from_the_bottom() {
        let mut fig = Figure::over_time((0.0, 25.0), "m");
        fig.y_range = (0.0, 1.0);
        // 400 columns over 25 s: photos 1 (1.0 s) and 2 (1.05 s) share column 16, photo 3
        // (1.1 s) is in column 17.
        add_photo_marks(&mut fig, &table(), 400);
        assert_eq!(fig.marks.len(), 4);
        let svg = super::super::to_svg(&fig, 600, 300).unwrap();
        assert!(svg.contains("photo (camera trigger)"), "{svg}");
        assert!(svg.contains("photo without a fused height"), "{svg}");
        // Each tick is a vertical path from the plot's bottom edge upwards: find the magenta
        // vertical ones (the legend's sample is horizontal) and check they end above where
        // they start.
        let (r, g, b) = PHOTO_COLOR;
        let colour = format!("#{r:02X}{g:02X}{b:02X}");
        let ticks: Vec<(i32, i32)> = svg
            .lines()
            .filter(|l| l.contains("<polyline") && l.contains(&colour))
            .filter_map(|l| {
                let pts = l.split("points=\"").nth(1)?.split('"').next()?;
                let xy: Vec<(i32, i32)> = pts
                    .split_whitespace()
                    .filter_map(|p| {
                        let (x, y) = p.split_once(',')?;
                        Some((x.parse().ok()?, y.parse().ok()?))
                    })
                    .collect();
                (xy.len() == 2 && xy[0].0 == xy[1].0).then(|| (xy[0].1, xy[1].1))
            })
            .collect();
        assert_eq!(ticks.len(), 3, "{svg}");
        for (from, to) in ticks {
            assert_eq!(from - to, 9, "a 9 px tick up from the bottom");
            assert!(
                from > 200,
                "the tick stands on the bottom edge (y = {from})"
            );
        }
    }
}
