#!/usr/bin/env python3
"""NumPy peer of the tactical-FOG study: eqs. (7) and (9) on the paper's
six positions with the `tactical_fog` error budget.

Grid: latitude phi = 0, 9, ..., 81 deg (10 values) x initial azimuth
A = 0, 15, ..., 135 deg (10 values) = 100 cells, N trials per cell; the
study `peer/fog.toml` (what `peer/compare.py --study fog` runs gyrolat on).

Sensor: zero offset U0 = 20 deg/h, scale factor k = 1.3, white noise
0.01 deg/h per reading, and the tactical FOG: angle random walk
0.012 deg/rt-h, turn-on bias 0.5 deg/h, drift 0.02 deg/h per h, rate
random walk 0.01 deg/h/rt-h, bias instability 0.05 deg/h (a Gauss-Markov
bias of sigma = 0.05/0.6174 deg/h, correlation time 300 s), scale-factor
asymmetry 50 ppm, non-linearity 50 ppm, random scale factor 100 ppm per
run, g-sensitivity 0.1 deg/h/g. Schedule: positions 1..6 in order, 60 s
dwell, 10 s turns.

Per cell, as gyrolat does it (docs/errors.md): the mean readings from the
reading function (drift at each window's mid-time, g-sensitivity along
the axis, asymmetry and non-linearity of the scale factor), their exact
Gaussian covariance (white noise and ARW on the diagonal, turn-on bias,
the window averages of the rate random walk and of the Gauss-Markov bias
by their closed forms) and its Cholesky factor L, and dU/d eps_k, the
readings' derivative in the random scale factor (they are affine in it).
Per trial: U = mean + eps_k dU/d eps_k + L z, vectorised over the trials
(only the readings (7) and (9) use, and the normals they depend on), then
    eq7: A_hat   = atan2(2U4 - U1 - U3, U1 - U3)
    eq9: phi_hat = atan2(2U5 - U1 - U3, sqrt((2U4 - U1 - U3)^2 + (U1 - U3)^2))
Per cell and estimator: mean error and std (ddof=1), azimuth error wrapped
to (-pi, pi].

Usage: python3 peer/fog_numpy.py --trials N --seed S [--csv out.csv]
Prints one JSON line with the timing of the Monte Carlo loop only (one
thread: the BLAS thread variables are set to 1 before numpy is imported).
"""
import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import csv  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

U_EARTH = 7.2921150e-5                  # rad/s
DEG_PER_H = math.pi / 180.0 / 3600.0    # 1 deg/h in rad/s
DEG_PER_RT_H = math.pi / 180.0 / 60.0   # 1 deg/rt-h in rad/rt-s
DEG_H_PER_RT_H = DEG_PER_H / 60.0       # 1 deg/h/rt-h in rad/s/rt-s
DEG_H_PER_H = DEG_PER_H / 3600.0        # 1 deg/h per h in rad/s^2

K = 1.3
U0 = 20.0 * DEG_PER_H
NOISE = 0.01 * DEG_PER_H
ARW = 0.012 * DEG_PER_RT_H
TURN_ON = 0.5 * DEG_PER_H
DRIFT = 0.02 * DEG_H_PER_H
RRW = 0.01 * DEG_H_PER_RT_H
BIAS_INSTABILITY = 0.05 * DEG_PER_H
TAU_C = 300.0
ASYM = 50e-6
NONLIN = 50e-6
SF_RANDOM = 100e-6
G_SENS = 0.1 * DEG_PER_H

# Paper positions 1..6: (azimuth offset, elevation), degrees.
POSITIONS = [(0, 0), (90, 0), (180, 0), (270, 0), (0, 90), (0, -90)]
DWELL, TURN = 60.0, 10.0
START = np.arange(6) * (DWELL + TURN)
MID = START + 0.5 * DWELL
USED = [0, 2, 3, 4]                     # U1, U3, U4, U5

LATS_DEG = np.arange(0, 82, 9)          # 10 values
AZS_DEG = np.arange(0, 136, 15)         # 10 values
MAX_CHUNK = 1_000_000


def g1(h):
    return 1.0 if h < 1e-300 else -math.expm1(-h) / h


def g2(h):
    return 1.0 if h < 1e-300 else 2.0 * (h + math.expm1(-h)) / (h * h)


def gm_adev_ratio():
    """Peak of the Allan deviation of a unit Gauss-Markov process (~0.6174)."""
    f = lambda lh: g2(math.exp(lh)) - g1(math.exp(lh)) ** 2  # noqa: E731
    a, b = math.log(0.1), math.log(10.0)
    r = 0.5 * (math.sqrt(5.0) - 1.0)
    for _ in range(200):
        c, d = b - r * (b - a), a + r * (b - a)
        if f(c) > f(d):
            b = d
        else:
            a = c
    return math.sqrt(f(0.5 * (a + b)))


GM_SIGMA = BIAS_INSTABILITY / gm_adev_ratio()


def covariance():
    """Exact covariance of the six readings, (rad/s)^2 (input-referred terms times k)."""
    n = 6
    c = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            a, b = (START[i], DWELL), (START[j], DWELL)
            if i == j:
                rrw = a[0] + DWELL / 3.0
                gm = g2(DWELL / TAU_C)
            else:
                first, second = (a, b) if a[0] <= b[0] else (b, a)
                rrw = first[0] + 0.5 * DWELL
                gap = second[0] - (first[0] + DWELL)
                gm = g1(DWELL / TAU_C) ** 2 * math.exp(-gap / TAU_C)
            c[i, j] = K * K * (TURN_ON ** 2 + RRW ** 2 * rrw + GM_SIGMA ** 2 * gm)
        c[i, i] += NOISE ** 2 + (K * ARW) ** 2 / DWELL
    return c


def mean_readings(phi, az):
    """Mean readings and their derivative in the random scale factor."""
    omega = (U_EARTH * math.cos(phi), 0.0, U_EARTH * math.sin(phi))
    sa, ca = math.sin(az), math.cos(az)
    mean, dk = np.zeros(6), np.zeros(6)
    for i, (th, el) in enumerate(POSITIONS):
        th, el = math.radians(th), math.radians(el)
        dx, dy, dz = math.cos(el) * math.cos(th), math.cos(el) * math.sin(th), math.sin(el)
        n, u = dx * ca - dy * sa, dz
        rate = n * omega[0] + u * omega[2]
        sf = rate * (ASYM * 0.5 * np.sign(rate) + NONLIN * abs(rate) / U_EARTH + 1.0)
        bias = (DRIFT * MID[i] + G_SENS * u) * K
        mean[i] = bias + U0 + K * sf
        dk[i] = K * sf
    return mean, dk


def combine(acc, n_b, mean_b, m2_b):
    """Chan et al. pairwise combination of (count, mean, M2)."""
    n_a, mean_a, m2_a = acc
    n = n_a + n_b
    delta = mean_b - mean_a
    return (n, mean_a + delta * (n_b / n), m2_a + m2_b + delta * delta * (n_a * n_b / n))


def run_cell(rng, chol, phi, az, trials):
    mean, dk = mean_readings(phi, az)
    # The rows (7) and (9) read, and the normals they depend on.
    cols = max(USED) + 1
    lu = chol[USED, :cols]
    mu, du = mean[USED][:, None], dk[USED][:, None]
    acc7 = acc9 = (0, 0.0, 0.0)
    done = 0
    while done < trials:
        n = min(MAX_CHUNK, trials - done)
        z = rng.standard_normal((cols, n))
        eps = SF_RANDOM * rng.standard_normal(n)
        u1, u3, u4, u5 = mu + du * eps + lu @ z
        d13 = u1 - u3
        s13 = u1 + u3
        y7 = 2.0 * u4 - s13
        e7 = np.arctan2(y7, d13) - az
        e7 = np.pi - np.mod(np.pi - e7, 2.0 * np.pi)
        e9 = np.arctan2(2.0 * u5 - s13, np.sqrt(y7 * y7 + d13 * d13)) - phi
        m7, m9 = e7.mean(), e9.mean()
        acc7 = combine(acc7, n, m7, float(np.sum((e7 - m7) ** 2)))
        acc9 = combine(acc9, n, m9, float(np.sum((e9 - m9) ** 2)))
        done += n
    return [(float(m), math.sqrt(m2 / (k - 1))) for k, m, m2 in (acc7, acc9)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=400_000, help="trials per cell")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--csv", default=None, help="optional per-cell CSV output")
    args = ap.parse_args()
    if args.trials < 2:
        ap.error("--trials must be >= 2")
    rng = np.random.Generator(np.random.PCG64(args.seed))
    rows = []
    t0 = time.perf_counter()
    chol = np.linalg.cholesky(covariance())
    for lat in LATS_DEG:
        for az in AZS_DEG:
            r7, r9 = run_cell(rng, chol, math.radians(lat), math.radians(az), args.trials)
            rows.append((int(lat), int(az), r7, r9))
    mc_seconds = time.perf_counter() - t0
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["lat_deg", "az_deg", "estimator", "mean_rad", "std_rad"])
            for lat, az, r7, r9 in rows:
                for name, (m, s) in (("eq7", r7), ("eq9", r9)):
                    w.writerow([lat, az, name, repr(m), repr(s)])
    print(json.dumps({
        "trials_per_cell": args.trials,
        "cells": len(rows),
        "mc_seconds": mc_seconds,
        "trials_per_second": len(rows) * args.trials / mc_seconds,
        "numpy": np.__version__,
    }))


if __name__ == "__main__":
    main()
