//! One filter step (predict + the four scalar updates gps1, gps2, baro, accel) three ways, on the
//! same 100 Hz stream of the paper's experiment:
//!
//! * `general`: the textbook path (`tests/common/textbook.rs`, the estimator's test oracle),
//!   `predict(F, Q)` and a dense Joseph `update` with nalgebra 4×4 matrices;
//! * `production`: `AltitudeFilter` (structured predict, the same Joseph update);
//! * `floor`: the step written for this model only: plain arrays, F's fixed pattern, one- or
//!   two-element H rows, only what the symmetric P needs.
//!
//! The three give the same numbers (checked here before timing).
#![allow(clippy::unwrap_used, missing_docs)]

#[path = "../tests/common/textbook.rs"]
mod textbook;

use altfuse::estimator::AltitudeFilter;
use altfuse::model::{observation_row, Measurement, SensorKind};
use altfuse::params::Params;
use altfuse::simulation::generate;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use textbook::Gaussian;

/// The floor: state and covariance as arrays, the model's structure spelt out.
#[derive(Clone, Copy)]
struct Floor {
    x: [f64; 4],
    p: [[f64; 4]; 4],
}

impl Floor {
    fn predict(&mut self, dt: f64, phi: f64, q: &[[f64; 4]; 4]) {
        let h2 = 0.5 * dt * dt;
        let x = &mut self.x;
        x[0] += dt * x[1] + h2 * x[2];
        x[1] += dt * x[2];
        x[3] *= phi;
        let p = &mut self.p;
        for j in 0..4 {
            p[0][j] += dt * p[1][j] + h2 * p[2][j];
            p[1][j] += dt * p[2][j];
            p[3][j] *= phi;
        }
        for row in p.iter_mut() {
            row[0] += dt * row[1] + h2 * row[2];
            row[1] += dt * row[2];
            row[3] *= phi;
        }
        for i in 0..4 {
            for j in 0..4 {
                p[i][j] += q[i][j];
            }
        }
    }

    /// Joseph update for h = c·e_a + d·e_b (the rows of this model have one or two entries).
    fn update(&mut self, z: f64, r: f64, a: usize, c: f64, b: usize, d: f64) {
        let p = &self.p;
        let mut ph = [0.0; 4];
        for i in 0..4 {
            ph[i] = c * p[i][a] + d * p[i][b];
        }
        let s = c * ph[a] + d * ph[b] + r;
        let y = z - (c * self.x[a] + d * self.x[b]);
        let mut k = [0.0; 4];
        for i in 0..4 {
            k[i] = ph[i] / s;
            self.x[i] += k[i] * y;
        }
        // B = P − k phᵀ ; Bh ; P⁺ = B − (Bh)kᵀ + r kkᵀ, upper triangle then mirrored.
        let mut bm = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                bm[i][j] = p[i][j] - k[i] * ph[j];
            }
        }
        let mut bh = [0.0; 4];
        for i in 0..4 {
            bh[i] = c * bm[i][a] + d * bm[i][b];
        }
        for i in 0..4 {
            for j in i..4 {
                let u = bm[i][j] - bh[i] * k[j] + r * k[i] * k[j];
                let l = bm[j][i] - bh[j] * k[i] + r * k[j] * k[i];
                let m = 0.5 * (u + l);
                self.p[i][j] = m;
                self.p[j][i] = m;
            }
        }
    }
}

fn bench_step(c: &mut Criterion) {
    let mut p = Params::default();
    p.scenario.dt = 0.01;
    let samples = generate(&p).unwrap();
    let model = p.process_model().unwrap();
    let (x0, p0) = p.initial();
    let dt = p.scenario.dt;
    let (f, q) = (model.f(dt), model.q(dt));
    let phi = f[(3, 3)];
    let mut qa = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            qa[i][j] = q[(i, j)];
        }
    }
    let r = [
        p.filter.gps_var[0],
        p.filter.gps_var[1],
        p.filter.baro_var,
        p.filter.accel_var,
    ];
    let zs: Vec<[f64; 4]> = samples
        .iter()
        .map(|s| {
            [
                s.gps[0].unwrap(),
                s.gps[1].unwrap(),
                s.baro.unwrap(),
                s.accel.unwrap(),
            ]
        })
        .collect();
    let rows = [
        SensorKind::Gps,
        SensorKind::Gps,
        SensorKind::Baro,
        SensorKind::Accel,
    ]
    .map(|k| observation_row(k, 0.0));

    let general = |zs: &[[f64; 4]]| {
        let mut e = Gaussian { x: x0, p: p0 };
        for (k, z) in zs.iter().enumerate() {
            if k > 0 {
                e.predict(&f, &q);
            }
            for j in 0..4 {
                e.update(z[j], &rows[j], r[j], None);
            }
        }
        e
    };
    // The production filter's input, built once as the numba loop's `z` and `r` arrays are:
    // each epoch's time and its scalar measurements.
    let epochs: Vec<(f64, [Option<Measurement>; 4])> =
        samples.iter().map(|s| (s.t, s.measurements(&p))).collect();
    let production = |epochs: &[(f64, [Option<Measurement>; 4])]| {
        let mut fl = AltitudeFilter::new(model, x0, p0, 0.0, None).unwrap();
        for (t, ms) in epochs {
            fl.advance(*t).unwrap();
            for m in ms.iter().flatten() {
                fl.fuse(m).unwrap();
            }
        }
        *fl.estimate()
    };
    let floor = |zs: &[[f64; 4]]| {
        let mut fl = Floor {
            x: [2001.0, 1.0, 0.01, 0.0],
            p: [[0.0; 4]; 4],
        };
        for i in 0..4 {
            fl.p[i][i] = 10.0;
        }
        for (k, z) in zs.iter().enumerate() {
            if k > 0 {
                fl.predict(dt, phi, &qa);
            }
            fl.update(z[0], r[0], 0, 1.0, 0, 0.0);
            fl.update(z[1], r[1], 0, 1.0, 0, 0.0);
            fl.update(z[2], r[2], 0, 1.0, 3, 1.0);
            fl.update(z[3], r[3], 2, 1.0, 2, 0.0);
        }
        fl
    };
    // Same numbers, then time.
    let (g, pr, fl) = (general(&zs), production(&epochs), floor(&zs));
    for i in 0..4 {
        assert!((g.x[i] - pr.x[i]).abs() <= 1e-9 * g.x[i].abs().max(1.0));
        assert!(
            (g.x[i] - fl.x[i]).abs() <= 1e-9 * g.x[i].abs().max(1.0),
            "floor x[{i}] {} vs {}",
            fl.x[i],
            g.x[i]
        );
    }

    let mut grp = c.benchmark_group("filter_step_100Hz");
    grp.throughput(Throughput::Elements(zs.len() as u64));
    grp.bench_function("general", |b| b.iter(|| general(black_box(&zs))));
    grp.bench_function("production", |b| b.iter(|| production(black_box(&epochs))));
    grp.bench_function("floor", |b| b.iter(|| floor(black_box(&zs))));
    grp.finish();
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
