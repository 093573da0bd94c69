"""Set-up for the tests: the command line built from this checkout, run
the way a user runs it, and its files read back exactly."""

from __future__ import annotations

import os
import pathlib
import subprocess
from typing import List

import pandas as pd
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _find_cli() -> str | None:
    """``GYROLAT_CLI``, else the newest ``gyrolat`` binary among this
    checkout's release and ci builds (``$CARGO_TARGET_DIR`` or ``target/``)."""
    given = os.environ.get("GYROLAT_CLI")
    if given:
        return given
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    found = [p for p in (target / "release" / "gyrolat", target / "ci" / "gyrolat") if p.exists()]
    return str(max(found, key=lambda p: p.stat().st_mtime)) if found else None


class Cli:
    """The ``gyrolat`` command line."""

    def __init__(self, path: str) -> None:
        self.path = path

    def run(self, *args: str, cwd: os.PathLike | str | None = None) -> subprocess.CompletedProcess:
        """Runs ``gyrolat ARGS``; fails the test if it fails."""
        return self.fail(*args, cwd=cwd, expect=0)

    def fail(self, *args: str, cwd=None, expect: int = 2) -> subprocess.CompletedProcess:
        """Runs ``gyrolat ARGS`` expecting exit status ``expect``."""
        p = subprocess.run(
            [self.path, *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=600
        )
        assert p.returncode == expect, f"gyrolat {' '.join(map(str, args))}: {p.returncode}\n{p.stderr}"
        return p

    def first_line(self, *args: str, cwd=None) -> str:
        """The error's first line, without the program's name."""
        line = self.fail(*args, cwd=cwd).stderr.splitlines()[0]
        assert line.startswith("gyrolat: "), line
        return line[len("gyrolat: ") :]


@pytest.fixture(scope="session")
def cli() -> Cli:
    path = _find_cli()
    if path is None:
        pytest.fail(
            "no gyrolat command line from this checkout: build it (cargo build --release) "
            "or set GYROLAT_CLI to its path"
        )
    return Cli(path)


def read_csv(path: os.PathLike | str, **options) -> pd.DataFrame:
    """A CSV file gyrolat wrote, read as the module reads the same bytes."""
    import gyrolat

    return gyrolat._csv_frame(pathlib.Path(path).read_bytes(), **options)


def header(path: os.PathLike | str) -> List[str]:
    """The column names on a CSV file's first line (as written, not as pandas reads them)."""
    import csv

    with open(path, newline="") as f:
        return next(csv.reader(f))
