"""Learn the toy task from scratch: a 2-DoF arm tracks a 0.1 m circle (thesis §3.3, Alg. 1).

Every piece is a public object, following the thesis' §5.2 recipe:

1. a standard state for dynamics learning - the env's joint angles and velocities;
2-3. the task-relevant reformulated state - Eq. 3.8, [sin Θ, cos Θ, Θ̇] (``ArmState``);
4. a reference and objective on that state - Eq. 3.9 circle tracking (``CircleTracking``);
5. a task-relevant control space - uncertainty-aware, Eq. 3.5-3.7 (``UncertaintyAware``).

Run:  python examples/toy_tracking.py --trials 8 --seed 0
(minutes on 2 cores; the per-trial LGM-FF hyperparameter fit dominates the run time)
"""

from __future__ import annotations

import argparse
import math
import time

import gymnasium as gym
import numpy as np

import trmbrl  # noqa: F401  (registers the ids)
from trmbrl.learning import LoopConfig, Phase, Task, learn
from trmbrl.planning import Budget, GradientOptimizer, UncertaintyAware
from trmbrl.states.arm import ArmState
from trmbrl.tasks.toy.objective import CircleTracking


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=8)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--save", type=str, default=None, help="save the trial logs to this .npz")
    a = p.parse_args()

    env = gym.make("trmbrl/ToyArm-v0").unwrapped  # 1. the robot (any Gymnasium env)
    state = ArmState(num_joints=2)  # 2-3. Eq. 3.8
    objective = CircleTracking(dt=0.1)  # 4. Eq. 3.9 on a 5 s, 0.1 m circle
    space = UncertaintyAware.create(  # 5. Eq. 3.5-3.7, ln α = 6
        -0.2,
        0.2,
        alpha_s=math.exp(6),
        alpha_t=math.exp(6),
        beta_s=0.3,
        gamma_t=0.2,
        position_indices=state.position_indices,
        velocity_indices=state.velocity_indices,
    )
    phase = Phase.create(
        objective,
        space,
        horizon=3,
        steps_ahead=1,  # plan u_{t+1} meanwhile
        optimizer=GradientOptimizer(Budget(iterations=20, time_s=0.025)),
    )
    task = Task.single(
        env, state, phase, log_keys=("tracking_error",), step_metrics=objective.step_metrics
    )  # the tracking error: a task metric
    config = LoopConfig(
        trials=a.trials, max_steps=100, num_frequencies=32, seed=a.seed
    )  # M = 2·32 + 1 = 65 features

    logs = {}
    tic = time.perf_counter()

    def report(i, log, models):
        err = log.extras["tracking_error"]
        kind = "random exploration" if log.exploration else f"K_s mean {np.mean(log.k_s):.3f}"
        print(
            f"trial {i:2d}: mean tracking error {100 * err.mean():6.2f} cm ({kind}), "
            f"plan p50 {1e3 * np.median(log.plan_time):5.1f} ms, {time.perf_counter() - tic:5.1f} s"
        )
        logs.update({f"trial{i}.{k}": v for k, v in log.as_dict().items()})

    result = learn(task, config, on_trial_end=report)
    best = min(t.extras["tracking_error"].mean() for t in result.trials)
    print(f"best mean tracking error {100 * best:.2f} cm after {len(result.dataset)} samples")
    if a.save:
        np.savez(a.save, **logs)


if __name__ == "__main__":
    main()
