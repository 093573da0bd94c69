"""gyrolat from Python: Monte Carlo error analysis of scanning one-component
gyrocompasses, as pandas DataFrames.

Each function runs the study the command of the same name runs
(``gyrolat point``, ``sweep``, ``fig2``, ``allan``, ``estimate``,
``schemes``, ``presets``), in the same library, with its arguments turned
into the request the way the command line turns its flags: the same seeds
give the same numbers, bit for bit. A DataFrame is built from the bytes
the command writes (``sweep.csv``, ``fig2.csv``, ``allan.csv``,
``schemes.csv``) or from the rows its ``--json`` prints (``point``,
``estimate``), so its columns are exactly the files' columns.

Units are in the names: ``lat_deg``, ``budget_s``, ``noise_deg_h`` (°/h),
``arw_deg_rt_h`` (°/√h), ``rate_hz``; angles are degrees, times seconds.

Runs release the GIL, stop on Ctrl-C (``KeyboardInterrupt`` within a
second) and show a progress bar where the command line would, if ``tqdm``
is installed: in a terminal or a notebook (``progress=True`` always,
``progress=False`` never). Bad input raises ``ValueError`` with the
command line's message, the refused value named by its keyword argument
(``lat = 91: must be in [-90, 90]``) or by its study key
(``sensor.noise_deg_h = -1: ...``) where it came from ``config``.
"""

from __future__ import annotations

import io
import json
import os
import sys
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import pandas as pd

from . import _gyrolat

__version__: str = _gyrolat.__version__

__all__ = [
    "AllanResult",
    "allan",
    "estimate",
    "fig2",
    "point",
    "presets",
    "schemes",
    "sweep",
    "__version__",
]

#: A study file: its TOML text, a path to it, or a dict of its tables
#: (``{"seed": 1, "sensor": {"preset": "tactical_fog"}, "grid": {...}}``).
Config = Union[str, "os.PathLike[str]", Mapping[str, Any]]

_U64_MAX = 2**64 - 1
_I64 = (-(2**63), 2**63 - 1)


def _config(value: Optional[Config], what: str) -> Optional[Tuple[str, str]]:
    """A study file as the native module takes it: ``(kind, payload)``.

    A ``str`` holding a newline or ``=`` is TOML text, any other ``str`` or
    an ``os.PathLike`` a path; a mapping is the file's tables.
    """
    if value is None:
        return None
    if isinstance(value, Mapping):
        try:
            return ("json", json.dumps(value, allow_nan=False))
        except (TypeError, ValueError) as e:
            raise ValueError(f"{what}: not a study file's tables: {e}") from None
    if isinstance(value, os.PathLike):
        return ("path", os.fspath(value))
    if isinstance(value, str):
        return ("toml", value) if ("\n" in value or "=" in value) else ("path", value)
    raise TypeError(
        f"{what}: a TOML string, a path or a dict of the study file's tables, "
        f"not {type(value).__name__}"
    )


def _int(name: str, value: Optional[int], lo: int, hi: int) -> Optional[int]:
    """``value`` as an int the native module takes, or ValueError naming it."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: an integer, not {type(value).__name__}")
    if not lo <= int(value) <= hi:
        raise ValueError(f"{name} = {value}: must be an integer in {lo}..={hi}")
    return int(value)


def _path(name: str, value: Optional[Union[str, "os.PathLike[str]"]]) -> Optional[str]:
    if value is None:
        return None
    if isinstance(value, (str, os.PathLike)):
        return os.fspath(value)
    raise TypeError(f"{name}: a path, not {type(value).__name__}")


def _sensor(
    preset: Optional[str],
    sensor: Optional[Union[str, "os.PathLike[str]"]],
    bias_deg_h: Optional[float],
    scale_factor: Optional[float],
    noise_deg_h: Optional[float],
    arw_deg_rt_h: Optional[float],
) -> Dict[str, Any]:
    return {
        "bias_deg_h": bias_deg_h,
        "scale_factor": scale_factor,
        "noise_deg_h": noise_deg_h,
        "arw_deg_rt_h": arw_deg_rt_h,
        "preset": preset,
        "sensor": _path("sensor", sensor),
    }


class _Bar:
    """A tqdm bar over trials, made once the run knows how many it plans."""

    def __init__(self, tqdm: Any) -> None:
        self._tqdm = tqdm
        self._bar: Any = None

    def __call__(self, done: int, total: int) -> None:
        if self._bar is None:
            if total == 0:
                return
            self._bar = self._tqdm(total=total, unit="trials", unit_scale=True, leave=False)
        if total != self._bar.total:
            self._bar.total = total
        self._bar.update(done - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _bar(progress: Optional[bool]) -> Optional[_Bar]:
    """A progress bar where the command line would show one (a terminal)
    and in notebooks, if tqdm is installed; ``progress`` True or False
    forces it on or off."""
    if progress is False:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    if progress is None:
        interactive = "ipykernel" in sys.modules or (
            hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
        )
        if not interactive:
            return None
    return _Bar(tqdm)


def _with_bar(progress: Optional[bool], call: Callable[[Optional[_Bar]], Any]) -> Any:
    bar = _bar(progress)
    try:
        return call(bar)
    finally:
        if bar is not None:
            bar.close()


# pandas before 3 reads floats exactly only when asked to; pandas 3 always
# does, and deprecates the option.
_EXACT: Dict[str, Any] = (
    {"float_precision": "round_trip"} if int(pd.__version__.split(".")[0]) < 3 else {}
)


def _csv_frame(data: bytes, **options: Any) -> pd.DataFrame:
    """A CSV file gyrolat writes as a DataFrame, every number exactly
    (shortest round-trip decimals read back to the same float); an empty
    field, gyrolat's undefined value, is NaN, and nothing else is."""
    return pd.read_csv(
        io.BytesIO(data), keep_default_na=False, na_values=[""], **_EXACT, **options
    )


def point(
    lat: float,
    az: float = 30.0,
    *,
    preset: Optional[str] = None,
    sensor: Optional[Union[str, "os.PathLike[str]"]] = None,
    config: Optional[Config] = None,
    estimators: Optional[Union[str, Sequence[str]]] = None,
    trials: Optional[int] = None,
    seed: Optional[int] = None,
    bias_deg_h: Optional[float] = None,
    scale_factor: Optional[float] = None,
    noise_deg_h: Optional[float] = None,
    arw_deg_rt_h: Optional[float] = None,
    threads: Optional[int] = None,
    progress: Optional[bool] = None,
) -> pd.DataFrame:
    """Every estimator at one location: ``gyrolat point --json``.

    Parameters
    ----------
    lat : true latitude, degrees in [-90, 90].
    az : true initial azimuth, degrees (any finite value, taken mod 360).
    preset : a sensor grade (see :func:`presets`).
    sensor : a sensor file (``[sensor]`` error keys, e.g. from
        ``AllanResult.sensor_toml()``); the config's own keys override it.
    config : a study file (TOML text, a path or a dict of tables): its
        ``[sensor]``, ``[calibration]``, ``[scan]`` and ``[schedule]``,
        ``seed``, ``trials`` and ``estimators``.
    estimators : names (``["eq7", "lsq_az"]`` or ``"eq7,lsq_az"``); default
        the config's, else every estimator the scan serves.
    trials : Monte Carlo trials (default the config's, else 100000; 0 is
        first order only).
    seed : master seed (default the config's, else 42).
    bias_deg_h : true zero offset U0, °/h.
    scale_factor : true scale factor k (finite, non-zero).
    noise_deg_h : standard deviation of one reading, °/h.
    arw_deg_rt_h : angle random walk, °/√h.
    threads : worker threads (default every CPU); results do not depend on it.
    progress : a tqdm bar: None where the command line shows one, True, False.

    Returns
    -------
    One row per estimator with the columns of ``point --json``'s
    ``estimators`` (``estimate_deg``, Monte Carlo and first-order σ in
    degrees, …; ``sensitivities`` and ``noise_budget`` hold lists of
    dicts). The rest of the report (``readings``, ``unavailable``,
    ``correlations``, the sensor, …) is in ``DataFrame.attrs``.
    """
    if isinstance(estimators, str):
        estimators = [s.strip() for s in estimators.split(",")]
    elif estimators is not None:
        estimators = list(estimators)
    args = (
        lat,
        az,
        _config(config, "config"),
        _sensor(preset, sensor, bias_deg_h, scale_factor, noise_deg_h, arw_deg_rt_h),
        estimators,
        _int("trials", trials, *_I64),
        _int("seed", seed, 0, _U64_MAX),
        _int("threads", threads, *_I64),
    )
    report = json.loads(_with_bar(progress, lambda bar: _gyrolat.point(*args, bar)))
    rows = report.pop("estimators")
    df = pd.DataFrame.from_records(rows) if rows else pd.DataFrame()
    df.attrs.update(report)
    return df


def sweep(
    study: Config,
    *,
    trials: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    progress: Optional[bool] = None,
) -> pd.DataFrame:
    """A trade study: ``gyrolat sweep --config STUDY``, its ``sweep.csv``.

    Parameters
    ----------
    study : the study file (TOML text, a path or a dict of its tables; see
        ``gyrolat example-config``). A ``[sensor] file`` in text or a dict is
        relative to the working folder. The whole study runs (a Slurm
        array's shard variables are not read).
    trials : Monte Carlo trials per cell over the study's (0: first order only).
    seed : master seed over the study's.
    threads, progress : as for :func:`point`.

    Returns
    -------
    ``sweep.csv``: one row per cell and estimator, its columns (a column per
    swept parameter, Monte Carlo statistics and first-order σ in degrees,
    ``…[key]`` columns per systematic error) exactly the file's.
    """
    args = (
        _config(study, "study"),
        _int("trials", trials, *_I64),
        _int("seed", seed, 0, _U64_MAX),
        _int("threads", threads, *_I64),
    )
    return _csv_frame(_with_bar(progress, lambda bar: _gyrolat.sweep(*args, bar)))


def fig2(
    trials: Optional[int] = None,
    seed: int = 42,
    *,
    threads: Optional[int] = None,
    progress: Optional[bool] = None,
) -> pd.DataFrame:
    """The paper's Fig. 2 recomputed: ``gyrolat fig2``, its ``fig2.csv``.

    Parameters
    ----------
    trials : trials per cell (default 1000000: σ known to ±0.14 % at 95 %).
    seed : master seed.
    threads, progress : as for :func:`point`.

    Returns
    -------
    One row per panel, latitude (degrees) and azimuth (degrees); σ values
    and means normalised by σ_U/(kU), as in ``fig2.csv``.
    """
    args = (_int("trials", trials, *_I64), _int("seed", seed, 0, _U64_MAX), _int("threads", threads, *_I64))
    return _csv_frame(_with_bar(progress, lambda bar: _gyrolat.fig2(*args, bar)))


class AllanResult:
    """An Allan analysis (:func:`allan`).

    Attributes
    ----------
    curve : ``allan.csv``: per τ (s) the overlapping Allan deviation with its
        95 % interval and the fitted model's, in °/h for rates (columns
        ``…_deg_h``) or in the record's units (``…_record``).
    coefficients : per IEEE term by symbol (``"N"``, ``"B"``, ``"K"``, ...):
        ``value`` and its 1σ ``std`` in ``unit``, ``determined`` (whether
        the record determines it), ``upper_bound`` if not, ``name``, ...
    json : all of ``allan.json``.
    warnings : what the fit cannot tell, in words.
    """

    def __init__(self, curve: pd.DataFrame, report: Dict[str, Any], toml: Optional[str]) -> None:
        self.curve = curve
        self.json = report
        self.coefficients: Dict[str, Dict[str, Any]] = {
            c["symbol"]: c for c in report["coefficients"]
        }
        self.warnings: List[str] = list(report["warnings"])
        self._toml = toml

    def sensor_toml(self) -> str:
        """The sensor file of the terms the record determines (a
        ``[sensor]`` table, ``sensor.toml`` of ``gyrolat allan``): give its
        path as ``sensor=`` or as ``[sensor] file`` in a study.

        Raises ValueError for a record in its own units (``units="none"``),
        which gives no sensor."""
        if self._toml is None:
            raise ValueError(
                "units = none: a record in its own units gives no sensor file "
                "(give its rate units)"
            )
        return self._toml

    def __repr__(self) -> str:
        terms = ", ".join(
            f"{s}={c['value']:.4g}{'' if c['determined'] else ' (not determined)'}"
            for s, c in self.coefficients.items()
        )
        return f"AllanResult({len(self.curve)} τ; {terms})"


def allan(
    x: Union[np.ndarray, pd.Series, Sequence[float]],
    rate_hz: float,
    *,
    units: Optional[str] = None,
    increments: bool = False,
    tau_min_s: Optional[float] = None,
    tau_max_s: Optional[float] = None,
    gauss_markov: bool = False,
    bootstrap: int = 20,
    seed: int = 42,
    threads: Optional[int] = None,
    progress: Optional[bool] = None,
) -> AllanResult:
    """The Allan analysis of a static record: ``gyrolat allan --input``.

    The values are read as a file written one value a line would be (their
    shortest round-trip decimals, differenced exactly), so the result equals
    ``gyrolat allan --input`` on ``"\\n".join(map(repr, x))``.

    Parameters
    ----------
    x : the record, one value per sample (1-D, finite).
    rate_hz : sampling rate, Hz.
    units : ``"deg-h"`` (default), ``"deg-s"``, ``"rad-s"`` or ``"none"``
        (no conversion: results in the record's units) for rates; ``"deg"``
        (default), ``"rad"`` or ``"arcsec"`` for ``increments``.
    increments : the values are angle increments per sample, not rates.
    tau_min_s, tau_max_s : the range of τ fitted, s (default: all of it).
    gauss_markov : also fit a Gauss–Markov bias (correlation time from the fit).
    bootstrap : records simulated for the coefficients' 1σ (0: the fit's covariance).
    seed : seed of the simulated records.
    threads, progress : as for :func:`point` (the bar counts bootstrap records).
    """
    values = np.asarray(x, dtype=np.float64)
    if values.ndim != 1:
        raise ValueError(f"x: a 1-D record, not an array of shape {values.shape}")
    data = np.ascontiguousarray(values).tobytes()
    args = (
        data,
        rate_hz,
        units,
        bool(increments),
        tau_min_s,
        tau_max_s,
        bool(gauss_markov),
        _int("bootstrap", bootstrap, *_I64),
        _int("seed", seed, 0, _U64_MAX),
        _int("threads", threads, *_I64),
    )
    csv, report, toml = _with_bar(progress, lambda bar: _gyrolat.allan(*args, bar))
    return AllanResult(_csv_frame(csv), json.loads(report), toml)


#: The columns of a recorded scan that :func:`estimate` reads.
SCAN_COLUMNS = (
    "time_s",
    "az_offset_deg",
    "elev_deg",
    "rate_deg_h",
    "rate_deg_s",
    "rate_rad_s",
    "position",
)


def estimate(
    df: pd.DataFrame,
    *,
    sensor: Optional[Union[str, "os.PathLike[str]"]] = None,
    config: Optional[Config] = None,
    noise: str = "fit",
    units: Optional[str] = None,
    polarity: float = 1.0,
    angle_tol_deg: Optional[float] = None,
    settle_s: float = 0.0,
    lat: Optional[float] = None,
    scale_factor: Optional[float] = None,
    threads: Optional[int] = None,
) -> pd.DataFrame:
    """Azimuth and latitude from a recorded scan: ``gyrolat estimate --json``.

    Parameters
    ----------
    df : one row per sample, with the columns ``time_s`` (s),
        ``az_offset_deg`` and ``elev_deg`` (degrees, the table angle from
        the first horizontal position) and ``rate_deg_h`` (or
        ``rate_deg_s``, ``rate_rad_s``), optionally ``position`` (integer:
        which dwell); other columns are ignored. It is read as the command
        line reads the same rows written as CSV.
    sensor : a sensor file: σ from its noise model.
    config : a study file whose ``[sensor]`` is the noise model.
    noise : without a sensor, ``"fit"`` (the IEEE model fitted to the
        record's dwells) or ``"white"`` (independent dwells).
    units : the rate column's units (``"deg-h"``, ``"deg-s"``, ``"rad-s"``),
        over its name's.
    polarity : the sign of the sensor's scale factor, 1 or -1.
    angle_tol_deg : dwells are told apart where the angles move more than
        this, degrees (default from the data's resolution).
    settle_s : seconds dropped at the start of each dwell.
    lat : the believed latitude, degrees (for two_pos_az).
    scale_factor : the believed scale factor (for two_pos_az).
    threads : worker threads.

    Returns
    -------
    One row per estimator with the columns of ``estimate --json``'s
    ``estimators`` (``estimate_deg``, ``first_order_std_deg``, …); the rest
    of the report (``dwells``, ``consistency``, ``noise_model``, …) in
    ``DataFrame.attrs``.
    """
    if not isinstance(df, pd.DataFrame):
        raise TypeError(f"df: a DataFrame, not {type(df).__name__}")
    columns = [c for c in df.columns if c in SCAN_COLUMNS]
    text = df[columns].to_csv(index=False)
    report = json.loads(
        _gyrolat.estimate(
            text,
            _path("sensor", sensor),
            _config(config, "config"),
            noise,
            units,
            polarity,
            angle_tol_deg,
            settle_s,
            lat,
            scale_factor,
            _int("threads", threads, *_I64),
        )
    )
    rows = report.pop("estimators")
    out = pd.DataFrame.from_records(rows) if rows else pd.DataFrame()
    out.attrs.update(report)
    return out


def schemes(
    lat: float,
    budget_s: Optional[float] = None,
    *,
    target_deg: Optional[float] = None,
    quantity: Optional[str] = None,
    max_budget_s: Optional[float] = None,
    worst_azimuth: bool = False,
    max_rate_deg_s: Optional[float] = None,
    max_accel_deg_s2: Optional[float] = None,
    settle_s: Optional[float] = None,
    max_angle_deg: Optional[float] = None,
    az: float = 30.0,
    preset: Optional[str] = None,
    sensor: Optional[Union[str, "os.PathLike[str]"]] = None,
    config: Optional[Config] = None,
    sample_rate_hz: Optional[float] = None,
    trials: Optional[int] = None,
    seed: Optional[int] = None,
    bias_deg_h: Optional[float] = None,
    scale_factor: Optional[float] = None,
    noise_deg_h: Optional[float] = None,
    arw_deg_rt_h: Optional[float] = None,
    threads: Optional[int] = None,
) -> pd.DataFrame:
    """Which scheme to build: ``gyrolat schemes``, its ``schemes.csv``.

    Parameters
    ----------
    lat : latitude, degrees.
    budget_s : the total time of a scan, s: dwells plus transitions, or a
        carousel's spin-up and turning (not with ``target_deg``).
    target_deg : instead of a budget, the RMS error to reach, degrees:
        each scheme's shortest total time whose expected RMS (median over
        azimuth, or ``worst_azimuth``) meets it (``scan_s``), rows ranked
        by that time.
    quantity : with ``target_deg``, ``"azimuth"`` or ``"latitude"`` only.
    max_budget_s : with ``target_deg``, the longest time searched, s
        (default one day).
    worst_azimuth : choose by the worst of the twelve azimuths.
    max_rate_deg_s, max_accel_deg_s2, settle_s, max_angle_deg : the
        table's limits, over the config's ``[table]`` (``max_angle_deg``:
        a table without slip rings).
    az : initial azimuth of the Monte Carlo check, degrees (the first-order
        ranking takes the median over azimuth).
    preset, sensor, config, bias_deg_h, scale_factor, noise_deg_h,
    arw_deg_rt_h : the sensor, as for :func:`point` (of ``config``: its
        ``[sensor]``, ``[calibration]``, the gimbal errors of ``[scan]``,
        ``[schedule] transition_s``, seed and trials).
    sample_rate_hz : a carousel's samples per second (default: the
        sensor's rate, its preset's or sensor file's ``sample_rate_hz``,
        else 0.5).
    trials : Monte Carlo trials per scheme (default the config's, else 20000).
    seed : master seed.
    threads : worker threads.

    Returns
    -------
    ``schemes.csv``: every scheme and estimator at its best split; in
    ``DataFrame.attrs``, ``search`` (``schemes_search.csv``, the merit of
    every value of the free parameter, a DataFrame), ``time``
    (``schemes_time.csv``, a target search's candidates) and ``report``
    (``schemes.json``, with ``left_out`` and ``unreached``).
    """
    rows, search, time, report = _gyrolat.schemes(
        lat,
        budget_s,
        az,
        _config(config, "config"),
        _sensor(preset, sensor, bias_deg_h, scale_factor, noise_deg_h, arw_deg_rt_h),
        sample_rate_hz,
        _int("trials", trials, *_I64),
        _int("seed", seed, 0, _U64_MAX),
        _int("threads", threads, *_I64),
        target_deg,
        quantity,
        max_budget_s,
        bool(worst_azimuth),
        (max_rate_deg_s, max_accel_deg_s2, settle_s, max_angle_deg),
    )
    df = _csv_frame(rows)
    # A budget's search, or a target search's candidates (the other empty).
    df.attrs["search"] = _csv_frame(search) if search else pd.DataFrame()
    df.attrs["time"] = _csv_frame(time) if time else pd.DataFrame()
    df.attrs["report"] = json.loads(report)
    return df


def presets() -> Dict[str, Dict[str, Any]]:
    """The sensor presets (``gyrolat presets``): by name, its
    ``description`` and ``values``, each sensor key's ``value`` in its
    ``unit`` and the ``source`` of the value (the error terms and
    ``sample_rate_hz``, the rate its readings come at)."""
    return json.loads(_gyrolat.presets())
