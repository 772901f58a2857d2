#!/usr/bin/env python3
"""numpy-vectorized baseline of servolab's batch evaluator (crates/servolab/src/design/batch.rs).

The same search as the criterion bench `batch_lead_zoh_g1_126/rms_and_peak_one_core`
(crates/servolab/benches/design.rs): 65 536 leads K (z + b)/(z + a) on the same lattice of
a in [-0.9, -0.3], b in [-0.98, -0.8], K in [0.002, 0.05], each run around ZOH(G1) over the
brief's 126-sample reference with the +-4 V clip, keeping the RMS error and the peak |v|.
Vectorized across candidates (one numpy array op per loop operation, looping over the 126
samples), in the loop's direct form (plant recurrence, e = r - y, controller recurrence), the
form servolab's batch kernel runs too.

Prints candidates per second (best of --repeat runs) and the RMS of the first candidates, which
agree with servolab's to rounding. Run: python3 tools/numpy_batch_baseline.py [--count N]
"""
import argparse
import json
import time

import numpy as np

T = 0.04


def reference():
    """The brief's 126-point cubic reference (`docs/domain.md`, "Reference trajectory")."""
    points = []
    for (ri, rf, tf) in [(0.0, 1000.0, 1.0), (1000.0, -1000.0, 2.0), (-1000.0, 0.0, 1.0), (0.0, 0.0, 1.0)]:
        n = int(round(tf / T))
        t = np.arange(n + 1) * T
        seg = ri + 3 * (rf - ri) / tf**2 * t**2 - 2 * (rf - ri) / tf**3 * t**3
        points.extend(seg if not points else seg[1:])
    return np.array(points)


def zoh_g1():
    """ZOH of 6450/(s(s+0.4)) in closed form: y(k) = a1 y(k-1) + a2 y(k-2) + b1 u(k-1) + b2 u(k-2)."""
    p = np.exp(-0.4 * T)
    g, c = 6450.0, 0.4
    b1 = g / c * (T - (1 - p) / c)
    b2 = g / c * ((1 - p) / c - p * T)
    return (1 + p, -p), (b1, b2)


def lattice(count):
    i = np.arange(count, dtype=np.float64)
    frac = lambda m: np.modf(i * m)[0]
    a = -0.9 + 0.6 * frac(0.61803398875)
    b = -0.98 + 0.18 * frac(0.75487766625)
    k = 0.002 + 0.048 * frac(0.56984029099)
    return a, b, k


def evaluate(a, b, k, r, plant, limit=4.0):
    (a1, a2), (b1, b2) = plant
    n = a.shape[0]
    y1 = np.zeros(n); y2 = np.zeros(n); u1 = np.zeros(n); u2 = np.zeros(n)
    e1 = np.zeros(n); v1 = np.zeros(n)
    sum_sq = np.zeros(n); peak = np.zeros(n)
    for rk in r:
        y = a1 * y1 + a2 * y2 + b1 * u1 + b2 * u2
        e = rk - y
        v = k * e + (k * b) * e1 - a * v1
        u = np.clip(v, -limit, limit)
        sum_sq += e * e
        np.maximum(peak, np.abs(v), out=peak)
        y2, y1 = y1, y
        u2, u1 = u1, u
        e1, v1 = e, v
    return np.sqrt(sum_sq / len(r)), peak


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--count", type=int, default=1 << 16)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    r = reference()
    assert len(r) == 126
    plant = zoh_g1()
    a, b, k = lattice(args.count)
    best = float("inf")
    for _ in range(args.repeat):
        start = time.perf_counter()
        rms, peak = evaluate(a, b, k, r, plant)
        best = min(best, time.perf_counter() - start)
    print(json.dumps({
        "numpy": np.__version__,
        "candidates": args.count,
        "seconds": best,
        "candidates_per_second": args.count / best,
        "first_rms_counts": rms[:3].tolist(),
        "first_peak_v": peak[:3].tolist(),
    }))


if __name__ == "__main__":
    main()
