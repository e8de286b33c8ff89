"""fig3_6/7/8: registration, the per-trial record against independent computation, and a
slow end-to-end run."""

import numpy as np
import pytest

from trmbrl.lab import registry
from trmbrl.lab.recorder import NullRecorder
from trmbrl.learning import LoopConfig, TrialLog
from trmbrl.tasks.mixing.experiments import MixingRunConfig, _trial_record, mujoco_model, run_mixing
from trmbrl.tasks.mixing.task import make_mixing


def test_registered_with_env_and_plots():
    for name in ("fig3_6", "fig3_7", "fig3_8"):
        exp = registry.get(name)  # the CLI dispatches by name: one config class for all three
        assert exp.env_id == "trmbrl/Mixing-v0" and exp.config_cls is MixingRunConfig
    assert registry.get("fig3_8").plot.heatmaps == (
        ("tip_0", "tip_1", "stick_force"),
        ("tip_0", "tip_1", "tip_speed"),
    )
    assert mujoco_model(MixingRunConfig()).nq == 2  # no particles unless record_qpos
    assert mujoco_model(MixingRunConfig(num_particles=5, record_qpos=True)).nq == 2 + 3 * 5  # slide joints


def test_trial_record_matches_independent_computation():
    task = make_mixing(num_particles=5)
    rng = np.random.default_rng(0)
    t = 100
    q = rng.uniform(-np.pi, np.pi, (t, 2))
    states = np.concatenate([np.sin(q), np.cos(q), rng.normal(size=(t, 2))], axis=1)
    err = rng.uniform(0, 0.05, t)
    force = rng.exponential(3.0, t)
    k_s = np.r_[np.nan, rng.uniform(0.3, 1.0, t - 1)]
    nan2 = np.full((t, 2), np.nan)
    log = TrialLog(
        states=states,
        controls=rng.normal(size=(t, 2)),
        next_states=states,
        predicted_mean=states,
        predicted_var=np.ones_like(states),
        lo=-np.ones((t, 2)),
        hi=np.ones((t, 2)),
        k_s=k_s,
        k_t=nan2,
        plan_time=np.zeros(t),
        plan_cost=np.zeros(t),
        plan_iterations=np.zeros(t),
        rewards=-err,
        actions=np.zeros((t, 2)),
        phases=np.zeros(t, int),
        exploration=False,
        extras={
            "tracking_error": err,
            "stick_force_max": force,
            "stick_tip_speed_max": rng.uniform(0, 1, t),
            "stick_tip": rng.normal(size=(t, 3)),
            "particles_in_bowl": np.ones(t, bool),
        },
    )
    metrics, steps, arrays = _trial_record(log, task, task.phases["main"].loss, 3, MixingRunConfig())
    top5 = np.sort(force)[-5:].mean()
    assert metrics["force_top5"] == pytest.approx(top5)
    assert metrics["force_top3"] == pytest.approx(np.sort(force)[-3:].mean())
    assert metrics["force_top10"] == pytest.approx(np.sort(force)[-10:].mean())
    assert metrics["tracking_error"] == pytest.approx(err.mean())
    assert metrics["k_s_mean"] == pytest.approx(np.mean(k_s[1:]))
    assert metrics["particles_in_bowl"] and not metrics["exploration"]
    np.testing.assert_allclose(np.angle(np.exp(1j * (arrays["qpos"] - q))), 0.0, atol=1e-6)
    np.testing.assert_allclose(steps["tip"], log.extras["stick_tip"][:, :2])
    assert arrays["mocap_pos"].shape == (t, 1, 3)


@pytest.mark.slow
def test_end_to_end_short_run_learns_something():
    rec = NullRecorder()
    loop = LoopConfig(trials=3, max_steps=50, fit_restarts=1)
    out = run_mixing(MixingRunConfig(num_particles=30, loop=loop), 0, rec)
    trials = rec.trials
    assert len(trials) == 3 and all(t["particles_in_bowl"] for t in trials)
    assert trials[-1]["tracking_error"] < trials[0]["tracking_error"]
    assert np.isfinite(out["force_top5"])
