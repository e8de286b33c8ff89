"""Per-trial scooping metrics against hand computations on small synthetic trials."""

import numpy as np
import pytest

from trmbrl.errors import ConfigError, ShapeError
from trmbrl.tasks.scooping.metrics import (
    cells_visited,
    is_success,
    top_view_distance,
    trial_metrics,
)


def _info(pos, force=0.0, target=0, outside=0, spoon=0):
    return {
        "spoon_pos": np.asarray(pos, float),
        "wrist_force_max": force,
        "particles_target": target,
        "particles_outside": outside,
        "particles_spoon": spoon,
    }


def test_top_view_distance_ignores_height():
    d = top_view_distance([[0, 0, 5.0], [3, 4, 0]], [[0, 0, 0], [0, 0, 9]])
    np.testing.assert_allclose(d, [0.0, 5.0])


def test_cells_visited_counts_distinct_1cm_cells():
    pts = [[0.001, 0.001], [0.009, 0.002], [0.011, 0.0], [-0.001, 0.0], [0.011, 0.005]]
    assert cells_visited(pts) == 3  # (0,0) twice, (1,0) twice, (-1,0)
    with pytest.raises(ConfigError):
        cells_visited(pts, cell=0.0)


def test_success_is_half_of_the_reference_transfer():
    assert is_success(12, 24) and not is_success(11, 24)
    with pytest.raises(ConfigError):
        is_success(3, 0)


def test_trial_metrics_by_hand():
    ref = np.zeros((4, 3))
    infos = [
        _info([0, 0, 0], target=5),
        _info([0.01, 0, 0], 1.0, target=5),
        _info([0.02, 0, 0], 3.0, target=9, outside=2),
        _info([0.0, 0.03, 0], 2.0, target=17, outside=3, spoon=1),
    ]
    m = trial_metrics(infos, ref, reference_transfer=20)
    d = np.array([0, 0.01, 0.02, 0.03])
    assert m["distance_mean"] == pytest.approx(d.mean())
    assert m["distance_p95"] == pytest.approx(np.percentile(d, 95))
    assert m["cells_visited"] == 4
    assert (m["transferred"], m["scattered"], m["in_spoon"]) == (12, 3, 1)
    assert m["success"]  # 12 >= 10
    assert m["force_top5"] == pytest.approx(3.0) and m["force_max"] == 3.0


def test_trial_metrics_rejects_a_short_reference():
    infos = [_info([0, 0, 0]), _info([0, 0, 0], 1.0)]
    with pytest.raises(ShapeError):
        trial_metrics(infos, np.zeros((1, 3)), 1.0)
    with pytest.raises(ShapeError):
        trial_metrics(infos[:1], np.zeros((3, 3)), 1.0)
