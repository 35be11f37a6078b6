#!/usr/bin/env python3
"""The whole `altfuse simulate` job against the same job in Python: filter, smooth, metrics and the
27-column CSV, on the same stream. Prints JSON with both wall times and how far the answers are
apart.

* altfuse: `altfuse simulate --params PARAMS --out CSV` as a user runs it, timed from outside (the
  process start, reading the parameters, generating the stream, filtering, smoothing, the metrics
  and writing the CSV), the median of 5 runs.
* Python: the stream's inputs (t, the truth, the four sensors and the baro pressure) come from
  STREAM (that run's own CSV), read before the clock starts, so the Python job is not charged for
  generating them. Timed: filterpy's KalmanFilter over every sample with one 4-vector update
  per step (H 4×4, R diagonal), each posterior kept; filterpy's `rts_smoother`; the same metrics as
  `simulation::metrics` (RMSEs overall and after settling, mean NIS per sensor, NEES, convergence
  time, largest error after settling, final σ_h); the same 27 columns written by pandas' `to_csv`.
  The best of 2 runs.

The per-sensor NIS of one 4-vector update is the sequential scalar updates' NIS: with
S = L D Lᵀ (L unit lower triangular), e = L⁻¹y holds each measurement's innovation given the ones
before it and D its variance, so NIS_j = e_j² / D_j (computed for all samples at once).

Usage: simulate_job.py ALTFUSE PARAMS.json STREAM.csv OUT_DIR
Run it with OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE unset (the Makefile does).
"""
import json
import math
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
from filterpy.kalman import KalmanFilter

sys.path.insert(0, str(Path(__file__).resolve().parent))
from baselines import H, P0, R, X0, blas_info, model  # noqa: E402

SETTLE, BAND = 50.0, 3.0
COLUMNS = ["t", "h_true", "v_true", "a_true", "b_true", "gps1", "gps2", "baro", "accel", "h", "v", "a", "b",
           "p_hh", "p_vv", "p_aa", "p_bb", "baro_pressure", "h_smooth", "v_smooth", "a_smooth", "b_smooth",
           "p_hh_smooth", "nis_gps1", "nis_gps2", "nis_baro", "nis_accel"]


def sequential_nis(y, S):
    """NIS of each measurement given the ones before it: S = L D Lᵀ, e = L⁻¹ y, e²/D (batched)."""
    n = S.shape[0]
    L = np.zeros_like(S)
    D = np.zeros((n, 4))
    for j in range(4):
        D[:, j] = S[:, j, j] - np.einsum("nk,nk,nk->n", L[:, j, :j], L[:, j, :j], D[:, :j])
        L[:, j, j] = 1.0
        for i in range(j + 1, 4):
            L[:, i, j] = (S[:, i, j] - np.einsum("nk,nk,nk->n", L[:, i, :j], L[:, j, :j], D[:, :j])) / D[:, j]
    e = np.zeros((n, 4))
    for j in range(4):
        e[:, j] = y[:, j] - np.einsum("nk,nk->n", L[:, j, :j], e[:, :j])
    return e * e / D


def rmse(err, late):
    return {"overall": float(np.sqrt(np.mean(err * err))), "afterSettle": float(np.sqrt(np.mean(err[late] ** 2)))}


def python_job(s, out_csv):
    t, z = s["t"].to_numpy(), s[["gps1", "gps2", "baro", "accel"]].to_numpy()
    truth = s[["h_true", "v_true", "a_true", "b_true"]].to_numpy()
    n = len(t)
    kf = KalmanFilter(dim_x=4, dim_z=4)
    kf.x = np.array([X0]).T
    kf.P = np.eye(4) * P0
    kf.F, kf.Q = model(t[1] - t[0])
    kf.H = np.vstack(H)
    kf.R = np.diag(R)
    xs, Ps = np.empty((n, 4)), np.empty((n, 4, 4))
    ys, Ss = np.empty((n, 4)), np.empty((n, 4, 4))
    for k in range(n):
        if k:
            kf.predict()
        kf.update(z[k].reshape(4, 1))
        xs[k], Ps[k], ys[k], Ss[k] = kf.x[:, 0], kf.P, kf.y[:, 0], kf.S
    xsm, Psm, _, _ = kf.rts_smoother(xs, Ps)
    nis = sequential_nis(ys, Ss)
    # The metrics of simulation::metrics.
    late = t >= SETTLE
    h = truth[:, 0]
    err = xs[:, 0] - h
    e = xs - truth
    nees = np.einsum("ni,ni->n", e, np.linalg.solve(Ps, e[:, :, None])[:, :, 0])
    outside = np.nonzero(np.abs(err) >= BAND)[0]
    conv = None if (len(outside) and outside[-1] == n - 1) else float(t[outside[-1] + 1] if len(outside) else t[0])
    metrics = {
        "samples": n,
        "rmse": {"estimate": rmse(err, late), "smoothed": rmse(xsm[:, 0] - h, late), "gps1": rmse(z[:, 0] - h, late),
                 "gps2": rmse(z[:, 1] - h, late), "baro": rmse(z[:, 2] - h, late),
                 "gpsMean": rmse(0.5 * (z[:, 0] + z[:, 1]) - h, late)},
        "meanNis": dict(zip(["gps1", "gps2", "baro", "accel"], map(float, nis.mean(axis=0)))),
        "convergenceTime": conv,
        "maxAbsErrorAfterSettle": float(np.abs(err[late]).max()),
        "meanNees": float(nees.mean()),
        "meanNeesAfterSettle": float(nees[late].mean()),
        "finalSigmaH": math.sqrt(Ps[-1, 0, 0]),
    }
    cols = {c: s[c].to_numpy() for c in ["t", "h_true", "v_true", "a_true", "b_true", "gps1", "gps2", "baro", "accel"]}
    cols.update(zip(["h", "v", "a", "b"], xs.T))
    cols.update(zip(["p_hh", "p_vv", "p_aa", "p_bb"], np.diagonal(Ps, axis1=1, axis2=2).T))
    cols["baro_pressure"] = s["baro_pressure"].to_numpy()
    cols.update(zip(["h_smooth", "v_smooth", "a_smooth", "b_smooth"], xsm.T))
    cols["p_hh_smooth"] = Psm[:, 0, 0]
    cols.update(zip(["nis_gps1", "nis_gps2", "nis_baro", "nis_accel"], nis.T))
    pd.DataFrame(cols, columns=COLUMNS).to_csv(out_csv, index=False)
    return metrics


def main(altfuse, params, stream, out_dir):
    out_dir = Path(out_dir)
    a_csv, p_csv = out_dir / "simulate_job_altfuse.csv", out_dir / "simulate_job_python.csv"
    runs = []
    for _ in range(5):
        start = time.perf_counter()
        subprocess.run([altfuse, "simulate", "--params", params, "--out", str(a_csv), "--summary", "/dev/null"],
                       check=True, capture_output=True)
        runs.append(time.perf_counter() - start)
    s = pd.read_csv(stream)
    best, metrics = math.inf, None
    for _ in range(2):
        start = time.perf_counter()
        metrics = python_job(s, p_csv)
        best = min(best, time.perf_counter() - start)
    # Same answers: the two CSVs, column by column (read after the timing).
    a, p = pd.read_csv(a_csv), pd.read_csv(p_csv)
    assert list(a.columns) == COLUMNS and list(p.columns) == COLUMNS, (list(a.columns), list(p.columns))
    diff = {c: float(np.max(np.abs(a[c] - p[c]) / np.maximum(np.abs(a[c]), 1.0))) for c in COLUMNS}
    json.dump({"samples": len(s), "altfuse_s": statistics.median(runs), "altfuse_runs_s": runs, "python_s": best,
               "csv_bytes": a_csv.stat().st_size, "max_rel_diff": diff, "python_metrics": metrics, "blas": blas_info()},
              sys.stdout, indent=2)


if __name__ == "__main__":
    main(*sys.argv[1:])
