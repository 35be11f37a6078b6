#!/usr/bin/env python3
"""Baselines for altfuse's benchmark: the same 4-state filter on the identical measurement stream,
in the ways a Python user would write it. Prints JSON with ns per filter step (one predict and the
four measurements gps1, gps2, baro, accel) and each one's final ĥ (the same answer, checked in
BENCHMARKS.md).

* `filterpy_vector`: filterpy's KalmanFilter with ONE 4-vector update per step (H 4×4, R diagonal),
  which is how a filterpy user fuses four sensors read at one time;
* `numba`: a numba-compiled (`@njit`) loop of the scalar symmetric step, written for this model's
  structure as `benches/filter_step.rs`'s floor is (F's fixed pattern, one or two ones per H row,
  the Joseph update on the upper triangle): the strongest Python peer;
* `filterpy_scalar`, `numpy`: the earlier baselines (filterpy with four scalar updates, a plain
  numpy loop of the same), timed only on the streams of at most 20 001 samples (about 2.5 s each
  there; 25 s at 1 kHz for no new information).

Usage: python benches/baselines.py STREAM.csv [STREAM.csv ...]   (CSV from `altfuse simulate`)
The filter is the paper preset's (tests/golden/make_golden.py builds the same model). Run it with
OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE unset (the Makefile does): the JSON records the OpenBLAS
kernel that ran (threadpoolctl).
"""
import csv
import json
import math
import sys
import time

import numpy as np
from filterpy.kalman import KalmanFilter
from numba import njit

Q_JERK, BIAS_VAR, BIAS_TAU = 1e-4, 25.0, 60.0
R = [100.0, 100.0, 255.0, 0.01]
H = [np.array([[1.0, 0, 0, 0]]), np.array([[1.0, 0, 0, 0]]), np.array([[1.0, 0, 0, 1.0]]), np.array([[0, 0, 1.0, 0]])]
X0, P0 = [2001.0, 1.0, 0.01, 0.0], 10.0
SCALAR_BASELINES_UP_TO = 20001


def model(dt):
    F = np.eye(4)
    F[0, 1], F[0, 2], F[1, 2] = dt, dt * dt / 2, dt
    phi = math.exp(-dt / BIAS_TAU)
    F[3, 3] = phi
    Q = np.zeros((4, 4))
    Q[:3, :3] = Q_JERK * np.array([[dt**5 / 20, dt**4 / 8, dt**3 / 6], [dt**4 / 8, dt**3 / 3, dt**2 / 2], [dt**3 / 6, dt**2 / 2, dt]])
    Q[3, 3] = BIAS_VAR * (1 - phi * phi)
    return F, Q


def load(path):
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    t = np.array([float(r["t"]) for r in rows])
    z = np.array([[float(r[k]) for k in ("gps1", "gps2", "baro", "accel")] for r in rows])
    return t, z


def run_filterpy_scalar(t, z):
    kf = KalmanFilter(dim_x=4, dim_z=1)
    kf.x = np.array([X0]).T
    kf.P = np.eye(4) * P0
    F, Q = model(t[1] - t[0])
    Rs = [np.array([[r]]) for r in R]
    zs = [[np.array([[v]]) for v in row] for row in z]
    start = time.perf_counter()
    for k in range(len(t)):
        if k:
            kf.predict(F=F, Q=Q)
        for j in range(4):
            kf.update(zs[k][j], R=Rs[j], H=H[j])
    return (time.perf_counter() - start) / len(t), float(kf.x[0, 0])


def run_filterpy_vector(t, z):
    """One 4-vector update per step: H stacks the four rows, R is diagonal."""
    kf = KalmanFilter(dim_x=4, dim_z=4)
    kf.x = np.array([X0]).T
    kf.P = np.eye(4) * P0
    kf.F, kf.Q = model(t[1] - t[0])
    kf.H = np.vstack(H)
    kf.R = np.diag(R)
    zs = [row.reshape(4, 1) for row in z]
    start = time.perf_counter()
    for k in range(len(t)):
        if k:
            kf.predict()
        kf.update(zs[k])
    return (time.perf_counter() - start) / len(t), float(kf.x[0, 0])


def run_numpy(t, z):
    x = np.array(X0)
    P = np.eye(4) * P0
    F, Q = model(t[1] - t[0])
    Ht = [h[0] for h in H]
    I = np.eye(4)
    start = time.perf_counter()
    for k in range(len(t)):
        if k:
            x = F @ x
            P = F @ P @ F.T + Q
        for j in range(4):
            h = Ht[j]
            ph = P @ h
            s = h @ ph + R[j]
            kg = ph / s
            x = x + kg * (z[k, j] - h @ x)
            A = I - np.outer(kg, h)
            P = A @ P @ A.T + R[j] * np.outer(kg, kg)
            P = 0.5 * (P + P.T)
    return (time.perf_counter() - start) / len(t), float(x[0])


@njit
def numba_update(x, p, z, r, a, c, b, d, ph, k, bm, bh):
    """Joseph update for h = c·e_a + d·e_b on the upper triangle, mirrored."""
    for i in range(4):
        ph[i] = c * p[i, a] + d * p[i, b]
    s = c * ph[a] + d * ph[b] + r
    y = z - (c * x[a] + d * x[b])
    inv = 1.0 / s
    for i in range(4):
        k[i] = ph[i] * inv
        x[i] += k[i] * y
    for i in range(4):
        for j in range(4):
            bm[i, j] = p[i, j] - k[i] * ph[j]
    for i in range(4):
        bh[i] = c * bm[i, a] + d * bm[i, b]
    for i in range(4):
        for j in range(i, 4):
            v = bm[i, j] - bh[i] * k[j] + r * k[i] * k[j]
            p[i, j] = v
            p[j, i] = v


@njit
def numba_filter(z, x0, p0, dt, phi, q, r):
    x = x0.copy()
    p = p0.copy()
    ph, k, bh = np.empty(4), np.empty(4), np.empty(4)
    bm = np.empty((4, 4))
    h2 = 0.5 * dt * dt
    for n in range(z.shape[0]):
        if n:
            x[0] += dt * x[1] + h2 * x[2]
            x[1] += dt * x[2]
            x[3] *= phi
            for j in range(4):
                p[0, j] += dt * p[1, j] + h2 * p[2, j]
                p[1, j] += dt * p[2, j]
                p[3, j] *= phi
            for i in range(4):
                p[i, 0] += dt * p[i, 1] + h2 * p[i, 2]
                p[i, 1] += dt * p[i, 2]
                p[i, 3] *= phi
            for i in range(4):
                for j in range(4):
                    p[i, j] += q[i, j]
        numba_update(x, p, z[n, 0], r[0], 0, 1.0, 0, 0.0, ph, k, bm, bh)
        numba_update(x, p, z[n, 1], r[1], 0, 1.0, 0, 0.0, ph, k, bm, bh)
        numba_update(x, p, z[n, 2], r[2], 0, 1.0, 3, 1.0, ph, k, bm, bh)
        numba_update(x, p, z[n, 3], r[3], 2, 1.0, 2, 0.0, ph, k, bm, bh)
    return x


def run_numba(t, z, repeats=5):
    F, Q = model(t[1] - t[0])
    dt, phi = float(t[1] - t[0]), float(F[3, 3])
    args = (np.ascontiguousarray(z), np.array(X0), np.eye(4) * P0, dt, phi, Q, np.array(R))
    numba_filter(args[0][:2], *args[1:])  # compile outside the timing
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        x = numba_filter(*args)
        best = min(best, time.perf_counter() - start)
    return best / len(t), float(x[0])


def blas_info():
    try:
        from threadpoolctl import threadpool_info
        return [{k: v for k, v in i.items() if k in ("internal_api", "version", "architecture", "num_threads", "threading_layer")}
                for i in threadpool_info()]
    except ImportError:
        return []


def main(paths):
    import numba
    import os
    out = {"blas": blas_info(), "numba": numba.__version__,
           "openblas_env": {k: os.environ.get(k) for k in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}, "streams": []}
    for p in paths:
        t, z = load(p)
        row = {"stream": p, "samples": len(t), "dt": float(t[1] - t[0])}
        fv, row["final_h_filterpy_vector"] = run_filterpy_vector(t, z)
        nb, row["final_h_numba"] = run_numba(t, z)
        row["filterpy_vector_ns_per_step"], row["numba_ns_per_step"] = fv * 1e9, nb * 1e9
        if len(t) <= SCALAR_BASELINES_UP_TO:
            fp, row["final_h_filterpy"] = run_filterpy_scalar(t, z)
            npl, row["final_h_numpy"] = run_numpy(t, z)
            row["filterpy_ns_per_step"], row["numpy_ns_per_step"] = fp * 1e9, npl * 1e9
        out["streams"].append(row)
    json.dump(out, sys.stdout, indent=2)


if __name__ == "__main__":
    main(sys.argv[1:])
