"""The DS/SS detector on a scripted contact sequence (thresholds 5 N and 20 N)."""

import numpy as np
import pytest

from trmbrl.errors import ShapeError
from trmbrl.tasks.biped.phases import DS, SS, PhaseState, PhaseThresholds, update_phase


def _run(seq, state=PhaseState(DS, 0, 0)):
    out = []
    for f in seq:
        state = update_phase(state, f)
        out.append((state.phase, state.support))
    return out


def test_scripted_step_sequence_with_hysteresis():
    # left (0) is the rear support in DS, right (1) the front swing leg
    seq = [
        (100, 60),  # DS
        (6, 100),  # support at 6 N: still DS (needs <= 5 N)
        (5, 110),  # exactly 5 N: push-off -> SS, roles swap: right supports, left swings
        (10, 110),  # swing foot brushes 10 N: hysteresis keeps SS
        (19.9, 100),  # just under 20 N: SS
        (20, 90),  # touchdown at 20 N -> DS, roles kept: right (rear) supports
        (30, 4),  # rear support unloads below 5 N -> SS, left supports now
        (120, 3),  # still SS (the old support leg, right, now swings at 3 N)
        (120, 25),  # right touchdown -> DS
    ]
    assert _run(seq) == [
        (DS, 0),
        (DS, 0),
        (SS, 1),
        (SS, 1),
        (SS, 1),
        (DS, 1),
        (SS, 0),
        (SS, 0),
        (DS, 0),
    ]


def test_no_chatter_between_thresholds():
    # forces oscillating between 5 and 20 N never switch, whatever the phase
    rng = np.random.default_rng(0)
    seq = rng.uniform(5.01, 19.99, size=(50, 2))
    assert set(_run(seq)) == {(DS, 0)}
    assert set(_run(seq, PhaseState(SS, 1, 3))) == {(SS, 1)}


def test_step_counter_and_sign():
    s = update_phase(PhaseState(DS, 1, 7), np.array([50.0, -2.0]))  # |F| is used
    assert s == PhaseState(SS, 0, 8) and s.swing == 1


def test_custom_thresholds_and_shape_error():
    th = PhaseThresholds(lift_off=1.0, touch_down=50.0)
    assert update_phase(PhaseState(DS, 0), [3.0, 80.0], th).phase == DS
    assert update_phase(PhaseState(SS, 0), [80.0, 40.0], th).phase == SS
    with pytest.raises(ShapeError):
        update_phase(PhaseState(), [1.0, 2.0, 3.0])
