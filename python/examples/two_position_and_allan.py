"""Two README results from Python, with a figure.

1. The two-position north finder (README, "Two positions"): at 39.9°,
   A = 90°, an angle random walk N = 0.002 °/√h and 150 s per position,
   first-order σ = σ_U/(√2·U·cos φ·|sin A|) with σ_U = N/√T is 0.0344°,
   and Monte Carlo agrees.
2. An Allan analysis of a numpy array: a simulated gyro record with a
   known angle random walk and rate random walk, the coefficients fitted
   back, and the sensor file the record gives.

Run it after `pip install ./python` (matplotlib for the figure):

    python python/examples/two_position_and_allan.py [figure.png]
"""

import math
import sys

import numpy as np

import gyrolat

# --- 1. Two positions ------------------------------------------------------
LAT, AZ, N, DWELL = 39.9, 90.0, 0.002, 150.0
scan = {
    "sensor": {"arw_deg_rt_h": N},
    "scan": {"kind": "two_position"},
    "schedule": {"dwell_s": DWELL, "transition_s": 10.0},
}
df = gyrolat.point(LAT, AZ, config=scan, trials=200_000, seed=1).set_index("estimator")
row = df.loc["two_pos_az"]
EARTH_RATE_DEG_H = 360.0 / 23.9344696  # sidereal day
sigma_u = N * 60.0 / math.sqrt(DWELL)  # °/h: N/√T, T in hours is DWELL/3600
formula = math.degrees(
    sigma_u / (math.sqrt(2) * EARTH_RATE_DEG_H * math.cos(math.radians(LAT)) * abs(math.sin(math.radians(AZ))))
)
print(f"two_pos_az at {LAT}°, A = {AZ}°, N = {N} °/√h, {DWELL:.0f} s per position:")
print(f"  the formula          {formula:.4f}°")
print(f"  first order          {row['first_order_std_deg']:.4f}°")
print(f"  Monte Carlo (2e5)    {row['mc_std_deg']:.4f}° [{row['mc_std_lo_deg']:.4f}, {row['mc_std_hi_deg']:.4f}]")

# --- 2. An Allan analysis of a numpy array -----------------------------------
RATE_HZ, HOURS = 1.0, 200.0
ARW, RRW = 0.05, 0.5  # °/√h and °/h/√h
rng = np.random.default_rng(7)
n = int(RATE_HZ * 3600 * HOURS)
dt_h = 1 / (RATE_HZ * 3600)
white = ARW / math.sqrt(dt_h) * rng.standard_normal(n)  # °/h: N/√dt
walk = np.cumsum(RRW * math.sqrt(dt_h) * rng.standard_normal(n))  # °/h: K·√dt steps
record = 3.0 + white + walk
result = gyrolat.allan(record, RATE_HZ, bootstrap=20)
for symbol, truth in (("N", ARW), ("K", RRW)):
    c = result.coefficients[symbol]
    print(f"{c['name']:>18}: {c['value']:.4f} ± {c['std']:.4f} {c['unit']} (simulated {truth})")
print(result.sensor_toml())

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit("(no matplotlib: no figure)")

curve = result.curve
fig, ax = plt.subplots(figsize=(6, 4))
ax.loglog(curve["tau_s"], curve["adev_deg_h"], "o", ms=3, label="Allan deviation")
ax.fill_between(curve["tau_s"], curve["adev_lo_deg_h"], curve["adev_hi_deg_h"], alpha=0.3, label="95 % interval")
ax.loglog(curve["tau_s"], curve["fit_adev_deg_h"], "-", label="fitted model")
ax.set_xlabel("τ (s)")
ax.set_ylabel("σ(τ) (°/h)")
ax.set_title(f"{HOURS:.0f} h at {RATE_HZ:.0f} Hz: N = {result.coefficients['N']['value']:.4f} °/√h")
ax.legend()
out = sys.argv[1] if len(sys.argv) > 1 else "allan.png"
fig.savefig(out, dpi=120, bbox_inches="tight")
print(f"figure: {out}")
