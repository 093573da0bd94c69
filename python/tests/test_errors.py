"""Bad input raises ValueError whose message is the command line's first
line, the refused value named by its keyword argument; nothing crashes."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest

import gyrolat


def raised(call) -> str:
    with pytest.raises(ValueError) as e:
        call()
    return str(e.value)


# (the Python call, the command line's arguments, its flag -> the keyword)
SAME = [
    (lambda: gyrolat.point(91), ["point", "--lat", "91"], ("--lat", "lat")),
    (lambda: gyrolat.point(float("nan")), ["point", "--lat", "NaN"], ("--lat", "lat")),
    (lambda: gyrolat.point(45, float("inf")), ["point", "--lat", "45", "--az", "inf"], ("--az", "az")),
    (lambda: gyrolat.point(45, preset="nope"), ["point", "--lat", "45", "--preset", "nope"], ("--preset", "preset")),
    (lambda: gyrolat.point(45, noise_deg_h=-1), ["point", "--lat", "45", "--noise-deg-h", "-1"], ("--noise-deg-h", "noise_deg_h")),
    (lambda: gyrolat.point(45, scale_factor=0), ["point", "--lat", "45", "--scale-factor", "0"], ("--scale-factor", "scale_factor")),
    (lambda: gyrolat.point(45, trials=-1), ["point", "--lat", "45", "--trials", "-1"], ("--trials", "trials")),
    (lambda: gyrolat.point(45, estimators="eq7,nope"), ["point", "--lat", "45", "--estimators", "eq7,nope"], None),
    (lambda: gyrolat.fig2(trials=-3), ["fig2", "--trials", "-3", "--dry-run"], ("--trials", "trials")),
    (lambda: gyrolat.schemes(90, 600, preset="tactical_fog"), ["schemes", "--lat", "90", "--budget-s", "600", "--preset", "tactical_fog", "--out", "unused"], ("--lat", "lat")),
    (lambda: gyrolat.schemes(45, -1, preset="tactical_fog"), ["schemes", "--lat", "45", "--budget-s", "-1", "--preset", "tactical_fog", "--out", "unused"], ("--budget-s", "budget_s")),
]


@pytest.mark.parametrize("call, args, renamed", SAME)
def test_the_command_lines_first_line(cli, tmp_path, call, args, renamed):
    expected = cli.first_line(*args, cwd=tmp_path)
    if renamed:
        flag, kw = renamed
        assert flag in expected
        expected = expected.replace(flag, kw)
    assert raised(call).splitlines()[0] == expected


def test_a_study_files_errors_are_the_command_lines(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    for text in ["trials = 10\n[sensor]\nnoise_deg_h = -2\n",
                 "trials = 10\n[sensor]\nnoise_deg = 1\n",
                 "trials = \n",
                 "[grid]\nlat_deg = [10]\naz_deg = []\n"]:
        bad.write_text(text)
        assert raised(lambda: gyrolat.sweep(bad)) == cli.first_line("sweep", "--config", bad, "--out", tmp_path / "o")
        if "grid" not in text:
            assert raised(lambda: gyrolat.point(10, config=bad)) == cli.first_line("point", "--lat", "10", "--config", bad)
    # The study as text is named as such.
    assert raised(lambda: gyrolat.sweep("[grid\n")).startswith("config study (TOML text): ")
    assert raised(lambda: gyrolat.sweep({"grid": {"lat_deg": [1]}, "sensor": {"nope": 1}})).startswith(
        "config study (dict): "
    )
    missing = tmp_path / "missing.toml"
    assert raised(lambda: gyrolat.sweep(missing)) == cli.first_line("sweep", "--config", missing)
    assert raised(lambda: gyrolat.point(0, sensor=missing)) == cli.first_line("point", "--lat", "0", "--sensor", missing)


def test_allan_refuses_what_allan_refuses(cli, tmp_path):
    x = 10 + np.random.default_rng(0).standard_normal(500)
    rec = tmp_path / "rec.txt"
    rec.write_text("".join(f"{v!r}\n" for v in x.tolist()))
    run = ["allan", "--input", rec, "--out", tmp_path / "o"]
    assert raised(lambda: gyrolat.allan(x, 0)) == cli.first_line(*run, "--rate-hz", "0").replace("--rate-hz", "rate_hz")
    assert raised(lambda: gyrolat.allan(x, 1, units="deg-h", increments=True)) == cli.first_line(
        *run, "--rate-hz", "1", "--units", "deg-h", "--increments").replace("--units", "units")
    assert raised(lambda: gyrolat.allan(x, 1, bootstrap=5000)) == cli.first_line(
        *run, "--rate-hz", "1", "--bootstrap", "5000").replace("--bootstrap", "bootstrap")
    assert raised(lambda: gyrolat.allan(x[:50], 1)) == cli.first_line(
        "allan", "--input", _write(tmp_path / "short.txt", x[:50]), "--rate-hz", "1", "--out", tmp_path / "o"
    ).replace("--input", "x")
    assert raised(lambda: gyrolat.allan(x, 1, units="furlongs")).startswith("units = furlongs: must be one of deg-h, ")
    y = x.copy()
    y[7] = np.nan
    assert raised(lambda: gyrolat.allan(y, 1)) == 'x[7]: "NaN" is not a finite number'
    y[7] = np.inf
    assert raised(lambda: gyrolat.allan(y, 1)) == 'x[7]: "inf" is not a finite number'
    assert raised(lambda: gyrolat.allan(np.zeros((10, 20)), 1)).startswith("x: a 1-D record")


def _write(path, x):
    path.write_text("".join(f"{v!r}\n" for v in x.tolist()))
    return path


def test_estimate_names_the_row_or_column(tmp_path):
    n = 40
    df = pd.DataFrame({
        "time_s": np.arange(n, dtype=float),
        "az_offset_deg": np.repeat([0.0, 90.0], n // 2),
        "elev_deg": np.zeros(n),
        "rate_deg_h": np.ones(n),
    })
    bad = df.copy()
    bad.loc[5, "rate_deg_h"] = np.nan
    assert raised(lambda: gyrolat.estimate(bad)) == 'df row 5: "" is not a number'
    assert raised(lambda: gyrolat.estimate(df.drop(columns="elev_deg"))).startswith(
        "df columns: the header must name time_s,az_offset_deg,elev_deg,rate_deg_h"
    )
    assert raised(lambda: gyrolat.estimate(df, polarity=2)) == "polarity = 2: must be 1 or -1"
    assert raised(lambda: gyrolat.estimate(df, noise="pink")) == "noise = pink: must be fit or white"
    assert raised(lambda: gyrolat.estimate(df.head(5))) == "df = 5 samples: needs at least 20"
    assert raised(lambda: gyrolat.estimate(df, units="mph")) == "units = mph: must be deg-h, deg-s or rad-s"


def test_arguments_of_the_module_itself():
    assert raised(lambda: gyrolat.point(45, threads=0)) == (
        "threads = 0: must be an integer in 1..=1024 (None: every CPU)"
    )
    assert raised(lambda: gyrolat.point(45, seed=-1)).startswith("seed = -1: must be an integer in 0..=")
    assert raised(lambda: gyrolat.point(45, trials=10**30)).startswith("trials = 1000000000000000000000000000000: ")
    assert raised(lambda: gyrolat.sweep({"seed": float("nan")})).startswith("study: not a study file's tables")
    with pytest.raises(TypeError):
        gyrolat.point("north")
    with pytest.raises(TypeError):
        gyrolat.point(45, trials=1.5)
    with pytest.raises(TypeError):
        gyrolat.sweep(42)
    with pytest.raises(TypeError):
        gyrolat.estimate([1, 2, 3])


def test_a_sweep_too_large_for_memory_is_refused(cli, tmp_path):
    """As the command line refuses it: the estimate of the run's memory
    against what the process may use (here an address-space limit)."""
    import subprocess
    import sys
    import textwrap

    study = tmp_path / "big.toml"
    study.write_text(
        'trials = 10\nestimators = ["eq7", "eq9", "lsq_az", "lsq_lat"]\n'
        "[grid]\nlat_deg = { from = -80, to = 80, count = 1000 }\n"
        "az_deg = { from = 0, to = 359, count = 1000 }\n"
    )
    code = textwrap.dedent(
        f"""
        import resource, gyrolat
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))
        try:
            gyrolat.sweep({str(study)!r})
        except ValueError as e:
            print(e)
        """
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    ours = re.match(r"study = a study of about ([0-9.]+ GB) of memory: more than the ", p.stdout)
    assert ours, p.stdout
    with_cli = subprocess.run(
        ["bash", "-c", f"ulimit -v {3 << 20}; exec {cli.path} sweep --config {study} --dry-run"],
        capture_output=True, text=True, timeout=120,
    )
    assert with_cli.returncode == 2
    theirs = re.match(r"gyrolat: --config = a study of about ([0-9.]+ GB) of memory: ", with_cli.stderr)
    assert theirs, with_cli.stderr
    assert ours.group(1) == theirs.group(1)
