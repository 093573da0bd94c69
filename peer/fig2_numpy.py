#!/usr/bin/env python3
"""NumPy peer implementation of the Fig. 2 Monte Carlo workload.

Grid: latitude phi = 0..85 deg (86 values) x initial azimuth A in
{0,15,...,90} deg (7 values) = 602 cells, N trials per cell.

Per trial, four independent readings of one angular-rate sensor:
    U1 = U0 + kU cos(phi) cos(A) + sigma z1
    U3 = U0 - kU cos(phi) cos(A) + sigma z3
    U4 = U0 + kU cos(phi) sin(A) + sigma z4
    U5 = U0 + kU sin(phi)        + sigma z5
Estimators:
    eq7: A_hat   = atan2(2U4 - U1 - U3, U1 - U3)
    eq9: phi_hat = atan2(2U5 - U1 - U3, sqrt((2U4 - U1 - U3)^2 + (U1 - U3)^2))
Per cell and estimator: mean error, std (ddof=1) of the error (azimuth
error wrapped to (-pi, pi]) and std normalised by sigma/(kU).

Usage: python3 peer/fig2_numpy.py --trials N --seed S [--csv out.csv]
Prints one JSON line with the timing of the Monte Carlo loop only.
"""
import os

# Single thread, set before numpy is imported.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import csv  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

# Constants
U_EARTH = 7.2921150e-5                  # rad/s
K = 1.3
DEG_PER_H = math.pi / 180.0 / 3600.0    # 1 deg/h in rad/s
U0 = 50.0 * DEG_PER_H                   # sensor bias, rad/s
KU = K * U_EARTH
SIGMA = 1e-3 * KU
NORM = SIGMA / KU                       # normalisation for std

LATS_DEG = np.arange(0, 86)                          # 86 values
AZS_DEG = np.array([0, 15, 30, 45, 60, 75, 90])      # 7 values
MAX_CHUNK = 1_000_000


def wrap_pi(x):
    """Wrap angles to (-pi, pi]."""
    return np.pi - np.mod(np.pi - x, 2.0 * np.pi)


def combine(acc, n_b, mean_b, m2_b):
    """Chan et al. pairwise combination of (count, mean, M2)."""
    n_a, mean_a, m2_a = acc
    n = n_a + n_b
    delta = mean_b - mean_a
    mean = mean_a + delta * (n_b / n)
    m2 = m2_a + m2_b + delta * delta * (n_a * n_b / n)
    return (n, mean, m2)


def run_cell(rng, phi, az, trials):
    """Monte Carlo for one (phi, A) cell; returns stats for eq7 and eq9."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    ca, sa = math.cos(az), math.sin(az)
    m1 = U0 + KU * cphi * ca
    m3 = U0 - KU * cphi * ca
    m4 = U0 + KU * cphi * sa
    m5 = U0 + KU * sphi

    acc7 = (0, 0.0, 0.0)
    acc9 = (0, 0.0, 0.0)
    done = 0
    while done < trials:
        n = min(MAX_CHUNK, trials - done)
        z = rng.standard_normal((4, n))
        u1 = m1 + SIGMA * z[0]
        u3 = m3 + SIGMA * z[1]
        u4 = m4 + SIGMA * z[2]
        u5 = m5 + SIGMA * z[3]

        d13 = u1 - u3
        s134 = u1 + u3
        y7 = 2.0 * u4 - s134
        a_hat = np.arctan2(y7, d13)
        phi_hat = np.arctan2(2.0 * u5 - s134, np.sqrt(y7 * y7 + d13 * d13))

        e7 = wrap_pi(a_hat - az)
        e9 = phi_hat - phi

        mean7 = e7.mean()
        mean9 = e9.mean()
        acc7 = combine(acc7, n, mean7, float(np.sum((e7 - mean7) ** 2)))
        acc9 = combine(acc9, n, mean9, float(np.sum((e9 - mean9) ** 2)))
        done += n

    out = []
    for n_tot, mean, m2 in (acc7, acc9):
        std = math.sqrt(m2 / (n_tot - 1)) if n_tot > 1 else float("nan")
        out.append((float(mean), std, std / NORM))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=100_000,
                    help="trials per cell (default 100000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--csv", default=None, help="optional per-cell CSV output")
    args = ap.parse_args()
    if args.trials < 2:
        ap.error("--trials must be >= 2")

    rng = np.random.Generator(np.random.PCG64(args.seed))
    lats = np.deg2rad(LATS_DEG.astype(float))
    azs = np.deg2rad(AZS_DEG.astype(float))

    rows = []
    t0 = time.perf_counter()
    for i, phi in enumerate(lats):
        for j, az in enumerate(azs):
            (r7, r9) = run_cell(rng, float(phi), float(az), args.trials)
            rows.append((i, j, r7, r9))
    mc_seconds = time.perf_counter() - t0

    cells = len(lats) * len(azs)
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["lat_deg", "az_deg", "estimator", "mean", "std", "std_norm"])
            for i, j, r7, r9 in rows:
                for name, (mean, std, stdn) in (("eq7", r7), ("eq9", r9)):
                    w.writerow([int(LATS_DEG[i]), int(AZS_DEG[j]), name,
                                repr(mean), repr(std), repr(stdn)])

    print(json.dumps({
        "trials_per_cell": args.trials,
        "cells": cells,
        "mc_seconds": mc_seconds,
        "trials_per_second": cells * args.trials / mc_seconds,
        "numpy": np.__version__,
    }))


if __name__ == "__main__":
    main()
