"""``demo_quadratic``: a tiny seeded "learning" task for fast end-to-end tests of the tooling.

A point mass on a plane (a MuJoCo body on two slide joints) must reach the minimum
:math:`c` of an unknown quadratic cost :math:`f(x) = \\lVert x - c\\rVert^2`. Each trial it
drives from the origin towards its current estimate :math:`\\hat c` with a proportional
controller, :math:`x_{t+1} = x_t + k (\\hat c - x_t) + \\epsilon_t`, observes noisy costs
along the way, and refits the model :math:`f(x) \\approx a\\lVert x\\rVert^2 + b^\\top x + d` by
least squares on all samples so far (like the MBRL loop, Alg. 1, retrains on all data),
giving :math:`\\hat c = -b / (2a)`. The error shrinks over trials, so the plots show a
learning curve, a success rate and a workspace heatmap, at a cost of milliseconds a trial.

Not a thesis experiment; its defaults are chosen for speed. The seed fully determines
the target, the exploration noise and the observation noise.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from trmbrl.errors import ConfigError, ModelFileError
from trmbrl.lab.recorder import Recorder
from trmbrl.lab.registry import PlotSpec, register

POINT_MASS_XML = """
<mujoco model="demo_quadratic">
  <visual><global offwidth="640" offheight="480"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <camera name="top" pos="0 0 2.2" xyaxes="1 0 0 0 1 0"/>
    <geom type="plane" size="1 1 .1" rgba=".6 .6 .6 1"/>
    <site name="target" pos="{cx} {cy} .01" size=".04" rgba="0 .8 0 1"/>
    <body name="ball" pos="0 0 .05">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <geom type="sphere" size=".05" rgba=".9 .1 .1 1"/>
    </body>
  </worldbody>
</mujoco>
"""


@dataclass(frozen=True)
class DemoQuadraticConfig:
    """Settings of the demo task (defaults: fast enough for unit tests)."""

    trials: int = 8
    """Number of learning trials per run."""
    max_steps: int = 40
    """Control steps per trial."""
    dt: float = 0.1
    """Control period [s]; the collected sample time is max_steps * dt per trial."""
    gain: float = 0.25
    """Proportional gain k of the controller [-], in (0, 1]."""
    explore: float = 0.03
    """Standard deviation of the exploration noise added to each step [m]."""
    obs_noise: float = 0.02
    """Standard deviation of the noise on each observed cost [m^2]."""
    target_radius: float = 0.5
    """The hidden minimum c is drawn uniformly from [-r, r]^2 [m]."""
    success_tol: float = 0.06
    """A trial succeeds if its final distance to c is below this [m]."""
    work: int = 0
    """Extra least-squares refits per trial, to make runs slower for benchmarks [-]."""
    sleep_s: float = 0.0
    """Sleep per trial [s], to make runs last long enough for kill/resume tests."""
    fail_at_trial: int = -1
    """Raise an error at this trial (-1: never), to test failure recording."""
    crash_at_trial: int = -1
    """Hard-exit the process at this trial (-1: never), to test a worker crash."""

    def __post_init__(self):
        if self.trials < 1 or self.max_steps < 2:
            raise ConfigError(f"trials >= 1 and max_steps >= 2 required, got {self.trials}, {self.max_steps}")
        if not 0.0 < self.gain <= 1.0:
            raise ConfigError(f"gain must be in (0, 1], got {self.gain}")


@dataclass(frozen=True)
class QuadraticModel:
    """Least-squares model f(x) = a |x|^2 + b.x + d of the cost, with the data it was fit on."""

    coef: np.ndarray
    """[a, b_x, b_y, d], shape (4,)."""

    @property
    def minimum(self) -> np.ndarray:
        """Estimated minimiser -b / (2a), shape (2,) [m]; the origin if a <= 0 (not convex)."""
        a, b = self.coef[0], self.coef[1:3]
        return -b / (2.0 * a) if a > 1e-9 else np.zeros(2)

    def save(self, path: str | Path) -> None:
        """Write the coefficients to an npz file."""
        np.savez(path, coef=self.coef, version=np.array(1))

    @classmethod
    def load(cls, path: str | Path) -> QuadraticModel:
        """Read a model written by :meth:`save`."""
        with np.load(path) as data:
            if "coef" not in data.files or int(data["version"]) != 1:
                raise ModelFileError(f"{path} is not a QuadraticModel file")
            return cls(coef=data["coef"])


def fit(xs: np.ndarray, fs: np.ndarray) -> QuadraticModel:
    """Least-squares fit of the quadratic model to positions (N, 2) [m] and costs (N,)."""
    features = np.column_stack([np.sum(xs**2, axis=1), xs, np.ones(len(xs))])
    coef, *_ = np.linalg.lstsq(features, fs, rcond=None)
    return QuadraticModel(coef=coef)


def mujoco_model(config: DemoQuadraticConfig, seed: int = 0):
    """The point-mass scene for videos (the target marker is drawn at the seed's c)."""
    import mujoco

    c = _target(config, seed)
    return mujoco.MjModel.from_xml_string(POINT_MASS_XML.format(cx=c[0], cy=c[1]))


def _target(config: DemoQuadraticConfig, seed: int) -> np.ndarray:
    return np.random.default_rng([seed, 0]).uniform(-config.target_radius, config.target_radius, 2)


@register(
    "demo_quadratic",
    DemoQuadraticConfig,
    mujoco_model=mujoco_model,
    plot=PlotSpec(
        metrics=("final_error", "model_error"),
        time_column="sample_time",
        success_column="success",
        heatmaps=(("pos_0", "pos_1", "cost"),),
        headline="final_error",
    ),
)
def run(config: DemoQuadraticConfig, seed: int, rec: Recorder) -> dict:
    """Run the demo's trials, logging metrics, per-step series, qpos and the model."""
    rng = np.random.default_rng([seed, 1])
    c = _target(config, seed)
    rec.expect_trials(config.trials)
    estimate = np.zeros(2)
    xs_all, fs_all = [], []
    for trial in range(config.trials):
        if trial == config.fail_at_trial:
            raise RuntimeError(f"demo failure injected at trial {trial}")
        if trial == config.crash_at_trial:
            os._exit(3)  # like a segfault: no exception, no cleanup
        x = np.zeros((config.max_steps, 2))
        for t in range(1, config.max_steps):
            noise = rng.normal(0.0, config.explore, 2)
            x[t] = x[t - 1] + config.gain * (estimate - x[t - 1]) + noise
        cost = np.sum((x - c) ** 2, axis=1)
        observed = cost + rng.normal(0.0, config.obs_noise, config.max_steps)
        xs_all.append(x)
        fs_all.append(observed)
        model = fit(np.concatenate(xs_all), np.concatenate(fs_all))
        for _ in range(config.work):
            model = fit(np.concatenate(xs_all), np.concatenate(fs_all))
        # Prior knowledge: c lies in the box, so a poorly conditioned early fit is clipped.
        estimate = np.clip(model.minimum, -config.target_radius, config.target_radius)
        final_error = float(np.linalg.norm(x[-1] - c))
        rec.log_trial(
            {
                "final_error": final_error,
                "model_error": float(np.linalg.norm(estimate - c)),
                "mean_cost": float(cost.mean()),
                "sample_time": (trial + 1) * config.max_steps * config.dt,
                "n_samples": (trial + 1) * config.max_steps,
                "success": final_error < config.success_tol,
            },
            steps={"t": np.arange(config.max_steps) * config.dt, "pos": x, "cost": cost},
            arrays={"qpos": x, "dt": np.array(config.dt), "target": c},
            model=model,
        )
        if config.sleep_s > 0:
            time.sleep(config.sleep_s)
    return {"final_error": final_error, "success": final_error < config.success_tol}
