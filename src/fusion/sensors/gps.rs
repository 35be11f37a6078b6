//! GPS height: every receiver with a 3D fix, `z = h + ω`, gated, a height that starts and
//! re-initialises the filter.
//!
//! `R = max(k·vAcc², gpsVarFloor)` from the receiver's reported 1σ vertical accuracy
//! (k = `fusion.gpsAccuracyScale`), else `filter.gpsVar[i]` for receiver i (the second and later
//! receivers share slot 1).

use super::{Event, Prepared, Sensor};
use crate::error::Result;
use crate::logs::FlightLog;
use crate::model::SensorKind;
use crate::params::{HeightRef, Params};

/// The GPS height measurement.
pub(in crate::fusion) struct Gps;

impl Sensor for Gps {
    fn kind(&self) -> SensorKind {
        SensorKind::Gps
    }

    fn expected(&self, log: &FlightLog, _params: &Params) -> usize {
        log.gps.iter().map(|g| g.samples.len()).sum()
    }

    fn prepare(&'static self, log: &FlightLog, params: &Params, out: &mut Prepared) -> Result<()> {
        let fp = &params.fusion;
        for (i, g) in log.gps.iter().enumerate() {
            let id = out.channel(self, &g.name, i.min(1))?;
            if matches!(fp.height_ref, HeightRef::Baro | HeightRef::Range) {
                out.warnings.push(format!(
                    "{}: GPS height not fused (height reference {}); it sets the take-off plane's H_b only",
                    g.name,
                    fp.height_ref.name()
                ));
                out.dropped(id, g.samples.len());
                continue;
            }
            let mut no_fix = 0usize;
            for s in &g.samples {
                if !s.fix_ok {
                    no_fix += 1;
                    continue;
                }
                let vacc2 = match s.vacc {
                    Some(v) if fp.use_reported_accuracy && v.is_finite() && v > 0.0 => v * v,
                    _ => f64::NAN,
                };
                out.events.push(Event {
                    t: s.t,
                    z: s.alt,
                    aux: vacc2,
                    var: 0.0,
                    channel: id,
                });
            }
            if no_fix > 0 {
                out.warnings.push(format!(
                    "{}: {no_fix} samples without a 3D fix not used",
                    g.name
                ));
            }
            out.dropped(id, no_fix);
        }
        Ok(())
    }

    fn variance(&self, ev: &Event, index: usize, params: &Params) -> f64 {
        let fp = &params.fusion;
        if ev.aux.is_finite() {
            (fp.gps_accuracy_scale * ev.aux).max(fp.gps_var_floor)
        } else {
            params.filter.gps_var[index]
        }
    }

    fn gate(&self, params: &Params) -> Option<f64> {
        params.fusion.gate_sigma
    }

    fn height(&self, z: f64, _bias: f64, _params: &Params) -> Option<f64> {
        Some(z)
    }
}

#[cfg(test)]
mod tests {
    use crate::fusion::fuse;
    use crate::logs::{synth, GpsSample};
    use crate::model::SensorKind;
    use crate::params::Params;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// A GPS-only log of a vehicle standing at 100 m whose receiver reports vAcc 1.5 m and 3 m
    /// on alternate fixes, with noise of exactly that σ. Each fused fix is one scalar update
    /// with R = vAcc², so the textbook update ties its innovation variance s = P⁻ + R to the
    /// posterior: P⁺ = P⁻·R/s = (s − R)·R/s. And the NIS of noise drawn at the reported σ has
    /// mean 1: over 600 fixes its standard error is √(2/600) = 0.058, so [0.75, 1.25] is a
    /// band of more than 4 of them. R = vAcc (not squared) breaks both.
    #[test]
    fn the_gps_variance_is_the_reported_accuracy_squared() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(13);
        let n1 = Normal::new(0.0, 1.0).unwrap();
        let vacc = |k: usize| if k % 2 == 0 { 1.5 } else { 3.0 };
        let mut log = synth::flight();
        log.gps.push(synth::gps(
            (0..600)
                .map(|k| GpsSample {
                    t: k as f64 * 0.2,
                    alt: 100.0 + vacc(k) * n1.sample(&mut rng),
                    vacc: Some(vacc(k)),
                    fix_ok: true,
                })
                .collect(),
        ));
        let mut p = Params::default();
        p.fusion.noise_from_log = false;
        p.fusion.gate_sigma = None;
        p.fusion.smooth = false;
        let track = fuse(&log, &p).unwrap();
        let (mut checked, mut nis, mut n) = (0, 0.0, 0.0);
        for inn in track.innovations.iter().filter(|i| i.accepted && !i.reset) {
            let k = (inn.t / 0.2).round() as usize;
            let r = vacc(k) * vacc(k);
            let e = track.epochs.iter().find(|e| e.t == inn.t).unwrap();
            let expected = (inn.s - r) * r / inn.s;
            assert!(
                (e.p_hh - expected).abs() <= 1e-9 * expected.abs().max(1e-6),
                "t {}: P⁺ {} but (s − vAcc²)·vAcc²/s = {expected} (s {})",
                inn.t,
                e.p_hh,
                inn.s
            );
            assert!(inn.s > r, "s {} ≤ R {r}", inn.s);
            checked += 1;
            nis += inn.nis();
            n += 1.0;
        }
        assert!(checked > 500, "{checked} fixes checked");
        let mean = nis / n;
        assert!((0.75..=1.25).contains(&mean), "mean GPS NIS {mean}");
    }

    /// Fixes without a 3D fix are not fused, and the report says how many: 3 of 50 here; a log
    /// whose every fix is good has no such warning.
    #[test]
    fn fixes_without_a_3d_fix_are_counted_in_a_warning() {
        let log = |bad: &[usize]| {
            let mut log = synth::flight();
            log.gps.push(synth::gps(
                (0..50)
                    .map(|k| GpsSample {
                        t: k as f64 * 0.2,
                        alt: 100.0,
                        vacc: Some(1.0),
                        fix_ok: !bad.contains(&k),
                    })
                    .collect(),
            ));
            log
        };
        let p = Params::default();
        let track = fuse(&log(&[3, 17, 40]), &p).unwrap();
        let said: Vec<&String> = track
            .warnings
            .iter()
            .filter(|w| w.contains("without a 3D fix"))
            .collect();
        assert_eq!(said.len(), 1, "{:?}", track.warnings);
        assert!(
            said[0].contains(": 3 samples without a 3D fix not used"),
            "{}",
            said[0]
        );
        let gps = track
            .sensors
            .iter()
            .find(|s| s.kind == SensorKind::Gps)
            .unwrap();
        assert_eq!((gps.measurements, gps.dropped), (47, 3));
        let good = fuse(&log(&[]), &p).unwrap();
        assert!(
            !good.warnings.iter().any(|w| w.contains("3D fix")),
            "{:?}",
            good.warnings
        );
    }
}
