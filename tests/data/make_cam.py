#!/usr/bin/env python3
"""Adds a camera-trigger table to the real ArduCopter 3.6.4 log of ../ap_copter364_fmuv5_forum42329,
as `mavlogdump.py --format csv --types CAM` writes one for ArduPilot 3.6
(`timestamp,TimeUS,GPSTime,GPSWeek,Lat,Lng,Alt,RelAlt,GPSAlt,Roll,Pitch,Yaw`).

The log has no camera. A trigger is put at every 20th POS row (POS is logged at 10 Hz: one
photo every 2 s) of both logged segments, and each CAM row carries what ArduPilot 3.6 logs in
`AP_Camera::log_picture` at that moment, copied from the rows of the same log:
  timestamp, TimeUS, Lat, Lng, Alt  <- that POS row (the AHRS position; POS.Alt is m AMSL)
  RelAlt                            <- POS.RelHomeAlt of that row
  GPSTime, GPSWeek, GPSAlt          <- the last GPS row at or before it (GMS, GWk, Alt)
  Roll, Pitch, Yaw                  <- the last AHR2 row at or before it
Deterministic (no randomness): run from tests/data, `python3 make_cam.py > ap_copter364_fmuv5_sample_CAM.csv`.
"""
import csv
import sys

SRC = "ap_copter364_fmuv5_forum42329/sample_"


def rows(ty):
    with open(SRC + ty + ".csv", newline="") as f:
        return list(csv.DictReader(f))


def last_at_or_before(table, t_us):
    best = None
    for r in table:
        if int(r["TimeUS"]) <= t_us:
            best = r
        else:
            break
    return best


pos, gps, ahr2 = rows("POS"), rows("GPS"), rows("AHR2")
out = csv.writer(sys.stdout, lineterminator="\n")
out.writerow("timestamp,TimeUS,GPSTime,GPSWeek,Lat,Lng,Alt,RelAlt,GPSAlt,Roll,Pitch,Yaw".split(","))
for i in range(0, len(pos), 20):
    p = pos[i]
    t = int(p["TimeUS"])
    g, a = last_at_or_before(gps, t), last_at_or_before(ahr2, t)
    if g is None or a is None:
        continue
    out.writerow([p["timestamp"], t, g["GMS"], g["GWk"], p["Lat"], p["Lng"], p["Alt"],
                  p["RelHomeAlt"], g["Alt"], a["Roll"], a["Pitch"], a["Yaw"]])
