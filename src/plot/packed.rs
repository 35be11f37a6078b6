//! Figures packed for a trip between threads (the log worker and the page): their structure as
//! JSON text, with the points taken out into one flat array of numbers. The points are nearly
//! all of a figure's size, and as decimal text they cost more to write and to read back than
//! to draw; as an array of `f64` they cross as one transferable buffer and are read back with
//! no parsing.

use super::Figure;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// The structure of some figures, with every band's points and every line segment's points
/// emptied; `lengths` are their lengths in the order [`pack`] visits them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Skeleton {
    figures: Vec<Figure>,
    lengths: Vec<usize>,
}

/// Splits `figures` into their skeleton and their points: per figure, each band's points as
/// `x, lower, upper`, then each line's segments' points as `x, y`.
pub fn pack(figures: &[Figure]) -> (Skeleton, Vec<f64>) {
    let mut skeleton = figures.to_vec();
    let mut lengths = Vec::new();
    let mut points = Vec::new();
    for fig in &mut skeleton {
        for band in &mut fig.bands {
            lengths.push(band.points.len());
            for (x, lo, hi) in std::mem::take(&mut band.points) {
                points.extend([x, lo, hi]);
            }
        }
        for line in &mut fig.lines {
            for seg in &mut line.segments {
                lengths.push(seg.len());
                for (x, y) in std::mem::take(seg) {
                    points.extend([x, y]);
                }
            }
        }
    }
    (
        Skeleton {
            figures: skeleton,
            lengths,
        },
        points,
    )
}

/// Puts the `points` of [`pack`] back into their `skeleton`; an error when they do not fit it.
pub fn unpack(skeleton: Skeleton, points: &[f64]) -> Result<Vec<Figure>> {
    let Skeleton {
        mut figures,
        lengths,
    } = skeleton;
    let mut lengths = lengths.into_iter();
    let mut rest = points;
    let mut take = |per: usize| -> Result<&[f64]> {
        let n = lengths
            .next()
            .ok_or_else(|| Error::Plot("packed figures: fewer lengths than parts".into()))?;
        let k = n
            .checked_mul(per)
            .filter(|&k| k <= rest.len())
            .ok_or_else(|| Error::Plot("packed figures: fewer points than their lengths".into()))?;
        let (head, tail) = rest.split_at(k);
        rest = tail;
        Ok(head)
    };
    for fig in &mut figures {
        for band in &mut fig.bands {
            band.points = take(3)?
                .chunks_exact(3)
                .map(|p| (p[0], p[1], p[2]))
                .collect();
        }
        for line in &mut fig.lines {
            for seg in &mut line.segments {
                *seg = take(2)?.chunks_exact(2).map(|p| (p[0], p[1])).collect();
            }
        }
    }
    if lengths.next().is_some() || !rest.is_empty() {
        return Err(Error::Plot(
            "packed figures: more points than their skeleton has room for".into(),
        ));
    }
    Ok(figures)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::plot::figures::{build, SIMULATION_FIGURES};
    use crate::simulation::simulate;

    #[test]
    fn packing_and_unpacking_gives_the_figures_back() {
        let run = simulate(&Params::default()).unwrap();
        let figs: Vec<Figure> = SIMULATION_FIGURES
            .iter()
            .map(|k| build(*k, &run, 700))
            .collect();
        let (skeleton, points) = pack(&figs);
        let n_points: usize = figs
            .iter()
            .map(|f| {
                f.bands.iter().map(|b| 3 * b.points.len()).sum::<usize>()
                    + f.lines
                        .iter()
                        .flat_map(|l| &l.segments)
                        .map(|s| 2 * s.len())
                        .sum::<usize>()
            })
            .sum();
        assert_eq!(points.len(), n_points);
        // The skeleton is small: the points are what the figures weigh.
        let json = serde_json::to_string(&skeleton).unwrap();
        assert!(json.len() < 8 * 1024, "{} bytes of skeleton", json.len());
        let back: Skeleton = serde_json::from_str(&json).unwrap();
        assert_eq!(unpack(back, &points).unwrap(), figs);
    }

    #[test]
    fn points_that_do_not_fit_the_skeleton_are_an_error() {
        let run = simulate(&Params::default()).unwrap();
        let figs = vec![build(SIMULATION_FIGURES[2], &run, 300)];
        let (skeleton, points) = pack(&figs);
        assert!(unpack(skeleton.clone(), &points[..points.len() - 1]).is_err());
        let mut more = points.clone();
        more.push(1.0);
        assert!(unpack(skeleton.clone(), &more).is_err());
        assert!(unpack(skeleton, &[]).is_err());
    }
}
