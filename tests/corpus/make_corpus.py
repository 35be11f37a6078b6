#!/usr/bin/env python3
"""Writes the malformed-input corpus in tests/corpus/bad/ (committed; rerun to regenerate).
Each file is something a real user may hand to `altfuse fuse` or drop on the page."""
import os
import random

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "bad")
os.makedirs(HERE, exist_ok=True)
GOOD_HEADER = "time_s,gps_alt,baro_pressure_pa,acc_z\n"


def good_rows(n=60, t0=0.0, dt=0.1):
    return "".join(f"{t0 + k * dt:.2f},{250 + 0.1 * k:.3f},{99000 - 1.2 * k:.1f},{-9.80 + 0.01 * (k % 3):.3f}\n" for k in range(n))


def write(name, data):
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(os.path.join(HERE, name), mode, **({} if mode == "wb" else {"newline": ""})) as f:
        f.write(data)


rnd = random.Random(7)
write("01_empty.csv", b"")
write("02_header_only.csv", GOOD_HEADER)
write("03_binary_garbage.csv", bytes(rnd.randrange(256) for _ in range(4096)))
write("04_ulog_given_as_csv.csv", b"ULog\x01\x12\x35" + bytes(rnd.randrange(256) for _ in range(2000)))
write("05_dataflash.bin", bytes([0xA3, 0x95, 0x80]) + bytes(rnd.randrange(256) for _ in range(2000)))
write("06_utf8_bom.csv", ("\ufeff" + GOOD_HEADER + good_rows()).encode("utf-8"))
write("07_utf16.csv", b"\xff\xfe" + (GOOD_HEADER + good_rows()).encode("utf-16-le"))
write("08_semicolons.csv", (GOOD_HEADER + good_rows()).replace(",", ";"))
write("09_decimal_commas.csv", (GOOD_HEADER + good_rows()).replace(",", ";").replace(".", ","))
write("10_quoted_fields.csv", '"time_s","gps_alt","baro_pressure_pa","acc_z"\n' + "".join(f'"{k * 0.1:.1f}","{250 + k}","{99000 - k}","-9.8"\n' for k in range(60)))
write("11_nan_inf_huge.csv", GOOD_HEADER + good_rows(20) + "2.0,NaN,99000,-9.8\n2.1,inf,99000,-9.8\n2.2,1e308,99000,-9.8\n2.3,250,-inf,-9.8\n" + good_rows(20, 2.4))
write("12_no_altitude_columns.csv", "time_s,acc_z\n" + "".join(f"{k * 0.1:.1f},-9.8\n" for k in range(60)))
write("13_duplicated_columns.csv", "time_s,gps_alt,gps_alt,baro_pressure_pa\n" + "".join(f"{k * 0.1:.1f},{250 + k},{251 + k},99000\n" for k in range(60)))
write("14_time_backwards.csv", GOOD_HEADER + good_rows(30) + "1.0,250,99000,-9.8\n" + good_rows(30, 3.0))
write("15_time_repeats.csv", GOOD_HEADER + good_rows(30) + good_rows(30))
write("16_time_jumps_hours.csv", GOOD_HEADER + good_rows(30) + good_rows(30, 7200.0))
write("17_truncated_last_line.csv", GOOD_HEADER + good_rows(60) + "6.0,25")
write("18_very_long_line.csv", GOOD_HEADER + good_rows(10) + "1.0," + "9" * 1_000_000 + ",99000,-9.8\n" + good_rows(10, 1.1))
write("19_thousands_of_columns.csv", ",".join(["time_s", "gps_alt"] + [f"c{i}" for i in range(3000)]) + "\n" + "".join(",".join([f"{k * 0.1:.1f}", f"{250 + k}"] + ["0"] * 3000) + "\n" for k in range(30)))
write("20_mixed_line_endings.csv", GOOD_HEADER.replace("\n", "\r\n") + "".join(r.rstrip("\n") + ["\n", "\r\n", "\r"][i % 3] for i, r in enumerate(good_rows().splitlines(True))))
write("21_no_height_sensor_px4_sensor_combined_0.csv", "timestamp,accelerometer_m_s2[0],accelerometer_m_s2[1],accelerometer_m_s2[2]\n" + "".join(f"{1000000 + k * 5000},0,0,-9.8\n" for k in range(400)))
write("22_gps_never_fixes_vehicle_gps_position_0.csv", "timestamp,alt,epv,fix_type\n" + "".join(f"{1000000 + k * 200000},0,99,0\n" for k in range(100)))
write("23_px4_text_in_number_vehicle_air_data_0.csv", "timestamp,baro_alt_meter,baro_temp_celcius,baro_pressure_pa\n" + "".join(f"{1000000 + k * 20000},150,30,{'abc' if k == 17 else 99000}\n" for k in range(100)))
write("24_only_time_column.csv", "time_s\n" + "".join(f"{k * 0.1:.1f}\n" for k in range(60)))
write("25_negative_pressure.csv", GOOD_HEADER + "".join(f"{k * 0.1:.1f},250,-5,-9.8\n" for k in range(60)))
write("26_html_in_header.csv", 'time_s,<script>alert(1)</script>,<img src=x onerror=alert(2)>\n' + "".join(f"{k * 0.1:.1f},250,1\n" for k in range(60)))
write("27_whitespace_only.csv", "   \n\n\t\n  \n")
write("28_single_row.csv", GOOD_HEADER + good_rows(1))
write("29_tab_separated.csv", (GOOD_HEADER + good_rows()).replace(",", "\t"))
write("30_readme_given.md", "# Not a log\n\nJust notes.\n")
write("31_ragged_rows.csv", GOOD_HEADER + good_rows(20) + "2.0,250\n2.1,250,99000,-9.8,7,8\n" + good_rows(20, 2.2))
write("32_all_empty_cells.csv", GOOD_HEADER + "".join(f"{k * 0.1:.1f},,,\n" for k in range(60)))
write("33_utf16_be.csv", b"\xfe\xff" + (GOOD_HEADER + good_rows()).encode("utf-16-be"))
# Decimal commas with one decimal point among them (line 42): ambiguous, refused at that cell.
rows = (GOOD_HEADER + good_rows()).replace(",", ";").replace(".", ",").splitlines(True)
rows[41] = rows[41].replace("254,000", "254.000")
write("34_decimal_commas_one_point.csv", "".join(rows))
print(f"wrote {len(os.listdir(HERE))} files into {HERE}")
