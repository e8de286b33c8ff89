"""toy_tracking: the recorded trial matches independent computations; a slow end-to-end run."""

from __future__ import annotations

import numpy as np
import pytest

from trmbrl.lab import registry
from trmbrl.lab import results as R
from trmbrl.lab.recorder import Recorder
from trmbrl.learning import TrialLog
from trmbrl.states.arm import ArmState
from trmbrl.tasks.toy.env import ToyArmEnv
from trmbrl.tasks.toy.experiments import ToyTrackingConfig, _trial_record, mujoco_model
from trmbrl.tasks.toy.objective import CircleTracking


def _synthetic_log(t=20, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (t, 2))
    dq = rng.normal(size=(t, 2))
    states = np.concatenate([np.sin(q), np.cos(q), dq], axis=1)
    err = rng.uniform(0.0, 0.03, t)
    nan2 = np.full((t, 2), np.nan)
    log = TrialLog(
        states=states,
        controls=rng.normal(size=(t, 2)),
        next_states=states,
        predicted_mean=states,
        predicted_var=np.ones_like(states),
        lo=-np.ones((t, 2)),
        hi=np.ones((t, 2)),
        k_s=rng.uniform(0.3, 1.0, t),
        k_t=nan2,
        plan_time=rng.uniform(0, 0.02, t),
        plan_cost=rng.normal(size=t),
        plan_iterations=np.full(t, 20),
        rewards=-err,
        actions=np.zeros((t, 2)),
        phases=np.zeros(t, int),
        extras={"tracking_error": err},
        exploration=False,
    )
    return log, q, dq, err


def test_trial_record_matches_independent_computation(tmp_path):
    cfg = ToyTrackingConfig()
    env = ToyArmEnv()
    objective = CircleTracking()
    log, q, dq, err = _synthetic_log()
    metrics, steps, arrays = _trial_record(log, ArmState(2), objective, env, 3, 120, cfg)
    assert metrics["tracking_error"] == pytest.approx(err.mean())
    assert metrics["max_tracking_error"] == pytest.approx(err.max())
    assert metrics["success"] == (err.mean() < 0.02)
    assert metrics["sample_time"] == pytest.approx(12.0) and metrics["n_samples"] == 120
    assert metrics["plan_time_p95"] == pytest.approx(np.percentile(log.plan_time, 95))
    # Eq. 3.10 recovers the angles (modulo 2 pi); FK by hand for the end effector.
    np.testing.assert_allclose(np.angle(np.exp(1j * (arrays["qpos"] - q))), 0.0, atol=1e-5)
    np.testing.assert_allclose(arrays["qvel"], dq, rtol=1e-6)
    ee = np.stack(
        [0.35 * np.cos(q[:, 0]) + 0.30 * np.cos(q.sum(1)), 0.35 * np.sin(q[:, 0]) + 0.30 * np.sin(q.sum(1))],
        axis=1,
    )
    np.testing.assert_allclose(steps["ee"], ee, atol=1e-5)
    assert arrays["mocap_pos"].shape == (20, env.model.nmocap, 3)
    np.testing.assert_allclose(arrays["mocap_pos"][5, 0, :2], objective.reference(5), atol=1e-6)
    rec = Recorder(tmp_path)
    rec.log_trial(metrics, steps=steps, arrays=arrays)
    assert set(R.load_steps(tmp_path)) >= {"ee_0", "ee_1", "tracking_error", "k_s", "lo_1"}


def test_registered_with_video_model_and_thesis_defaults():
    exp = registry.get("toy_tracking")
    cfg = exp.config_cls()
    assert (cfg.loop.trials, cfg.loop.max_steps, cfg.dt, cfg.ln_alpha_s) == (12, 100, 0.1, 6.0)
    assert mujoco_model(cfg).nq == 2 and exp.env_id == "trmbrl/ToyArm-v0"
    assert exp.wall_clock_keys == ("plan_time*",)


@pytest.mark.slow
def test_toy_tracking_learns_in_a_short_run(tmp_path):
    from trmbrl.cli import main

    out = tmp_path / "run"
    assert (
        main(
            [
                "run",
                "toy_tracking",
                "--loop.trials",
                "3",
                "--iterations",
                "20",
                "--loop.fit-restarts",
                "1",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    trials = R.load_trials(out)
    # one exploration trial leaves trial 2 seed-sensitive (0.4-4.4 cm); by trial 3 it is learnt
    assert trials["tracking_error"][0] > 0.05 and trials["tracking_error"][1:].min() < 0.02
    assert R.model_path(out, 1).exists() and not R.model_path(out, 0).exists()
    assert main(["video", str(out), "--width", "160", "--height", "120"]) == 0
    # The seed determines the run: a second run matches bit for bit, wall-clock times aside.
    again = tmp_path / "again"
    assert (
        main(
            [
                "run",
                "toy_tracking",
                "--loop.trials",
                "3",
                "--iterations",
                "20",
                "--loop.fit-restarts",
                "1",
                "--out",
                str(again),
                "--quiet",
            ]
        )
        == 0
    )
    assert R.fingerprint(out) == R.fingerprint(again)
    assert R.fingerprint(out, ignore=()) != R.fingerprint(again, ignore=())  # plan times differ
