"""Helpers of the resume tests: kill a run mid-way, and compare two runs' files.

The reference of every resume test is the same run executed without a kill: every trial's
metrics (bar the wall-clock plan times), step table, arrays and the last model file must
be equal.
"""

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from trmbrl.lab import results as R
from trmbrl.lab.recorder import Recorder
from trmbrl.lab.runner import execute


def run_killed_after(task, trials_written: int) -> Path:
    """Execute ``task`` until ``trials_written`` trials are on disk, then kill it (the run
    stays "running", as after a ``kill``); returns its run directory."""
    original = Recorder.log_trial

    def log_then_die(self, *args, **kwargs):
        trial = original(self, *args, **kwargs)
        if trial == trials_written - 1:
            raise KeyboardInterrupt  # propagates past the runner's error handling
        return trial

    with pytest.MonkeyPatch.context() as m:
        m.setattr(Recorder, "log_trial", log_then_die)
        with pytest.raises(KeyboardInterrupt):
            execute(task)
    return Path(task.run_dir)


def _no_wall_clock(names):
    return [n for n in names if not n.startswith("plan_time")]


def assert_same_results(a: Path, b: Path, trials: int) -> None:
    """Runs ``a`` and ``b`` recorded the same ``trials`` trials and last model."""
    ta, tb = R.load_trials(a), R.load_trials(b)
    for col in _no_wall_clock(ta):
        np.testing.assert_array_equal(ta[col], tb[col], err_msg=col)
    for trial in range(trials):
        name = R.trial_name(trial)
        sa, sb = (pq.read_table(d / R.STEPS_DIR / f"{name}.parquet").to_pydict() for d in (a, b))
        for col in _no_wall_clock(sa):
            np.testing.assert_array_equal(sa[col], sb[col], err_msg=f"{name} {col}")
        with np.load(a / R.ARRAYS_DIR / f"{name}.npz") as xa, np.load(b / R.ARRAYS_DIR / f"{name}.npz") as xb:
            for k in _no_wall_clock(xa.files):
                np.testing.assert_array_equal(xa[k], xb[k], err_msg=f"{name} {k}")
    last = R.MODELS_DIR + f"/{R.trial_name(trials - 1)}.npz"
    with np.load(a / last) as ma, np.load(b / last) as mb:
        for k in ma.files:
            np.testing.assert_array_equal(ma[k], mb[k], err_msg=k)
