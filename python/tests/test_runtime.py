"""How the module runs: it releases the GIL, stops on Ctrl-C within a
second, reports progress, and gives the same bits on any thread count."""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
import types

import numpy as np
import pandas as pd
import pytest

import gyrolat

# Far more trials than any test waits for (minutes of work).
LONG = 1_000_000_000


def interrupted(call, after_s: float) -> float:
    """Sends SIGINT `after_s` into `call`, which must raise KeyboardInterrupt:
    the seconds from the signal to the exception."""
    sent = []

    def interrupt():
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(after_s, interrupt)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
    finally:
        timer.cancel()
    return time.monotonic() - sent[0]


def test_ctrl_c_raises_keyboard_interrupt_within_a_second():
    took = interrupted(lambda: gyrolat.point(45, preset="tactical_fog", trials=LONG), 1.0)
    assert took < 1.0, f"KeyboardInterrupt {took:.2f} s after SIGINT"
    # The interpreter goes on, and the stopped run holds no worker: a
    # short run after it takes its usual time.
    t1 = time.monotonic()
    df = gyrolat.point(45, preset="tactical_fog", trials=2000)
    assert len(df) > 0 and time.monotonic() - t1 < 5


def test_ctrl_c_stops_a_sweep_and_an_allan_bootstrap():
    study = {"trials": LONG, "grid": {"lat_deg": [10, 20], "az_deg": [0]}, "sensor": {"noise_deg_h": 0.01}}
    assert interrupted(lambda: gyrolat.sweep(study), 0.5) < 1.0
    x = (np.arange(200_000) * 7919 % 104729) / 1e3
    assert interrupted(lambda: gyrolat.allan(x, 100, bootstrap=1000), 0.5) < 1.0


def test_the_gil_is_released_while_a_run_computes():
    ticks = 0
    done = threading.Event()

    def run():
        gyrolat.point(45, preset="tactical_fog", trials=3_000_000, threads=1)
        done.set()

    t = threading.Thread(target=run)
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    # The run takes a good part of a second; with the GIL held this thread
    # would not have run at all meanwhile.
    assert ticks > 50


def test_progress_counts_every_trial(monkeypatch):
    bars = []

    class Bar:
        def __init__(self, total, **kw):
            self.total, self.n, self.closed = total, 0, False
            bars.append(self)

        def update(self, k):
            assert k >= 0
            self.n += k

        def close(self):
            self.closed = True

    fake = types.ModuleType("tqdm.auto")
    fake.tqdm = Bar
    monkeypatch.setitem(sys.modules, "tqdm", types.ModuleType("tqdm"))
    monkeypatch.setitem(sys.modules, "tqdm.auto", fake)
    df = gyrolat.point(45, preset="tactical_fog", trials=30_000, progress=True)
    assert len(bars) == 1 and bars[0].closed
    assert bars[0].n == bars[0].total == 30_000
    assert df["trials"].eq(30_000).all()
    # Off when asked, and where no terminal or notebook shows it.
    gyrolat.point(45, preset="tactical_fog", trials=1000, progress=False)
    gyrolat.point(45, preset="tactical_fog", trials=1000)
    assert len(bars) == 1
    # First order only plans no trial: no bar.
    gyrolat.point(45, preset="tactical_fog", trials=0, progress=True)
    assert len(bars) == 1


def test_the_same_bits_on_any_number_of_threads():
    one = gyrolat.point(30, preset="tactical_mems", trials=40_000, seed=3, threads=1)
    two = gyrolat.point(30, preset="tactical_mems", trials=40_000, seed=3, threads=2)
    pd.testing.assert_frame_equal(one, two, check_exact=True)
    assert gyrolat.fig2(trials=300, threads=1).equals(gyrolat.fig2(trials=300, threads=2))
