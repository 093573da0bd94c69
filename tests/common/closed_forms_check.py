#!/usr/bin/env python3
"""Numerical check of the closed forms in closed_forms.rs.

Independent of the Rust crate: re-implements the estimators directly from the
readings, computes the first-order (delta-method) sigma from central finite
differences of the estimator with respect to the six readings, and compares
with the closed forms below (which mirror closed_forms.rs one-to-one).  For a
few points it also runs a small-noise Monte Carlo.  The least-squares
estimators are implemented with a generic numpy lstsq on the design matrix
[1, n_i] (not with the simplified combinations), so that the reduction
lsq6 == eq5/six_lat and lsq4 == eq7/eq9 is itself checked.

Run:  python3 tests/common/closed_forms_check.py      (exit status 0 == all ok)
"""
import math
import sys

import numpy as np

# ---------------------------------------------------------------- closed forms
S2 = math.sqrt(0.5)


def sigma_eq5(p, a):
    return S2 / math.cos(p)


def sigma_eq7(p, a):
    return S2 / math.cos(p) * math.sqrt(1 + 2 * math.cos(a) ** 2)


def sigma_eq8_supplied(p, a):
    c, s, ca = math.cos(p), math.sin(p), math.cos(a)
    return S2 * math.sqrt(3 * c * c + (s / ca) ** 2)


def sigma_eq9(p, a):
    c, s, sa = math.cos(p), math.sin(p), math.sin(a)
    return S2 * math.sqrt(1 + 2 * c * c + 2 * s * sa * (s * sa - c))


def sigma_eq8_eq7(p, a):
    return sigma_eq9(p, a)


def sigma_six_lat(p, a):
    return S2


def sigma_lsq6_az(p, a):
    return sigma_eq5(p, a)


def sigma_lsq6_lat(p, a):
    return sigma_six_lat(p, a)


def sigma_lsq4_az(p, a):
    return sigma_eq7(p, a)


def sigma_lsq4_lat(p, a):
    return sigma_eq9(p, a)


def corr_eq7_eq9(p, a):
    c, s, sa, ca = math.cos(p), math.sin(p), math.sin(a), math.cos(a)
    num = ca * (c - 2 * s * sa)
    den = math.sqrt((1 + 2 * ca * ca) * (1 + 2 * c * c + 2 * s * sa * (s * sa - c)))
    return num / den


def published_eq7(p, a):
    return S2 / math.cos(p) * math.sqrt(1 + 2 * math.cos(a) ** 2)


def published_eq9(p, a):
    c = math.cos(p)
    return S2 * math.sqrt((1 + 2 * c * c) / (1 - c * c * math.sin(a) ** 2))


# ---------------------------------------------------------------- physics
U0, K, UE = 3.0, 1.7, 0.8        # deliberately not 1, to test normalisation
KU = K * UE


def readings(p, a):
    h = KU * math.cos(p)
    v = KU * math.sin(p)
    return np.array([U0 + h * math.cos(a), U0 - h * math.sin(a),
                     U0 - h * math.cos(a), U0 + h * math.sin(a),
                     U0 + v, U0 - v])


def wrap(x):
    return (x + math.pi) % (2 * math.pi) - math.pi


def est_eq5(u, a_true=None):
    return math.atan2(u[3] - u[1], u[0] - u[2])


def est_eq7(u, a_true=None):
    return math.atan2(2 * u[3] - u[0] - u[2], u[0] - u[2])


def est_eq8_supplied(u, a_true):
    return math.atan((2 * u[4] - u[0] - u[2]) / (u[0] - u[2]) * math.cos(a_true))


def est_eq8_eq7(u, a_true=None):
    a = est_eq7(u)
    return math.atan((2 * u[4] - u[0] - u[2]) / (u[0] - u[2]) * math.cos(a))


def est_eq9(u, a_true=None):
    return math.atan2(2 * u[4] - u[0] - u[2],
                      math.hypot(2 * u[3] - u[0] - u[2], u[0] - u[2]))


def est_six_lat(u, a_true=None):
    return math.atan2(u[4] - u[5], math.hypot(u[3] - u[1], u[0] - u[2]))


# axis directions in the instrument frame (x = initial axis, y = axis after +90 deg, z = up)
NDIR = np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


def lsq_w(u, idx):
    X = np.hstack([np.ones((len(idx), 1)), NDIR[idx]])
    sol, *_ = np.linalg.lstsq(X, u[idx], rcond=None)
    return sol[1:]


def az_from_w(w):
    # w_x = kU cos(phi) cos A, w_y = -kU cos(phi) sin A
    return math.atan2(-w[1], w[0])


def lat_from_w(w):
    return math.atan2(w[2], math.hypot(w[0], w[1]))


IDX6 = [0, 1, 2, 3, 4, 5]
IDX4 = [0, 2, 3, 4]


def est_lsq6_az(u, a_true=None):
    return az_from_w(lsq_w(u, IDX6))


def est_lsq6_lat(u, a_true=None):
    return lat_from_w(lsq_w(u, IDX6))


def est_lsq4_az(u, a_true=None):
    return az_from_w(lsq_w(u, IDX4))


def est_lsq4_lat(u, a_true=None):
    return lat_from_w(lsq_w(u, IDX4))


CASES = [
    # name, estimator, closed form, is_azimuth
    ("sigma_eq5", est_eq5, sigma_eq5, True),
    ("sigma_eq7", est_eq7, sigma_eq7, True),
    ("sigma_eq8_supplied", est_eq8_supplied, sigma_eq8_supplied, False),
    ("sigma_eq8_eq7", est_eq8_eq7, sigma_eq8_eq7, False),
    ("sigma_eq9", est_eq9, sigma_eq9, False),
    ("sigma_six_lat", est_six_lat, sigma_six_lat, False),
    ("sigma_lsq6_az", est_lsq6_az, sigma_lsq6_az, True),
    ("sigma_lsq6_lat", est_lsq6_lat, sigma_lsq6_lat, False),
    ("sigma_lsq4_az", est_lsq4_az, sigma_lsq4_az, True),
    ("sigma_lsq4_lat", est_lsq4_lat, sigma_lsq4_lat, False),
]


def grad(est, p, a, h=1e-6):
    u = readings(p, a)
    g = np.zeros(6)
    for i in range(6):
        up, um = u.copy(), u.copy()
        up[i] += h
        um[i] -= h
        g[i] = wrap(est(up, a) - est(um, a)) / (2 * h)
    return g


def fd_sigma(est, p, a):
    # sigma_est = sigma * |grad|; normalised by sigma/(kU)
    return float(np.linalg.norm(grad(est, p, a)) * KU)


def fd_corr(p, a):
    g7, g9 = grad(est_eq7, p, a), grad(est_eq9, p, a)
    return float(g7 @ g9 / (np.linalg.norm(g7) * np.linalg.norm(g9)))


def check_estimators_unbiased(p, a):
    u = readings(p, a)
    for name, est, _, is_az in CASES:
        truth = a if is_az else p
        v = est(u, a)
        assert abs(wrap(v - truth)) < 1e-12, (name, p, a, v, truth)


def main():
    ok = True
    rng = np.random.default_rng(12345)
    # --- finite-difference check on a random grid (avoid cos(phi)=0 and cos(A)=0 singularities)
    worst = 0.0
    n = 0
    for _ in range(400):
        p = rng.uniform(-1.45, 1.45)
        a = rng.uniform(-math.pi, math.pi)
        if abs(math.cos(a)) < 0.05:
            continue
        check_estimators_unbiased(p, a)
        for name, est, cf, _ in CASES:
            f, c = fd_sigma(est, p, a), cf(p, a)
            rel = abs(f - c) / c
            worst = max(worst, rel)
            n += 1
            if rel > 1e-6:
                ok = False
                print(f"FD MISMATCH {name} phi={p} A={a}: fd={f} closed={c}")
        fc, cc = fd_corr(p, a), corr_eq7_eq9(p, a)
        if abs(fc - cc) > 1e-6:
            ok = False
            print(f"FD MISMATCH corr phi={p} A={a}: fd={fc} closed={cc}")
    print(f"finite differences: {n} comparisons, worst relative error {worst:.2e}")

    # --- table points
    pts = [(45.0, 30.0), (-20.0, 135.0), (70.0, -100.0)]
    print("\nvalues at table points (closed form | finite difference):")
    for pd, ad in pts:
        p, a = math.radians(pd), math.radians(ad)
        print(f"  phi={pd:6.1f} A={ad:7.1f}")
        for name, est, cf, _ in CASES:
            print(f"    {name:20s} {cf(p, a):.12f} | {fd_sigma(est, p, a):.12f}")
        print(f"    {'corr_eq7_eq9':20s} {corr_eq7_eq9(p, a):.12f} | {fd_corr(p, a):.12f}")
        print(f"    {'published_eq7':20s} {published_eq7(p, a):.12f}")
        print(f"    {'published_eq9':20s} {published_eq9(p, a):.12f}")

    # --- small-noise Monte Carlo at the table points
    print("\nMonte Carlo (sigma = 1e-4 kU, N = 40000):")
    N = 40000
    sig = 1e-4 * KU
    for pd, ad in pts:
        p, a = math.radians(pd), math.radians(ad)
        u = readings(p, a)
        noise = rng.normal(0.0, sig, size=(N, 6))
        samples = {name: np.empty(N) for name, *_ in CASES}
        for j in range(N):
            uj = u + noise[j]
            for name, est, _, is_az in CASES:
                truth = a if is_az else p
                samples[name][j] = wrap(est(uj, a) - truth)
        # relative standard error of a sample std is ~ 1/sqrt(2N) = 0.35 %
        for name, est, cf, _ in CASES:
            mc = float(np.std(samples[name])) * KU / sig
            rel = abs(mc - cf(p, a)) / cf(p, a)
            flag = "" if rel < 0.02 else "   <-- MISMATCH"
            if rel >= 0.02:
                ok = False
            print(f"  ({pd:5.1f},{ad:6.1f}) {name:20s} mc={mc:.5f} closed={cf(p, a):.5f} rel={rel:.4f}{flag}")
        rc = float(np.corrcoef(samples["sigma_eq7"], samples["sigma_eq9"])[0, 1])
        cc = corr_eq7_eq9(p, a)
        flag = "" if abs(rc - cc) < 0.02 else "   <-- MISMATCH"
        if abs(rc - cc) >= 0.02:
            ok = False
        print(f"  ({pd:5.1f},{ad:6.1f}) {'corr_eq7_eq9':20s} mc={rc:.5f} closed={cc:.5f}{flag}")

    print("\nALL OK" if ok else "\nFAILURES")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
