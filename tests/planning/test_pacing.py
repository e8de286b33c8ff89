"""IterationPacer: the affine job-time fit, the count it picks, and its errors."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from trmbrl.errors import ConfigError
from trmbrl.planning.pacing import IterationPacer


@given(
    overhead=st.floats(1e-4, 5e-3),
    per_it=st.floats(1e-5, 3e-3),
    seconds=st.floats(1e-3, 0.05),
    cap=st.integers(1, 500),
)
def test_the_count_is_the_largest_that_fits(overhead, per_it, seconds, cap):
    pacer = IterationPacer(cap=max(cap, 2), safety=0.9)
    pacer.calibrate(2, overhead + 2 * per_it, 20, overhead + 20 * per_it)
    assert math.isclose(pacer.overhead_s, overhead, rel_tol=1e-6, abs_tol=1e-12)
    assert math.isclose(pacer.per_iteration_s, per_it, rel_tol=1e-6)
    k = pacer.iterations_for(seconds)
    assert 1 <= k <= pacer.cap
    room = 0.9 * seconds
    if k > 1:  # k fits (up to float rounding) ...
        assert overhead + k * per_it <= room * (1 + 1e-9)
    if k < pacer.cap:  # ... and k + 1 does not
        assert overhead + (k + 1) * per_it > room * (1 - 1e-9)


def test_observe_tracks_a_slower_machine():
    pacer = IterationPacer(cap=100, smoothing=0.5)
    pacer.calibrate(1, 1.5e-3, 11, 6.5e-3)  # overhead 1 ms, 0.5 ms per iteration
    before = pacer.iterations_for(0.02)
    for _ in range(30):  # iterations now cost 1 ms: 10 of them take 11 ms
        pacer.observe(10, 11e-3)
    assert math.isclose(pacer.per_iteration_s, 1e-3, rel_tol=1e-3)
    assert pacer.iterations_for(0.02) < before
    assert pacer.iterations_for(0.02) == math.floor((0.85 * 0.02 - 1e-3) / 1e-3)


def test_no_time_left_still_plans_one_iteration():
    pacer = IterationPacer(cap=10)
    pacer.calibrate(1, 2e-3, 5, 4e-3)
    assert pacer.iterations_for(-0.01) == 1
    assert pacer.iterations_for(1.0) == 10


def test_noisy_calibration_never_gives_free_iterations():
    pacer = IterationPacer(cap=50)
    pacer.calibrate(1, 5e-3, 16, 4e-3)  # the larger job timed faster: noise
    assert pacer.per_iteration_s > 0 and pacer.overhead_s >= 0
    assert pacer.iterations_for(0.025) < 50 or pacer.predicted_s(50) <= 0.85 * 0.025


def test_errors_name_the_value():
    with pytest.raises(ConfigError, match="0"):
        IterationPacer(cap=0)
    with pytest.raises(ConfigError, match="1.5"):
        IterationPacer(cap=5, safety=1.5)
    pacer = IterationPacer(cap=5)
    with pytest.raises(ConfigError, match="before calibrate"):
        pacer.iterations_for(0.01)
    with pytest.raises(ConfigError, match="k_small"):
        pacer.calibrate(4, 1e-3, 4, 2e-3)
    with pytest.raises(ConfigError, match="nan"):
        pacer.calibrate(1, float("nan"), 4, 2e-3)


def _overrun_share(pacer, rng, jobs=3000, budget=0.025):
    """Simulated jobs: the true time is 1 ms + 0.6 ms per iteration times a heavy-tailed
    factor (lognormal, sd 0.15, and 1.6x in 3 % of jobs); the share that overran ``budget``."""
    over = 0
    for _ in range(jobs):
        k = pacer.iterations_for(budget)
        noise = rng.lognormal(0.0, 0.15) * (1.6 if rng.random() < 0.03 else 1.0)
        seconds = (1e-3 + 0.6e-3 * k) * noise
        over += seconds > budget
        pacer.observe(k, seconds)
    return over / jobs


def test_a_tail_pacer_overruns_about_one_minus_q_of_its_jobs():
    """Monte Carlo: budgeting for the mean overruns ~40 % of the jobs; the 0.98 tail ~2 %."""
    import numpy as np

    shares = {}
    for tail in (None, 0.98):
        pacer = IterationPacer(cap=200, safety=1.0, tail=tail)
        pacer.calibrate(1, 1.6e-3, 16, 10.6e-3)
        shares[tail] = _overrun_share(pacer, np.random.default_rng(0))
    assert shares[None] > 0.25, shares
    assert 0.005 < shares[0.98] < 0.04, shares


def test_the_tail_margin_is_the_quantile_of_the_observed_ratios():
    import numpy as np

    pacer = IterationPacer(cap=100, tail=0.9, window=50, min_samples=10)
    pacer.calibrate(1, 1.5e-3, 11, 6.5e-3)  # overhead 1 ms, 0.5 ms per iteration
    rng = np.random.default_rng(1)
    ratios = []
    for i in range(80):
        k = int(rng.integers(5, 30))
        assert pacer.margin == (1.0 if i < 10 else max(np.quantile(ratios[-50:], 0.9), 1.0))
        seconds = pacer.predicted_s(k) * rng.uniform(0.8, 1.5)
        ratios.append(seconds / pacer.predicted_s(k))
        pacer.observe(k, seconds)
    m = pacer.margin
    assert m > 1.2
    k = pacer.iterations_for(0.02)
    assert pacer.predicted_s(k) * m <= 0.85 * 0.02 < pacer.predicted_s(k + 1) * m


def test_tail_errors_name_the_value():
    with pytest.raises(ConfigError, match="1.0"):
        IterationPacer(cap=5, tail=1.0)
    with pytest.raises(ConfigError, match="300"):
        IterationPacer(cap=5, window=256, min_samples=300)
