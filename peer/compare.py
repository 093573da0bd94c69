#!/usr/bin/env python3
"""Runs gyrolat and a numpy peer on the same work with the same trials per
cell and prints their times and the ratio.

    python3 peer/compare.py [--study fig2|fog] [--trials N] [--seed S]

`fig2` (default, 100000 trials): `gyrolat fig2` against
`peer/fig2_numpy.py`. gyrolat's time is its whole run of the work the
peer does (process start to exit of `fig2`: Monte Carlo on all threads,
first-order theory, the validity search, SVGs, CSV and report; `fig2`
leaves out the sensor studies the main job adds, which the peer has no
counterpart of).

`fog` (default 400000 trials): `gyrolat sweep --config peer/fog.toml`, the
tactical-FOG study (eqs. (7) and (9), correlated readings, random scale
factor; 100 cells), against `peer/fog_numpy.py`, the same readings by the
same closed-form covariance and Cholesky factor. gyrolat's time is its
whole sweep (Monte Carlo, first-order theory, CSV, JSON); the line also
gives the largest |z| of the two σ per cell and estimator (their
difference over its standard error), the check that both compute the
same thing.

The peer's time is its Monte Carlo loop alone, on one thread, as it
reports. gyrolat is built in release mode in `$CARGO_TARGET_DIR` (default
`target/`) and runs on all the CPUs it may use (`--threads` to change).
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.dirname(here)

ap = argparse.ArgumentParser()
ap.add_argument("--study", choices=["fig2", "fog"], default="fig2")
ap.add_argument("--trials", type=int, default=None)
ap.add_argument("--seed", type=int, default=1)
ap.add_argument("--threads", type=int, default=None, help="gyrolat's worker threads")
a = ap.parse_args()
trials = a.trials or (100000 if a.study == "fig2" else 400000)

subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=root, check=True)
target = os.environ.get("CARGO_TARGET_DIR", os.path.join(root, "target"))
exe = os.path.join(target, "release", "gyrolat")
threads = ["--threads", str(a.threads)] if a.threads else []


def sigma_z(cells_json, peer_csv):
    """Largest |z| between gyrolat's and the peer's σ per cell and estimator."""
    ours = {}
    for c in json.load(open(cells_json))["cells"]:
        for e in c["estimators"]:
            m = e["moments"]
            ours[(round(c["lat_deg"]), round(c["az_deg"]), e["id"])] = (m["n"], math.sqrt(m["m2"] / (m["n"] - 1)))
    worst = 0.0
    for r in csv.DictReader(open(peer_csv)):
        n, s = ours[(int(r["lat_deg"]), int(r["az_deg"]), r["estimator"])]
        p = float(r["std_rad"])
        # Both σ from n trials of near-normal errors: SE of each σ/√(2n).
        worst = max(worst, abs(p - s) / (s * math.sqrt(1.0 / n)))
    return worst


with tempfile.TemporaryDirectory() as out:
    if a.study == "fig2":
        cmd = [exe, "fig2", "--trials", str(trials), "--seed", str(a.seed), "--out", out]
        peer_script = "fig2_numpy.py"
    else:
        cmd = [exe, "sweep", "--config", os.path.join(here, "fog.toml"), "--trials", str(trials),
               "--seed", str(a.seed), "--out", out]
        peer_script = "fog_numpy.py"
    t0 = time.perf_counter()
    subprocess.run(cmd + threads, check=True, stderr=subprocess.DEVNULL)
    g = time.perf_counter() - t0
    manifest = json.load(open(os.path.join(out, "manifest.json")))
    run = manifest.get("run", manifest)
    peer_csv = os.path.join(out, "peer.csv")
    peer_cmd = [sys.executable, os.path.join(here, peer_script), "--trials", str(trials), "--seed", str(a.seed)]
    if a.study == "fog":
        peer_cmd += ["--csv", peer_csv]
    peer = subprocess.run(peer_cmd, check=True, capture_output=True, text=True)
    p = json.loads(peer.stdout.strip().splitlines()[-1])
    line = {
        "study": a.study,
        "trials_per_cell": trials,
        "cells": manifest["cells"],
        "gyrolat_whole_run_s": round(g, 3),
        "gyrolat_threads": run["threads"],
        "gyrolat_mc_trials_per_s": run["trials_per_s"],
        "numpy_mc_s": round(p["mc_seconds"], 3),
        "numpy_trials_per_s": p["trials_per_second"],
        "ratio": round(p["mc_seconds"] / g, 2),
    }
    if a.study == "fog":
        line["sigma_max_abs_z"] = round(sigma_z(os.path.join(out, "cells.json"), peer_csv), 2)
print(json.dumps(line))
