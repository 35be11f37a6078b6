//! Reducing a long series to what a plot can show: per pixel column, the first, minimum,
//! maximum and last point (in time order), so spikes survive and the line's shape is kept.

/// Reduces the points `(x(i), y(i))`, `i = 0..n` (x increasing), to at most four per column of
/// `columns` equal columns across `x_range`. Missing values (`None`) break the line into
/// segments. Points outside `x_range` are dropped.
pub fn decimate(
    n: usize,
    x: impl Fn(usize) -> f64,
    y: impl Fn(usize) -> Option<f64>,
    x_range: (f64, f64),
    columns: usize,
) -> Vec<Vec<(f64, f64)>> {
    let columns = columns.max(1);
    let (x0, x1) = x_range;
    let width = (x1 - x0).max(f64::MIN_POSITIVE);
    let mut segments: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut seg: Vec<(f64, f64)> = Vec::new();
    // The current column's first, min, max, last.
    let mut col: Option<(i64, [(f64, f64); 4])> = None;
    let flush = |seg: &mut Vec<(f64, f64)>, c: &[(f64, f64); 4]| {
        let [first, min, max, last] = *c;
        let (a, b) = if min.0 <= max.0 {
            (min, max)
        } else {
            (max, min)
        };
        for p in [first, a, b, last] {
            if seg.last() != Some(&p) {
                seg.push(p);
            }
        }
    };
    for i in 0..n {
        let xi = x(i);
        if !(xi >= x0 && xi <= x1) {
            continue;
        }
        let Some(yi) = y(i).filter(|v| v.is_finite()) else {
            if let Some((_, c)) = col.take() {
                flush(&mut seg, &c);
            }
            if !seg.is_empty() {
                segments.push(std::mem::take(&mut seg));
            }
            continue;
        };
        let k = (((xi - x0) / width) * columns as f64).floor() as i64;
        let p = (xi, yi);
        match &mut col {
            Some((ck, c)) if *ck == k => {
                if yi < c[1].1 {
                    c[1] = p;
                }
                if yi > c[2].1 {
                    c[2] = p;
                }
                c[3] = p;
            }
            _ => {
                if let Some((_, c)) = col.take() {
                    flush(&mut seg, &c);
                }
                col = Some((k, [p; 4]));
            }
        }
    }
    if let Some((_, c)) = col.take() {
        flush(&mut seg, &c);
    }
    if !seg.is_empty() {
        segments.push(seg);
    }
    segments
}

/// Reduces a band (lower and upper edge at each x) to two points per pixel column, each with
/// the column's lowest lower edge and highest upper edge, so the drawn band covers every sample.
/// Missing or non-finite edges are skipped; points outside `x_range` are dropped.
pub fn decimate_band(
    n: usize,
    x: impl Fn(usize) -> f64,
    edges: impl Fn(usize) -> Option<(f64, f64)>,
    x_range: (f64, f64),
    columns: usize,
) -> Vec<(f64, f64, f64)> {
    let columns = columns.max(1);
    let (x0, x1) = x_range;
    let width = (x1 - x0).max(f64::MIN_POSITIVE);
    let mut out: Vec<(f64, f64, f64)> = Vec::new();
    let mut col: Option<(i64, f64, f64, f64, f64)> = None; // column, first x, last x, lo, hi
    let flush = |out: &mut Vec<(f64, f64, f64)>, c: (i64, f64, f64, f64, f64)| {
        out.push((c.1, c.3, c.4));
        if c.2 > c.1 {
            out.push((c.2, c.3, c.4));
        }
    };
    for i in 0..n {
        let xi = x(i);
        if !(xi >= x0 && xi <= x1) {
            continue;
        }
        let Some((lo, hi)) = edges(i).filter(|(a, b)| a.is_finite() && b.is_finite()) else {
            continue;
        };
        let k = (((xi - x0) / width) * columns as f64).floor() as i64;
        match &mut col {
            Some(c) if c.0 == k => {
                c.2 = xi;
                c.3 = c.3.min(lo);
                c.4 = c.4.max(hi);
            }
            _ => {
                if let Some(c) = col.take() {
                    flush(&mut out, c);
                }
                col = Some((k, xi, xi, lo, hi));
            }
        }
    }
    if let Some(c) = col.take() {
        flush(&mut out, c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_covers_every_sample_in_two_points_per_column() {
        let n = 100_000;
        let edges = |i: usize| Some((-(i as f64 % 7.0) - 1.0, (i as f64 % 11.0) + 1.0));
        let b = decimate_band(n, |i| i as f64, edges, (0.0, n as f64), 100);
        assert!(b.len() <= 200);
        assert!(b.iter().all(|p| p.1 == -7.0 && p.2 == 11.0));
        assert!(b.windows(2).all(|w| w[0].0 <= w[1].0));
        let zoom = decimate_band(n, |i| i as f64, edges, (10.0, 20.0), 100);
        assert!(zoom.iter().all(|p| p.0 >= 10.0 && p.0 <= 20.0) && !zoom.is_empty());
    }

    #[test]
    fn short_series_pass_through_unchanged() {
        let ys = [1.0, 3.0, 2.0];
        let out = decimate(3, |i| i as f64, |i| Some(ys[i]), (0.0, 2.0), 100);
        assert_eq!(out, vec![vec![(0.0, 1.0), (1.0, 3.0), (2.0, 2.0)]]);
    }

    #[test]
    fn long_series_shrink_to_the_columns_but_keep_extremes() {
        let n = 200_000;
        let y = |i: usize| {
            Some(if i == 123_457 {
                1e3
            } else if i == 7 {
                -1e3
            } else {
                (i as f64 * 0.01).sin()
            })
        };
        let out = decimate(n, |i| i as f64 * 1e-3, y, (0.0, 200.0), 500);
        let pts: Vec<_> = out.concat();
        assert!(pts.len() <= 4 * 500, "{} points", pts.len());
        assert!(pts.len() >= 500);
        assert!(pts.iter().any(|p| p.1 == 1e3), "spike lost");
        assert!(pts.iter().any(|p| p.1 == -1e3), "dip lost");
        assert!(pts.windows(2).all(|w| w[0].0 <= w[1].0), "not in x order");
    }

    #[test]
    fn gaps_split_segments_and_nan_is_never_drawn() {
        let y = |i: usize| match i {
            3..=5 => None,
            8 => Some(f64::NAN),
            _ => Some(i as f64),
        };
        let out = decimate(12, |i| i as f64, y, (0.0, 11.0), 1000);
        assert_eq!(out.len(), 3);
        assert!(out.concat().iter().all(|p| p.1.is_finite()));
    }
}
