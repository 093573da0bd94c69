"""Type stub of ``gyrolat._gyrolat``, the native half of the module.

Each function runs one of the library's studies the way the command of the
same name runs it and returns what the command writes, as the library's
own bytes or JSON: ``gyrolat/__init__.py`` turns them into DataFrames and
is the API to use. Angles are degrees, times seconds, rates °/h unless a
name says otherwise; every run releases the GIL, stops on Ctrl-C
(KeyboardInterrupt) and raises ValueError for bad input with the command
line's message. ``progress``, if given, is called as ``progress(done,
total)`` with trials done and planned while the run goes on.
"""

from typing import Callable, Dict, Optional, Tuple

#: A study file: ("path", PATH), ("toml", TEXT) or ("json", TABLES).
Config = Tuple[str, str]
Progress = Optional[Callable[[int, int], None]]

__version__: str
"""The library's version (``gyrolat --version``)."""

def point(
    lat: float,
    az: float,
    config: Optional[Config],
    sensor: Dict[str, object],
    estimators: Optional[list[str]],
    trials: Optional[int],
    seed: Optional[int],
    threads: Optional[int],
    progress: Progress,
) -> str:
    """``gyrolat point --json`` at latitude ``lat`` (°, [-90, 90]) and
    azimuth ``az`` (°): the report as JSON. ``sensor`` has the keys
    ``bias_deg_h`` (°/h), ``scale_factor``, ``noise_deg_h`` (°/h),
    ``arw_deg_rt_h`` (°/√h), ``preset`` and ``sensor`` (a sensor file's
    path), each None or the value that overrides the config's."""

def sweep(
    study: Config,
    trials: Optional[int],
    seed: Optional[int],
    threads: Optional[int],
    progress: Progress,
) -> bytes:
    """``gyrolat sweep --config``: the bytes of ``sweep.csv`` (every cell,
    never a shard)."""

def fig2(trials: Optional[int], seed: int, threads: Optional[int], progress: Progress) -> bytes:
    """``gyrolat fig2``: the bytes of ``fig2.csv`` (σ normalised by σ_U/(kU))."""

def allan(
    data: bytes,
    rate_hz: float,
    units: Optional[str],
    increments: bool,
    tau_min_s: Optional[float],
    tau_max_s: Optional[float],
    gauss_markov: bool,
    bootstrap: int,
    seed: int,
    threads: Optional[int],
    progress: Progress,
) -> Tuple[bytes, str, Optional[str]]:
    """``gyrolat allan`` on a float64 array's bytes (native order) sampled
    at ``rate_hz`` (Hz): the bytes of ``allan.csv`` (τ in s, the deviation
    in °/h or the record's units), ``allan.json``, and the sensor file (None
    for ``units="none"``)."""

def estimate(
    readings: str,
    sensor: Optional[str],
    config: Optional[Config],
    noise: str,
    units: Optional[str],
    polarity: float,
    angle_tol_deg: Optional[float],
    settle_s: float,
    lat: Optional[float],
    scale_factor: Optional[float],
    threads: Optional[int],
) -> str:
    """``gyrolat estimate --json`` on a recorded scan given as CSV text
    (``time_s`` in s, ``az_offset_deg`` and ``elev_deg`` in °, a rate in
    ``rate_deg_h``/``rate_deg_s``/``rate_rad_s``, optionally ``position``):
    the report as JSON."""

def schemes(
    lat: float,
    budget_s: float,
    az: float,
    config: Optional[Config],
    sensor: Dict[str, object],
    sample_rate_hz: float,
    trials: Optional[int],
    seed: Optional[int],
    threads: Optional[int],
) -> Tuple[bytes, bytes, str]:
    """``gyrolat schemes`` at latitude ``lat`` (°) for a scan of
    ``budget_s`` seconds: the bytes of ``schemes.csv`` and
    ``schemes_search.csv``, and ``schemes.json``."""

def presets() -> str:
    """The sensor presets as JSON: by name, the description and per sensor
    key its value, unit and source."""
