#!/usr/bin/env python3
"""Plots build/tools/hand_eye_curves' CSV (stdin or a file) into docs/figures/hand_eye_error.png."""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1]) if len(sys.argv) > 1 else sys.stdin))
out = sys.argv[2] if len(sys.argv) > 2 else "docs/figures/hand_eye_error.png"
fig, ax = plt.subplots(1, 2, figsize=(10, 4))
for m in dict.fromkeys(r["method"] for r in rows):
    rr = [r for r in rows if r["method"] == m and float(r["noise_deg"]) > 0]
    x = [float(r["noise_deg"]) for r in rr]
    ax[0].plot(x, [float(r["rot_err_deg_median"]) for r in rr], "o-", label=m)
    ax[1].plot(x, [float(r["trans_err_mm_median"]) for r in rr], "o-", label=m)
ax[0].set_xlabel("target pose noise: rotation (deg), translation (mm)")
ax[0].set_ylabel("eMc rotation error, median (deg)")
ax[1].set_xlabel("target pose noise: rotation (deg), translation (mm)")
ax[1].set_ylabel("eMc translation error, median (mm)")
for a in ax:
    a.set_xscale("log")
    a.set_yscale("log")
    a.grid(True, which="both", alpha=0.3)
ax[0].legend()
fig.suptitle("Hand-eye calibration (OpenCV calibrateHandEye): 15 stations, 20 sets per level")
fig.tight_layout()
fig.savefig(out, dpi=90)
print(out)
