#!/usr/bin/env python3
"""Make the example's "measured" curves from a crashsweep history, so that the truth is known.

The history comes from (the inputs calibrate_pulse.toml should recover):

    crashsweep run --config configs/paper.toml --case 1 --out out/truth \
        --set rails.force_scale=1.1 \
        --set 'rails.lower.force_kn=[0.0, 115.0, 190.0, 215.0, 700.0]' \
        --set vehicle.lower_rail_height_m=0.25

and this script resamples two channels at 5 kHz (not the model's 2 kHz), adds Gaussian noise
and a constant offset as an accelerometer or a film analysis would, and writes
pulse_decel_g.csv and pulse_pitch_deg.csv beside itself:

    python3 configs/examples/make_pulse.py out/truth/histories/case1.csv

Standard library only; the noise is seeded, so the files are reproducible.
"""
import csv
import random
import sys
from pathlib import Path

CURVES = [
    # channel, file, window (s from contact), noise sd, offset (the channel's unit)
    ("decel_g", "pulse_decel_g.csv", (-0.01, 0.16), 0.5, 0.3),
    ("pitch_deg", "pulse_pitch_deg.csv", (-0.01, 0.40), 0.15, -0.2),
]
RATE_HZ = 5000.0
SEED = 20261224


def interpolate(ts, vs, t):
    lo, hi = 0, len(ts) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ts[mid] <= t:
            lo = mid
        else:
            hi = mid
    s = (t - ts[lo]) / (ts[hi] - ts[lo])
    return vs[lo] + s * (vs[hi] - vs[lo])


def main():
    rows = list(csv.DictReader(open(sys.argv[1])))
    ts = [float(r["t_s"]) for r in rows]
    rng = random.Random(SEED)
    for channel, name, (t0, t1), sd, offset in CURVES:
        vs = [float(r[channel]) for r in rows]
        n = int(round((t1 - t0) * RATE_HZ)) + 1
        with open(Path(__file__).with_name(name), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["t_s", channel])
            for k in range(n):
                t = t0 + k / RATE_HZ
                v = interpolate(ts, vs, t) + offset + rng.gauss(0.0, sd)
                w.writerow([f"{t:.4f}", f"{v:.4f}"])


if __name__ == "__main__":
    main()
