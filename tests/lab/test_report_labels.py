"""``trmbrl plot`` curves: titles and axes from the experiment's labels, trials from 1."""

import types

import numpy as np
import pyarrow as pa
import pytest

import trmbrl.tasks.mixing.experiments  # noqa: F401  (registers the experiments)
import trmbrl.tasks.scooping.experiments  # noqa: F401
from trmbrl.lab import registry, report
from trmbrl.lab import results as R
from trmbrl.lab.registry import PlotSpec

LABEL = "top-view distance to the reference, 95th percentile [m]"


def test_curves_use_the_experiments_labels_and_number_trials_from_one(tmp_path, monkeypatch):
    run = tmp_path / "runs" / "space=fixed" / "seed_000"
    R.atomic_write_json(
        run / R.CONFIG,
        {"config": {"space": "fixed"}, "seed": 0, "experiment": "labelled", "setting": "space=fixed"},
    )
    R.atomic_write_parquet(run / R.TRIALS, pa.table({"trial": np.arange(3), "distance_p95": [0.3, 0.2, 0.1]}))
    spec = PlotSpec(metrics=("distance_p95",), labels=(("distance_p95", LABEL),))
    monkeypatch.setattr(registry, "get", lambda name: types.SimpleNamespace(plot=spec))
    drawn = {}

    def capture(fig, path, dpi=120):
        drawn[path.name] = fig.axes[0]
        return path

    monkeypatch.setattr(report, "save_figure", capture)
    report.make_report(tmp_path, out=tmp_path / "figures")
    ax = drawn["distance_p95_vs_trial.png"]
    assert " ".join(ax.get_ylabel().split()) == LABEL  # wrapped to fit the axis
    title = "top-view distance to the reference, 95th percentile: mean ± 95 % CI over seeds"
    assert " ".join(ax.get_title().split()) == title
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), [1, 2, 3])
    assert PlotSpec().label("anything") == "anything"  # no label: the column name


@pytest.mark.parametrize("name", ["fig3_6", "fig3_7", "fig3_8", "fig3_14", "fig3_15"])
def test_every_drawn_metric_of_the_arm_figures_has_a_label_with_a_unit(name):
    spec = registry.get(name).plot
    for metric in spec.metrics:
        assert spec.label(metric) != metric and spec.label(metric).endswith("]"), metric
