"""Print a sweep summary.csv compactly: varied value(s), outcome, speeds (rad/s), peaks per critical (mm)."""

import csv
import sys

rows = list(csv.DictReader(open(sys.argv[1])))
cols = list(rows[0])
keys = cols[1:cols.index("outcome")]
peaks = [c for c in cols if c.startswith("peak_")]


def mm(s):
    return f"{float(s) * 1e3:.3f}" if s else "-"


print(*keys, "outcome", "final_rad_s", "captured(K@rad/s)", *(p[:-2] + "_mm" for p in peaks), "wall_s", sep="\t")
for r in rows:
    cap = f"{r['captured_index']}@{float(r['captured_speed_rad_s']):.1f}" if r["captured_speed_rad_s"] else "-"
    print(*(r[k] for k in keys), r["outcome"], f"{float(r['final_speed_rad_s']):.1f}", cap,
          *(mm(r[p]) for p in peaks), f"{float(r['wall_time_s']):.1f}", sep="\t")
