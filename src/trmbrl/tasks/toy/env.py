"""The fast toy task: a MuJoCo 2-DoF horizontal arm tracking a circle (thesis §3.3.2-3.3.3).

The arm is the mixing task's arm without the bowl: links of 0.35 m and 0.30 m (0.65 m in
total) rotating about vertical axes. It is velocity-controlled with a discrete acceleration
command (§3.3.2): each action entry u ∈ [-0.2, 0.2] rad/s is the change of the commanded
joint velocity over one 0.1 s step, v_cmd ← clip(v_cmd + u, ±v_max), and MuJoCo velocity
actuators track v_cmd. A trial lasts 100 steps (10 s, two laps of the 5 s circle).

Observation: [Θ (2,), Θ̇ (2,)] in rad and rad/s; :class:`trmbrl.states.arm.ArmState` turns it
into the model state of Eq. 3.8. ``info`` holds the readings: the end-effector position
``ee`` (m), the time index ``t`` and the commanded velocity ``v_cmd``. The env knows no
objective (the tracking error is a task metric, :mod:`trmbrl.tasks.toy.objective`); its
reward is 0. The episode never terminates; it truncates after ``max_steps`` steps.
"""

from __future__ import annotations

import pathlib

from trmbrl.gl import choose_backend

choose_backend()  # before MuJoCo is imported: headless render()

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from trmbrl.errors import ConfigError, ShapeError, check_action
from trmbrl.tasks.toy.arm import PlanarArm

ASSET = pathlib.Path(__file__).with_name("toy_arm.xml")
#: Default start: the end effector on the default reference circle's start, (0.45, 0.20) m.
START_XY = (0.45, 0.20)


class ToyArmEnv(gym.Env):
    """2-DoF horizontal arm with acceleration-command velocity control.

    Args:
        q0: start joint angles (2,) [rad]; default: the end effector at :data:`START_XY`.
        marker: ``t -> xy`` where to draw the reference marker (rendering only), or None.
        max_steps: steps per trial (100).
        dt: control period in s (0.1).
        u_max: bound of each acceleration command, rad/s per step (0.2).
        v_max: commanded-velocity limit, rad/s.
        init_noise: std of the initial joint-angle perturbation around the IK start, rad.
        render_mode: None or "rgb_array".
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        q0=None,
        marker=None,
        max_steps: int = 100,
        dt: float = 0.1,
        u_max: float = 0.2,
        v_max: float = 3.0,
        init_noise: float = 0.0,
        render_mode: str | None = None,
    ):
        self.q0 = PlanarArm().inverse(START_XY) if q0 is None else np.asarray(q0, float)
        if self.q0.shape != (2,):
            raise ShapeError(f"q0 must have shape (2,), got {self.q0.shape}")
        self.marker = marker
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.model = mujoco.MjModel.from_xml_path(str(ASSET))
        self.data = mujoco.MjData(self.model)
        # ~2 ms physics steps that divide the control period exactly (dt = 25 ms works too)
        self.substeps = max(1, int(round(dt / self.model.opt.timestep)))
        self.model.opt.timestep = dt / self.substeps
        self.max_steps, self.dt, self.u_max, self.v_max = int(max_steps), dt, u_max, v_max
        self.init_noise = float(init_noise)
        self.render_mode = render_mode
        self.action_space = gym.spaces.Box(-u_max, u_max, shape=(2,), dtype=np.float64)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(4,), dtype=np.float64)
        self._ee = self.model.site("ee").id
        self._ref = self.model.body("reference").mocapid[0]
        self._v_cmd = np.zeros(2)
        self._t = 0
        self._renderer = None

    def _obs(self) -> np.ndarray:
        return np.concatenate([self.data.qpos, self.data.qvel]).astype(np.float64)

    def _info(self) -> dict:
        ee = self.data.site_xpos[self._ee][:2].copy()
        if self.marker is not None:  # rendering only: the marker has no collision geometry
            self.data.mocap_pos[self._ref][:2] = self.marker(self._t)
        return {"ee": ee, "t": self._t, "v_cmd": self._v_cmd.copy()}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start on the IK solution for p*(0) at rest (plus ``init_noise``)."""
        super().reset(seed=seed)
        mujoco.mj_resetData(self.model, self.data)
        q0 = self.q0.copy()
        if self.init_noise > 0:
            q0 = q0 + self.np_random.normal(0.0, self.init_noise, size=2)
        self.data.qpos[:] = q0
        self._v_cmd = np.zeros(2)
        self._t = 0
        mujoco.mj_forward(self.model, self.data)
        return self._obs(), self._info()

    def step(self, action):
        u = check_action(action, 2)
        u = np.clip(u, -self.u_max, self.u_max)
        self._v_cmd = np.clip(self._v_cmd + u, -self.v_max, self.v_max)
        self.data.ctrl[:] = self._v_cmd
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        mujoco.mj_kinematics(self.model, self.data)  # site poses are stale after mj_step
        self._t += 1
        info = self._info()
        truncated = self._t >= self.max_steps
        return self._obs(), 0.0, False, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, 480, 640)
        self._renderer.update_scene(self.data)
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
