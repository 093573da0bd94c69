#!/usr/bin/env python3
"""Derivation and numerical check of the second-order bias formulas in second_order.rs.

Independent of the Rust crate: the estimators are re-implemented here from the
readings alone.

1. sympy, route A: Hessian of atan2(y, x) and atan2(z, hypot(x, y)) in the
   combinations x = U1-U3, y = 2U4-U1-U3, z = 2U5-U1-U3, contracted with their
   noise covariance C = M M^T sigma^2 (M derived here); simplified symbolically.
2. sympy, route B: Hessian of the full estimators with respect to the six
   readings (no use of x, y, z or C), trace evaluated at random (phi, A, U0, k > 0)
   in 30-digit arithmetic, compared with the closed forms. Also checks the
   general-covariance formula with a random dense 6x6 reading covariance.
3. numpy Monte Carlo: plain (sigma/(kU) = 1e-2, 1e7 trials per point, both
   hemispheres, all four azimuth quadrants, one k < 0), mean error compared with
   the closed form within 4 standard errors; antithetic pairs (sigma/(kU) = 1e-3),
   which cancel the first-order term exactly and give a ~0.1 % check.
4. Informational (never fails): where the expansion breaks down near the pole.

Run:  python3 tests/common/second_order_check.py      (exit status 0 == all ok)
"""
import math
import sys

import numpy as np
import sympy as sp

# ---------------------------------------------------------------- closed forms
# g = bias_rad / (sigma/(|k| U))^2, lat p and azimuth a in radians.


def g_eq7(p, a):
    return -math.sin(2 * a) / (2 * math.cos(p) ** 2)


def g_eq9(p, a):
    c, s = math.cos(p), math.sin(p)
    ca, sa = math.cos(a), math.sin(a)
    return (-0.5 * math.sin(2 * p) * ca * ca
            - 0.25 * (s / c) * (1 + 2 * ca * ca)
            - 0.5 * math.cos(2 * p) * sa)


# General reading covariance S (6x6, readings U1..U6), bias in radians.
M_XYZ = np.array([[1, 0, -1, 0, 0, 0],     # x = U1 - U3
                  [-1, 0, -1, 2, 0, 0],    # y = 2U4 - U1 - U3
                  [-1, 0, -1, 0, 2, 0]],   # z = 2U5 - U1 - U3
                 float)


def bias_eq7_general(p, a, S, ku):
    C = M_XYZ @ S @ M_XYZ.T
    s2a, c2a = math.sin(2 * a), math.cos(2 * a)
    return ((C[0, 0] - C[1, 1]) * s2a - 2 * C[0, 1] * c2a) / (8 * ku * ku * math.cos(p) ** 2)


def bias_eq9_general(p, a, S, ku):
    C = M_XYZ @ S @ M_XYZ.T
    c, s, t = math.cos(p), math.sin(p), math.tan(p)
    ca, sa = math.cos(a), math.sin(a)
    s2p, c2p = math.sin(2 * p), math.cos(2 * p)
    h = np.array([  # R^2 * Hessian of atan2(z, hypot(x, y)), R = 2kU
        [s2p * ca * ca - t * sa * sa, 0.5 * math.sin(2 * a) * (s2p + t), -c2p * ca],
        [0.0, s2p * sa * sa - t * ca * ca, -c2p * sa],
        [0.0, 0.0, -s2p]])
    h = h + np.triu(h, 1).T
    return float(np.sum(h * C)) / (8 * ku * ku)


# ---------------------------------------------------------------- sympy
def sympy_route_a():
    """Symbolic: 1/2 tr(H C) in (x, y, z); returns (g7, g9) as sympy expressions."""
    x, y, z = sp.symbols("x y z", real=True)
    R, c = sp.symbols("R c", positive=True)            # R = 2kU, c = cos(phi) > 0
    s, ca, sa = sp.symbols("s ca sa", real=True)       # sin(phi), cos(A), sin(A)
    M = sp.Matrix(M_XYZ.astype(int).tolist())
    C = M * M.T                                        # in units of sigma^2
    print("cov(x, y, z) / sigma^2 =", C.tolist())
    assert C == sp.Matrix([[2, 0, 0], [0, 6, 2], [0, 2, 6]])

    def half_tr(f, v, Cm):
        H = sp.hessian(f, v)
        return sp.Rational(1, 2) * sum(H[i, j] * Cm[i, j] for i in range(len(v)) for j in range(len(v)))

    b7 = half_tr(sp.atan2(y, x), (x, y), C[:2, :2])
    b9 = half_tr(sp.atan2(z, sp.sqrt(x ** 2 + y ** 2)), (x, y, z), C)
    sub = {x: R * c * ca, y: R * c * sa, z: R * s}

    def clean(e):
        e = sp.simplify(e.subs(sub))
        e = e.subs(sp.sqrt(R ** 2 * c ** 2 * ca ** 2 + R ** 2 * c ** 2 * sa ** 2), R * c)
        e = sp.simplify(e.subs(sa ** 2, 1 - ca ** 2).subs(s ** 2, 1 - c ** 2))
        return e

    # bias = sigma^2 * b; g = b * (kU)^2 = b * R^2 / 4
    g7 = sp.simplify(clean(b7) * R ** 2 / 4)
    g9 = sp.simplify(clean(b9) * R ** 2 / 4)
    print("sympy g7 =", g7)
    print("sympy g9 =", g9)
    # compare with the closed forms written with cos/sin of phi, A
    g7_cf = -(2 * sa * ca) / (2 * c ** 2)
    g9_cf = (-(2 * s * c) * ca ** 2 / 2 - (s / c) * (1 + 2 * ca ** 2) / 4
             - (c ** 2 - s ** 2) * sa / 2)
    d7 = sp.simplify((g7 - g7_cf).subs(s ** 2, 1 - c ** 2))
    d9 = sp.simplify(sp.expand(g9 - g9_cf).subs(s ** 2, 1 - c ** 2))
    print("closed form - sympy:", d7, ",", d9)
    return d7 == 0 and d9 == 0


def sympy_route_b(rng):
    """Full Hessian in U1..U6 (no x, y, z), evaluated numerically at 30 digits."""
    U = sp.symbols("U1:7", real=True)
    f7 = sp.atan2(2 * U[3] - U[0] - U[2], U[0] - U[2])
    f9 = sp.atan2(2 * U[4] - U[0] - U[2],
                  sp.sqrt((2 * U[3] - U[0] - U[2]) ** 2 + (U[0] - U[2]) ** 2))
    H7, H9 = sp.hessian(f7, U), sp.hessian(f9, U)
    H7f = sp.lambdify(U, H7, "mpmath")
    H9f = sp.lambdify(U, H9, "mpmath")
    import mpmath
    mpmath.mp.dps = 30
    ok, worst = True, 0.0
    for _ in range(200):
        p = rng.uniform(-1.4, 1.4)
        a = rng.uniform(-math.pi, math.pi)
        u0 = rng.uniform(-5, 5)
        k = rng.uniform(0.3, 3)          # k < 0 is covered by the Monte Carlo
        ue = rng.uniform(0.2, 2)
        ku = k * ue
        h, v = ku * math.cos(p), ku * math.sin(p)
        u = [u0 + h * math.cos(a), u0 - h * math.sin(a), u0 - h * math.cos(a),
             u0 + h * math.sin(a), u0 + v, u0 - v]
        A7 = mpmath.matrix(H7f(*u))
        A9 = mpmath.matrix(H9f(*u))
        t7 = float(sum(A7[i, i] for i in range(6)) / 2) * ku * ku
        t9 = float(sum(A9[i, i] for i in range(6)) / 2) * ku * ku
        for name, t, g in (("eq7", t7, g_eq7(p, a)), ("eq9", t9, g_eq9(p, a))):
            err = abs(t - g) / max(1.0, abs(g))
            worst = max(worst, err)
            if err > 1e-9:
                ok = False
                print(f"ROUTE B MISMATCH {name} phi={p} A={a} k={k}: hessian={t} closed={g}")
        # general covariance: random dense SPD reading covariance
        B = rng.normal(size=(6, 6))
        S = (B @ B.T) * 0.01
        Sm = mpmath.matrix(S.tolist())
        e7 = float(sum(A7[i, j] * Sm[i, j] for i in range(6) for j in range(6)) / 2)
        e9 = float(sum(A9[i, j] * Sm[i, j] for i in range(6) for j in range(6)) / 2)
        for name, e, gfun in (("eq7", e7, bias_eq7_general), ("eq9", e9, bias_eq9_general)):
            gval = gfun(p, a, S, abs(ku))
            err = abs(e - gval) / max(1e-3, abs(gval))
            worst = max(worst, err)
            if err > 1e-9:
                ok = False
                print(f"ROUTE B GENERAL MISMATCH {name} phi={p} A={a}: hessian={e} closed={gval}")
    print(f"route B: 200 random points x (trace + general cov), worst rel. error {worst:.1e}")
    return ok


# ---------------------------------------------------------------- Monte Carlo
U0, UE = 3.0, 0.8                 # deliberately not 0 / 1, to test normalisation


def ideal_readings(p, a, k):
    h, v = k * UE * math.cos(p), k * UE * math.sin(p)
    return np.array([U0 + h * math.cos(a), U0 - h * math.sin(a),
                     U0 - h * math.cos(a), U0 + h * math.sin(a),
                     U0 + v, U0 - v])


def wrap(e):
    """Wrap to (-pi, pi]."""
    return np.pi - np.mod(np.pi - e, 2 * np.pi)


def est_eq7(u, k):
    sg = math.copysign(1.0, k)
    return np.arctan2(sg * (2 * u[:, 3] - u[:, 0] - u[:, 2]), sg * (u[:, 0] - u[:, 2]))


def est_eq9(u, k):
    sg = math.copysign(1.0, k)
    return np.arctan2(sg * (2 * u[:, 4] - u[:, 0] - u[:, 2]),
                      np.hypot(2 * u[:, 3] - u[:, 0] - u[:, 2], u[:, 0] - u[:, 2]))


def mc_errors(p, a, k, rel_sigma, n, rng, antithetic, chunk=1_000_000):
    """Per-trial (or per-pair) errors of eq7 (wrapped) and eq9, in radians."""
    sig = rel_sigma * abs(k) * UE
    u = ideal_readings(p, a, k)
    out7, out9 = [], []
    done = 0
    while done < n:
        m = min(chunk, n - done)
        e = rng.normal(0.0, sig, size=(m, 6))
        if antithetic:
            e7 = 0.5 * (wrap(est_eq7(u + e, k) - a) + wrap(est_eq7(u - e, k) - a))
            e9 = 0.5 * ((est_eq9(u + e, k) - p) + (est_eq9(u - e, k) - p))
        else:
            e7 = wrap(est_eq7(u + e, k) - a)
            e9 = est_eq9(u + e, k) - p
        out7.append(e7)
        out9.append(e9)
        done += m
    return np.concatenate(out7), np.concatenate(out9)


# (lat deg, az deg, k): both hemispheres, all four quadrants, near +-180, k < 0
MC_POINTS = [
    (45.0, 30.0, 1.7), (-20.0, 135.0, 1.7), (70.0, -100.0, 1.7), (-60.0, -45.0, 1.7),
    (10.0, -150.0, 1.7), (0.0, 60.0, 1.7), (-35.0, 175.0, 1.7), (30.0, 0.0, 1.7),
    (50.0, 120.0, -1.7), (-75.0, 80.0, 1.7),
]


def run_mc(title, rel_sigma, n, antithetic, rng, nsig=4.0):
    ok = True
    print(f"\n{title}  (sigma/(kU) = {rel_sigma:g}, {'pairs' if antithetic else 'trials'} = {n:.0e})")
    print("   lat     az      k  est   g_closed    g_mc        se(g_mc)    z")
    norm = rel_sigma ** 2
    for pd, ad, k in MC_POINTS:
        p, a = math.radians(pd), math.radians(ad)
        e7, e9 = mc_errors(p, a, k, rel_sigma, n, rng, antithetic)
        for name, e, g in (("eq7", e7, g_eq7(p, a)), ("eq9", e9, g_eq9(p, a))):
            m = float(np.mean(e)) / norm
            se = float(np.std(e, ddof=1)) / math.sqrt(len(e)) / norm
            zs = (m - g) / se
            bad = abs(zs) > nsig
            ok &= not bad
            print(f"  {pd:5.1f} {ad:7.1f} {k:5.1f}  {name}  {g:+.6f}  {m:+.6f}  {se:.2e}  {zs:+5.2f}"
                  + ("   <-- MISMATCH" if bad else ""))
    return ok


def breakdown_table(rng):
    """Informational: second order vs MC as cos(phi) -> 0 (sigma/(kU) = 1e-2)."""
    print("\nInformational, not a check: breakdown near the pole, sigma/(kU) = 1e-2, A = 30 deg,")
    print("antithetic pairs = 2e6;  eps = sigma/(kU cos phi)")
    print("   lat    eps     g7_closed  g7_mc      g9_closed  g9_mc")
    for pd in (80.0, 85.0, 88.0, 89.5, 89.9):
        p, a = math.radians(pd), math.radians(30.0)
        e7, e9 = mc_errors(p, a, 1.0, 1e-2, 2_000_000, rng, True)
        print(f"  {pd:5.1f}  {1e-2 / math.cos(p):6.3f}  {g_eq7(p, a):+10.3f} {np.mean(e7) / 1e-4:+10.3f}"
              f"  {g_eq9(p, a):+10.3f} {np.mean(e9) / 1e-4:+10.3f}")


def main():
    ok = True
    rng = np.random.default_rng(20240611)
    print("== sympy route A (symbolic, in x, y, z)")
    a_ok = sympy_route_a()
    print("route A:", "identical" if a_ok else "DIFFERENT")
    ok &= a_ok
    print("\n== sympy route B (full Hessian in U1..U6)")
    ok &= sympy_route_b(rng)

    print("\n== reference values of g (for the Rust doc table)")
    for pd, ad in ((45.0, 30.0), (-20.0, 135.0), (70.0, -100.0), (0.0, 90.0), (0.0, 0.0)):
        p, a = math.radians(pd), math.radians(ad)
        print(f"  ({pd:6.1f}, {ad:7.1f})  g7 = {g_eq7(p, a):+.9f}   g9 = {g_eq9(p, a):+.9f}")

    ok &= run_mc("== plain Monte Carlo", 1e-2, 10_000_000, False, rng)
    ok &= run_mc("== antithetic Monte Carlo (first order cancels exactly)", 1e-3, 2_000_000, True, rng)
    breakdown_table(rng)

    print("\nALL OK" if ok else "\nFAILURES")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
