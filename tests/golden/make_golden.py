#!/usr/bin/env python3
"""Independent reference for altfuse's filter and smoother: filterpy + numpy.

Reads measurement streams, runs filterpy's KalmanFilter (scalar updates, Joseph form) and
filterpy's rts_smoother on the same model, and writes the golden CSVs that
tests/golden_filter.rs compares against. Nothing here imports or calls altfuse's code.

Regenerate (from the project root):

    cargo run --release -- simulate --out /tmp/altfuse_full.csv
    python3 -m venv /tmp/gv && /tmp/gv/bin/pip install numpy filterpy
    /tmp/gv/bin/python tests/golden/make_golden.py /tmp/altfuse_full.csv

Case "paper": the paper preset (seed 1), every sample.
Case "irregular": the same measurements with rows dropped (so the step T varies: 0.1-0.3 s), a
random-walk bias and other tuning, and a rejected-by-gate-free run from another start.
"""
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np
from filterpy.kalman import KalmanFilter, rts_smoother

HERE = Path(__file__).resolve().parent


def model(dt, q, bias_var, bias_tau, bias_walk):
    F = np.eye(4)
    F[0, 1] = dt
    F[0, 2] = dt * dt / 2
    F[1, 2] = dt
    if bias_tau is None:
        phi, qb = 1.0, bias_walk * dt
    else:
        phi = math.exp(-dt / bias_tau)
        qb = bias_var * (1 - phi * phi)
    F[3, 3] = phi
    Q = np.zeros((4, 4))
    Q[:3, :3] = q * np.array([
        [dt**5 / 20, dt**4 / 8, dt**3 / 6],
        [dt**4 / 8, dt**3 / 3, dt**2 / 2],
        [dt**3 / 6, dt**2 / 2, dt],
    ])
    Q[3, 3] = qb
    return F, Q


def run(rows, p):
    f = p["filter"]
    kf = KalmanFilter(dim_x=4, dim_z=1)
    kf.x = np.array(f["x0"], dtype=float).reshape(4, 1)
    kf.P = np.diag(np.array(f["p0"], dtype=float))
    H = {
        "gps": np.array([[1.0, 0, 0, 0]]),
        "baro": np.array([[1.0 + f.get("baroScale", 0.0), 0, 0, 1.0]]),
        "accel": np.array([[0, 0, 1.0, 0]]),
    }
    xs, ps, Fs, Qs = [], [], [], []
    t_prev = None
    for r in rows:
        if t_prev is None:
            F, Q = np.eye(4), np.zeros((4, 4))
        else:
            F, Q = model(r["t"] - t_prev, f["jerkPsd"], f["biasVar"], f["biasTau"], f["biasWalkPsd"])
            kf.predict(F=F, Q=Q)
        t_prev = r["t"]
        for z, h, var in ((r["gps1"], "gps", f["gpsVar"][0]), (r["gps2"], "gps", f["gpsVar"][1]),
                          (r["baro"], "baro", f["baroVar"]), (r["accel"], "accel", f["accelVar"])):
            kf.update(np.array([[z]]), R=np.array([[var]]), H=H[h])
        xs.append(kf.x.copy())
        ps.append(kf.P.copy())
        Fs.append(F)
        Qs.append(Q)
    xs, ps = np.array(xs), np.array(ps)
    # filterpy's rts_smoother takes Fs[k], Qs[k] as the step from k to k+1; ours were stored
    # as the step into k, so shift them by one (the last entry is unused).
    Fs = np.array(Fs[1:] + [np.eye(4)])
    Qs = np.array(Qs[1:] + [np.zeros((4, 4))])
    xs_s, ps_s, _, _ = rts_smoother(xs, ps, Fs=Fs, Qs=Qs)
    return xs, ps, xs_s, ps_s


def write(name, rows, p, out):
    xs, ps, xs_s, ps_s = out
    with open(HERE / f"{name}_input.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t", "gps1", "gps2", "baro", "accel"])
        for r in rows:
            w.writerow([repr(r[k]) for k in ("t", "gps1", "gps2", "baro", "accel")])
    with open(HERE / f"{name}_params.json", "w") as fh:
        json.dump(p, fh, indent=2)
    with open(HERE / f"{name}_filterpy.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t", "h", "v", "a", "b", "p_hh", "p_vv", "p_aa", "p_bb",
                    "h_smooth", "v_smooth", "a_smooth", "b_smooth", "p_hh_smooth", "p_bb_smooth"])
        for k, r in enumerate(rows):
            x, P, xsm, Psm = xs[k, :, 0], ps[k], xs_s[k, :, 0], ps_s[k]
            w.writerow([repr(float(v)) for v in (
                r["t"], *x, P[0, 0], P[1, 1], P[2, 2], P[3, 3], *xsm, Psm[0, 0], Psm[3, 3])])


def main(path):
    with open(path) as fh:
        rows = [{k: float(v) for k, v in r.items() if k in ("t", "gps1", "gps2", "baro", "accel")}
                for r in csv.DictReader(fh)]
    paper = {"filter": {"gpsVar": [100.0, 100.0], "baroVar": 255.0, "accelVar": 0.01, "biasVar": 25.0,
                        "biasTau": 60.0, "biasWalkPsd": 2 * 25 / 60, "jerkPsd": 1e-4, "baroScale": 0.0,
                        "x0": [2001.0, 1.0, 0.01, 0.0], "p0": [10.0, 10.0, 10.0, 10.0]}}
    write("paper", rows, paper, run(rows, paper))
    irregular_rows = [r for k, r in enumerate(rows) if k % 7 != 3 and k % 11 != 5][:1200]
    irregular = {"filter": {"gpsVar": [80.0, 120.0], "baroVar": 300.0, "accelVar": 0.02, "biasVar": 25.0,
                            "biasTau": None, "biasWalkPsd": 0.5, "jerkPsd": 1e-2, "baroScale": 0.01,
                            "x0": [480.0, 0.0, 0.0, 0.0], "p0": [400.0, 4.0, 1.0, 25.0]}}
    write("irregular", irregular_rows, irregular, run(irregular_rows, irregular))


if __name__ == "__main__":
    main(sys.argv[1])
