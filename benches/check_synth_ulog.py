#!/usr/bin/env python3
"""Checks the synthetic ULog (benches/tools/synth_ulog.rs) with pyulog, PX4's own reader: the
file parses without corruption, each topic has the count its rate and the duration give, the
info and parameters are there, and the values agree with the flight written here again,
independently of the Rust code (src/logs/synthetic/flight.rs): the autopilot's height is the true
height to float precision, the GPS altitude is the truth plus noise of 1 m standard deviation,
the baro pressure is the ISA pressure of the baro altitude, the level specific force is −g.
Usage: check_synth_ulog.py FILE.ulg SECONDS   (exits 1 on the first failed check)"""
import math
import sys

import numpy as np
from pyulog import ULog

path, dur = sys.argv[1], float(sys.argv[2])
T0, MSL = 10_000_000, 250.0
failed = []


def check(what, ok):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failed.append(what)


def height(t):
    up = np.minimum(t / 120.0, 1.0)
    down = np.clip((dur - t) / 120.0, 0.0, 1.0)
    m = np.minimum(up, down)
    return 60.0 * m + 20.0 * np.sin(t / 90.0) * m


u = ULog(path)
check("pyulog reads it without corruption", not u.file_corruption)
d = {x.name: x.data for x in u.data_list}
for topic, hz in [("sensor_combined", 200), ("vehicle_air_data", 50), ("vehicle_attitude", 50),
                  ("vehicle_gps_position", 10), ("vehicle_local_position", 10), ("vehicle_global_position", 5)]:
    n = len(d.get(topic, {}).get("timestamp", []))
    check(f"{topic}: {n} messages = {hz} Hz × {dur:g} s", n == round(hz * dur))
check("info sys_name PX4, ver_hw PX4_FMU_V5", u.msg_info_dict.get("sys_name") == "PX4" and u.msg_info_dict.get("ver_hw") == "PX4_FMU_V5")
p = u.initial_parameters
check("parameters EKF2_HGT_MODE = 0, EKF2_BARO_NOISE = 3.5, EKF2_GPS_P_NOISE = 0.5",
      p.get("EKF2_HGT_MODE") == 0 and abs(p.get("EKF2_BARO_NOISE", 0) - 3.5) < 1e-6 and abs(p.get("EKF2_GPS_P_NOISE", 0) - 0.5) < 1e-6)
check("two logged messages (take-off, landing)", [m.message for m in u.logged_messages] == ["[commander] Takeoff detected", "[commander] Landing detected"])

lp = d["vehicle_local_position"]
t = (lp["timestamp"].astype(np.int64) - 1500 - T0) / 1e6
err = np.abs(-lp["z"] - height(t))
check(f"local z = −height(t) (max error {err.max():.2e} m)", err.max() < 1e-5)
check("local ref_alt = 250 m", np.all(lp["ref_alt"] == MSL))
gp = d["vehicle_global_position"]
t = (gp["timestamp"].astype(np.int64) - 1600 - T0) / 1e6
check("global alt = 250 m + height(t)", np.abs(gp["alt"] - MSL - height(t)).max() < 1e-3)

g = d["vehicle_gps_position"]
t = (g["timestamp"].astype(np.int64) - 1000 - T0) / 1e6
e = g["alt"] / 1000.0 - MSL - height(t)
check(f"GPS alt − truth: mean {e.mean():+.3f} m, sd {e.std():.3f} m (noise sd 1 m)", abs(e.mean()) < 0.05 and abs(e.std() - 1.0) < 0.05)
check("GPS fix_type 3, epv 1 m", np.all(g["fix_type"] == 3) and np.all(g["epv"] == 1.0))

b = d["vehicle_air_data"]
hb = b["baro_alt_meter"].astype(np.float64) - MSL
# ISA troposphere from the reference plane (293.15 K, 99 000 Pa at 0 m): p = P_b (1 − L h / T_b)^(g₀ M / (R L)).
L, g0, R = 0.0065, 9.80665, 287.05287
p_isa = 99_000.0 * (1 - L * hb / 293.15) ** (g0 / (R * L))
rel = np.abs(b["baro_pressure_pa"] / p_isa - 1)
check(f"baro pressure = ISA pressure of its altitude (max relative error {rel.max():.1e})", rel.max() < 1e-6)
t = (b["timestamp_sample"].astype(np.int64) - T0) / 1e6
e = hb - height(t)
check(f"baro alt − truth: sd {e.std():.2f} m (noise sd 0.5 m + 2 m slow drift)", 0.5 < e.std() < 2.0)

s = d["sensor_combined"]
fz = s["accelerometer_m_s2[2]"]
check(f"mean specific force z {fz.mean():.4f} m/s² = −g", abs(fz.mean() + 9.80665) < 0.01)
q = np.stack([d["vehicle_attitude"][f"q[{i}]"] for i in range(4)])
check("attitude quaternions of unit norm", np.abs(np.linalg.norm(q, axis=0) - 1).max() < 1e-5)
sys.exit(1 if failed else 0)
