"""Each function gives the command line's numbers for the same arguments,
bit for bit, under the command line's column names."""

from __future__ import annotations

import json
import pathlib
import sys

import numpy as np
import pandas as pd
import pytest

import gyrolat
from conftest import header, read_csv

STUDY = """
seed = 3
trials = 1500
estimators = ["eq7", "eq9", "lsq_az"]
[grid]
lat_deg = [30, 60]
az_deg = { from = 0, to = 90, step = 45 }
[sensor]
preset = "tactical_fog"
arw_deg_rt_h = [0.002, 0.004]
[schedule]
dwell_s = 120
transition_s = 5
[output]
plots = false
"""

SCAN = """
trials = 3000
seed = 11
estimators = ["lsq_az", "lsq_lat", "gls_az"]
[sensor]
noise_deg_h = 0.02
rrw_deg_h_rt_h = 0.01
[scan]
kind = "ring"
ring_positions = 6
[schedule]
dwell_s = 40
transition_s = 3
"""


def exact(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Equal frames: the same columns in the same order, the same values
    to the last bit (NaN where the other has NaN)."""
    assert a.columns.tolist() == b.columns.tolist()
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def point_json(cli, *args: str) -> dict:
    return json.loads(cli.run("point", "--json", *args).stdout)


def frame_of_json(report: dict) -> pd.DataFrame:
    return pd.DataFrame.from_records(report["estimators"])


def test_the_issues_example_equals_point_json(cli):
    df = gyrolat.point(45, 30, preset="tactical_fog", trials=20000, seed=7)
    report = point_json(cli, "--lat", "45", "--az", "30", "--preset", "tactical_fog",
                        "--trials", "20000", "--seed", "7")
    exact(df, frame_of_json(report))
    assert df.attrs == {k: v for k, v in report.items() if k != "estimators"}
    assert df["mc_std_deg"].notna().all() and (df["mc_std_deg"] > 0).all()


@pytest.mark.parametrize("form", ["path", "text", "dict"])
def test_point_with_a_study_file(cli, tmp_path, form):
    path = tmp_path / "scan.toml"
    path.write_text(SCAN)
    config = {"path": path, "text": SCAN, "dict": None}[form]
    if form == "dict":
        if sys.version_info < (3, 11):
            pytest.skip("tomllib")
        import tomllib

        config = tomllib.loads(SCAN)
    df = gyrolat.point(-20, 200, config=config, noise_deg_h=0.03)
    report = point_json(cli, "--lat", "-20", "--az", "200", "--config", str(path),
                        "--noise-deg-h", "0.03")
    exact(df, frame_of_json(report))
    assert df["estimator"].tolist() == ["lsq_az", "lsq_lat", "gls_az"]
    assert df["trials"].tolist() == [3000] * 3


def test_point_estimators_and_first_order_only(cli):
    df = gyrolat.point(10, estimators="eq7, eq9", trials=0, arw_deg_rt_h=0.01)
    report = point_json(cli, "--lat", "10", "--estimators", "eq7, eq9", "--trials", "0",
                        "--arw-deg-rt-h", "0.01")
    exact(df, frame_of_json(report))
    assert df["trials"].tolist() == [0, 0]
    assert df["mc_std_deg"].isna().all() and df["first_order_std_deg"].notna().all()


def test_point_at_a_pole_keeps_undefined_values(cli):
    df = gyrolat.point(90, noise_deg_h=0.02, trials=2000, estimators=["eq7", "eq9"])
    report = point_json(cli, "--lat", "90", "--noise-deg-h", "0.02", "--trials", "2000",
                        "--estimators", "eq7,eq9")
    exact(df, frame_of_json(report))
    eq7 = df.set_index("estimator").loc["eq7"]
    assert eq7["undefined"] == 2000 and np.isnan(eq7["mc_std_deg"])


def test_sweep_equals_sweep_csv(cli, tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    cli.run("sweep", "--config", study, "--out", tmp_path / "out")
    csv = tmp_path / "out" / "sweep.csv"
    df = gyrolat.sweep(study)
    exact(df, read_csv(csv))
    assert df.columns.tolist() == header(csv)
    # 2 latitudes x 3 azimuths x 2 ARW values x 3 estimators
    assert len(df) == 36
    # A swept key is a column; the preset's systematic errors are columns of their own.
    assert "sensor.arw_deg_rt_h" in df.columns
    assert any(c.endswith("]") and "[" in c for c in df.columns)
    # The study as text and with trials and seed over it.
    cli.run("sweep", "--config", study, "--trials", "700", "--seed", "9", "--out", tmp_path / "o2")
    exact(gyrolat.sweep(STUDY, trials=700, seed=9), read_csv(tmp_path / "o2" / "sweep.csv"))


def test_fig2_equals_fig2_csv(cli, tmp_path):
    cli.run("fig2", "--trials", "400", "--seed", "5", "--out", tmp_path)
    df = gyrolat.fig2(trials=400, seed=5)
    csv = tmp_path / "fig2.csv"
    exact(df, read_csv(csv))
    assert df.columns.tolist() == header(csv)
    assert len(df) == 2 * 86 * 7
    # The published (13) diverges at the equator, A = 90: inf, read back as inf.
    assert np.isinf(df.select_dtypes("number").to_numpy()).any()


def record(n: int = 6000, seed: int = 1) -> np.ndarray:
    """A gyro's output at rest, °/h: a bias, white noise and a random walk."""
    rng = np.random.default_rng(seed)
    return 12.5 + 0.3 * rng.standard_normal(n) + np.cumsum(0.004 * rng.standard_normal(n))


def write_record(path: pathlib.Path, x: np.ndarray) -> None:
    """The values one a line, as ``repr`` writes them."""
    path.write_text("".join(f"{v!r}\n" for v in x.tolist()))


def allan_files(cli, tmp_path, x, *args: str):
    tmp_path.mkdir(exist_ok=True)
    write_record(tmp_path / "rec.txt", x)
    out = tmp_path / "out"
    cli.run("allan", "--input", tmp_path / "rec.txt", "--out", out, *args)
    report = json.loads((out / "allan.json").read_text())
    toml = (out / "sensor.toml").read_text() if (out / "sensor.toml").exists() else None
    return out, report, toml


def same_report(py: dict, cli: dict) -> None:
    """allan.json, but for the record's name."""
    assert py["input"] == "x"
    assert {k: v for k, v in py.items() if k != "input"} == {
        k: v for k, v in cli.items() if k != "input"
    }


def test_allan_equals_allan_input(cli, tmp_path):
    x = record()
    out, report, toml = allan_files(cli, tmp_path, x, "--rate-hz", "10", "--bootstrap", "6")
    r = gyrolat.allan(x, 10, bootstrap=6)
    exact(r.curve, read_csv(out / "allan.csv"))
    assert r.curve.columns.tolist() == header(out / "allan.csv")
    same_report(r.json, report)
    assert toml is not None
    assert r.sensor_toml() == toml.replace(str(tmp_path / "rec.txt"), "x")
    n = r.coefficients["N"]
    assert n["determined"] and n["value"] > 0 and n["std"] > 0
    # A pandas Series is the same record.
    exact(gyrolat.allan(pd.Series(x), 10, bootstrap=6).curve, r.curve)


def test_allan_of_increments_and_raw_units(cli, tmp_path):
    x = record(3000, seed=2) * 1e-4
    out, report, _ = allan_files(cli, tmp_path, x, "--rate-hz", "50", "--increments",
                                 "--units", "arcsec", "--bootstrap", "0", "--gauss-markov")
    r = gyrolat.allan(x, 50, increments=True, units="arcsec", bootstrap=0, gauss_markov=True)
    exact(r.curve, read_csv(out / "allan.csv"))
    same_report(r.json, report)

    out, report, toml = allan_files(cli, tmp_path / "raw", 1e7 + x, "--rate-hz", "2", "--units",
                                    "none", "--bootstrap", "3", "--tau-min-s", "1")
    r = gyrolat.allan(1e7 + x, 2, units="none", bootstrap=3, tau_min_s=1)
    exact(r.curve, read_csv(out / "allan.csv"))
    assert r.curve.columns[-1] == "fit_adev_record"
    same_report(r.json, report)
    assert toml is None
    with pytest.raises(ValueError, match="no sensor file"):
        r.sensor_toml()


def recorded_scan(cli, tmp_path) -> pathlib.Path:
    scan = tmp_path / "scan.csv"
    cli.run("samples", "--preset", "tactical_fog", "--rate-hz", "1", "--hours", "0.05",
            "--scans", "0", "--seed", "4", "--write-scan", scan, "--out", tmp_path / "s")
    return scan


@pytest.mark.parametrize(
    "args, kw",
    [
        ([], {}),
        (["--noise", "white", "--settle-s", "2"], {"noise": "white", "settle_s": 2}),
        (["--lat", "50", "--scale-factor", "1"], {"lat": 50, "scale_factor": 1}),
    ],
)
def test_estimate_of_a_recorded_scan(cli, tmp_path, args, kw):
    scan = recorded_scan(cli, tmp_path)
    report = json.loads(cli.run("estimate", "--readings", scan, "--json", *args).stdout)
    out = gyrolat.estimate(read_csv(scan, comment="#"), **kw)
    exact(out, pd.DataFrame.from_records(report["estimators"]))
    assert out.attrs == {k: v for k, v in report.items() if k != "estimators"}
    assert "eq7" in out["estimator"].tolist()


def test_estimate_with_a_sensor_file(cli, tmp_path):
    scan = recorded_scan(cli, tmp_path)
    sensor = tmp_path / "fog.toml"
    sensor.write_text(cli.run("presets", "--toml", "tactical_fog").stdout)
    report = json.loads(cli.run("estimate", "--readings", scan, "--sensor", sensor, "--json").stdout)
    out = gyrolat.estimate(read_csv(scan, comment="#"), sensor=sensor)
    exact(out, pd.DataFrame.from_records(report["estimators"]))
    assert out.attrs["noise_model"] == report["noise_model"]


def test_schemes_equals_schemes_csv(cli, tmp_path):
    # Both at the preset's own sample rate (100 Hz: 12000 samples).
    cli.run("schemes", "--lat", "45", "--preset", "tactical_fog", "--budget-s", "120",
            "--trials", "400", "--az", "60", "--out", tmp_path)
    df = gyrolat.schemes(45, 120, preset="tactical_fog", trials=400, az=60)
    exact(df, read_csv(tmp_path / "schemes.csv"))
    assert df.columns.tolist() == header(tmp_path / "schemes.csv")
    exact(df.attrs["search"], read_csv(tmp_path / "schemes_search.csv"))
    report = json.loads((tmp_path / "schemes.json").read_text())
    assert df.attrs["report"] == report
    # The CSV read back holds exactly the numbers the JSON holds.
    rows = pd.DataFrame.from_records(report["rows"])
    for c in df.select_dtypes("number").columns:
        expected = rows[c].astype(float).to_numpy()
        assert np.array_equal(df[c].to_numpy(dtype=float), expected, equal_nan=True), c


def test_schemes_to_a_target_equals_the_command_line(cli, tmp_path):
    args = ["--lat", "45", "--preset", "tactical_fog", "--target-deg", "0.5",
            "--quantity", "azimuth", "--max-budget-s", "4000", "--sample-rate-hz", "1",
            "--max-rate-deg-s", "10", "--settle-s", "1", "--trials", "200"]
    cli.run("schemes", *args, "--out", tmp_path)
    df = gyrolat.schemes(45, target_deg=0.5, quantity="azimuth", max_budget_s=4000,
                         sample_rate_hz=1, max_rate_deg_s=10, settle_s=1,
                         preset="tactical_fog", trials=200)
    exact(df, read_csv(tmp_path / "schemes.csv"))
    exact(df.attrs["time"], read_csv(tmp_path / "schemes_time.csv"))
    assert df.attrs["report"] == json.loads((tmp_path / "schemes.json").read_text())
    # Ranked by the time each needs, none turning faster than the table.
    assert df["scan_s"].is_monotonic_increasing
    assert (df["rate_deg_s"].dropna() <= 10).all()
    with pytest.raises(ValueError, match="target_deg"):
        gyrolat.schemes(45, target_deg=-1, preset="tactical_fog")
    with pytest.raises(ValueError, match="^max_rate_deg_s"):
        gyrolat.schemes(45, 600, max_rate_deg_s=-1, preset="tactical_fog")
    with pytest.raises(ValueError, match="quantity"):
        gyrolat.schemes(45, 600, quantity="azimuth", preset="tactical_fog")


def test_presets_are_the_command_lines(cli):
    if sys.version_info < (3, 11):
        pytest.skip("tomllib")
    import tomllib

    p = gyrolat.presets()
    assert set(p) == {"navigation_rlg", "tactical_fog", "tactical_mems", "consumer_mems"}
    for name, preset in p.items():
        text = cli.run("presets", "--toml", name).stdout
        table = tomllib.loads(text)["sensor"]
        assert table == {k: v["value"] for k, v in preset["values"].items() if v["value"] != 0}
        assert preset["description"] in text
        assert all(v["source"] and v["unit"] for v in preset["values"].values())


def test_version_is_the_command_lines(cli):
    assert cli.run("--version").stdout.split() == ["gyrolat", gyrolat.__version__]
