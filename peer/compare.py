#!/usr/bin/env python3
"""Runs `gyrolat fig2` and the numpy peer with the same trials per cell and
prints their times and the ratio.

    python3 peer/compare.py [--trials 100000]

gyrolat's time is its whole run of the work the peer does (process start
to exit of `fig2`: Monte Carlo on all threads, first-order
theory, the validity search, SVGs, CSV and report; `fig2` leaves
out the sensor studies the main job adds, which the peer has no
counterpart of); the peer's is its Monte Carlo loop alone, on one thread,
as it reports.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.dirname(here)

ap = argparse.ArgumentParser()
ap.add_argument("--trials", type=int, default=100000)
ap.add_argument("--seed", type=int, default=1)
a = ap.parse_args()

subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=root, check=True)
exe = os.path.join(root, "target", "release", "gyrolat")
with tempfile.TemporaryDirectory() as out:
    t0 = time.perf_counter()
    subprocess.run([exe, "fig2", "--trials", str(a.trials), "--seed", str(a.seed), "--out", out],
                   check=True, stderr=subprocess.DEVNULL)
    g = time.perf_counter() - t0
    manifest = json.load(open(os.path.join(out, "manifest.json")))
peer = subprocess.run([sys.executable, os.path.join(here, "fig2_numpy.py"), "--trials", str(a.trials),
                       "--seed", str(a.seed)], check=True, capture_output=True, text=True)
p = json.loads(peer.stdout.strip().splitlines()[-1])
print(json.dumps({
    "trials_per_cell": a.trials,
    "cells": manifest["cells"],
    "gyrolat_whole_run_s": round(g, 3),
    "gyrolat_threads": manifest["threads"],
    "gyrolat_mc_trials_per_s": manifest["trials_per_s"],
    "numpy_mc_s": round(p["mc_seconds"], 3),
    "numpy_trials_per_s": p["trials_per_second"],
    "ratio": round(p["mc_seconds"] / g, 2),
}))
