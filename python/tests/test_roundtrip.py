"""DataFrames go out and come back exactly; the module is built from the
library's pinned dependencies."""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd
import pytest

import gyrolat
from conftest import ROOT


def test_a_sweep_survives_csv_and_back():
    df = gyrolat.sweep(
        {
            "trials": 500,
            "estimators": ["eq7", "eq9"],
            "grid": {"lat_deg": [0, 45, 90], "az_deg": [30]},
            "sensor": {"preset": "tactical_mems"},
        }
    )
    # At the pole the azimuth is undefined: empty fields, NaN here.
    assert df["mc_std_deg"].isna().any()
    back = gyrolat._csv_frame(df.to_csv(index=False).encode())
    pd.testing.assert_frame_equal(df, back, check_exact=True)


def test_a_recorded_scan_from_a_dataframe():
    """A scan made in numpy, as a DataFrame, read as its CSV would be: the
    estimate does not depend on how the rows got there."""
    rng = np.random.default_rng(5)
    lat, az = np.radians(40.0), np.radians(25.0)
    omega = 15.041067  # °/h
    rows = []
    t = 0.0
    for i, (da, el) in enumerate([(0, 0), (90, 0), (180, 0), (270, 0), (0, 90), (0, -90)]):
        a = az + np.radians(da)
        e = np.radians(el)
        rate = omega * (np.cos(lat) * np.cos(a) * np.cos(e) + np.sin(lat) * np.sin(e))
        for _ in range(60):
            rows.append((t, float(da), float(el), i + 1, 3.0 + 1.2 * rate + 0.05 * rng.standard_normal()))
            t += 1.0
        t += 10.0
    df = pd.DataFrame(rows, columns=["time_s", "az_offset_deg", "elev_deg", "position", "rate_deg_h"])
    out = gyrolat.estimate(df, noise="white")
    via_csv = gyrolat.estimate(gyrolat._csv_frame(df.to_csv(index=False).encode()), noise="white")
    pd.testing.assert_frame_equal(out, via_csv, check_exact=True)
    # An extra column is ignored; the columns' order does not matter.
    shuffled = df[["rate_deg_h", "position", "elev_deg", "time_s", "az_offset_deg"]].assign(note="x")
    pd.testing.assert_frame_equal(gyrolat.estimate(shuffled, noise="white"), out, check_exact=True)
    est = out.set_index("estimator")["estimate_deg"]
    # eq7 finds the azimuth and eq9 the latitude, within a few σ of 0.05 °/h noise.
    assert abs(est["eq7"] - 25.0) < 1.0 and abs(est["eq9"] - 40.0) < 1.0


def test_the_module_pins_the_librarys_dependencies():
    """The binding's Cargo.lock has every crate the library uses at the
    version the library's Cargo.lock pins: the same code, the same bits."""
    if sys.version_info < (3, 11):
        pytest.skip("tomllib")
    import tomllib

    def versions(path):
        with open(path, "rb") as f:
            return {(p["name"], p["version"]) for p in tomllib.load(f)["package"]}

    lib = versions(ROOT / "Cargo.lock")
    binding = versions(ROOT / "python" / "Cargo.lock")
    lib_names = {n for n, _ in lib}
    shared = {(n, v) for n, v in binding if n in lib_names and n != "gyrolat"}
    assert shared <= lib, sorted(shared - lib)
    assert ("libm", next(v for n, v in lib if n == "libm")) in binding
