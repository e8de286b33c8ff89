"""``trmbrl/Scooping-v0``: a 4-DoF arm scoops particles from one container to another (§3.3.4).

The arm (base yaw + three pitch joints, :mod:`.kinematics`) is gravity-compensated
(MuJoCo ``gravcomp``) and velocity-servoed, as the thesis' hardware arm. Each action entry
u ∈ [-0.2, 0.2] rad/s is a velocity change over one 0.2 s step, the discrete acceleration
command of Eq. 3.8, applied as in mixing relative to the *measured* velocity,
v_cmd ← clip(q̇ + u, ±v_max), so that a blocked spoon does not wind up a hidden commanded
velocity (see :mod:`trmbrl.tasks.mixing.env`). Unlike mixing, the velocity set-point
ramps linearly from q̇ to v_cmd over the step's 20 physics substeps of 10 ms, so the
command is a constant acceleration u/Δt (≤ 1 rad/s²) held over the step, as a servo's
acceleration profile does; a set-point that jumps each step jolts the spoon (peak bowl
acceleration 3.3 m/s² instead of 0.25 m/s² over the reference replay, at 10 ms
resolution) and throws the particles out of it.
Torque-limited MuJoCo velocity actuators track the set-point.

The particles persist from one trial to the next, as on hardware where the mess
accumulates: ``reset`` moves only the arm back to the start pose (at rest), unless
``particle_reset="trial"`` or ``reset(options={"reset_particles": True})``; the first reset
of an env always starts from the settled pile (:func:`.model.settled_state`). The start
pose is the reference's first pose (spoon above the source container, nose down); a seed
only draws the optional ``init_noise`` of the start joint angles.

Observation: [q (4,), q̇ (4,)] in rad and rad/s (:class:`trmbrl.states.arm.ArmState` with 4
joints gives Eq. 3.8's 12-dim state). The env reports readings and computes no objective;
the reward is the number of particles that entered the target container during the step.
The episode truncates after ``max_steps`` (65) steps. ``info`` holds:

- ``t``: step index; ``v_cmd``: commanded joint velocities (4,), rad/s;
- ``spoon_pos``: bowl-floor centre (3,), m; ``spoon_rot``: spoon orientation (3, 3)
  (columns: bowl axis, lateral, bowl normal); ``spoon_pitch``: rad;
- ``wrist_force`` (3,), N, and ``wrist_torque`` (3,), N·m: the wrist F/T sensor in its own
  frame, tared for the spoon's weight as a real F/T sensor is (what remains is contact
  and inertial load); ``wrist_force_norm``: its magnitude at the end of the step;
  ``wrist_force_max``: the maximum magnitude over the step's substeps, N;
- ``particles_source``, ``particles_target``, ``particles_spoon``, ``particles_outside``:
  counts (outside = in neither container nor the spoon);
- ``particles``: centres (P, 3), m, only with ``info_particles=True``;
  ``qpos``: the full MuJoCo state (nq,), only with ``info_qpos=True``.
"""

from __future__ import annotations

import dataclasses

from trmbrl.gl import choose_backend

choose_backend()  # before MuJoCo is imported: headless render()

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from trmbrl.errors import ConfigError, check_action
from trmbrl.tasks.scooping.model import (
    NUM_ARM_JOINTS,
    SOURCE_CENTER,
    TARGET_CENTER,
    ScoopingConfig,
    build_model,
    in_container,
    particle_centres,
    settled_state,
)
from trmbrl.tasks.scooping.reference import DT, NUM_STEPS, scoop_reference

# Spoon-frame box that holds a carried particle's centre: the bowl floor (x 0.04-0.10 m,
# |y| <= 0.025 m, top at z = -0.08 m) and up to 2.5 cm above it, with 5 mm slack.
_SPOON_BOX_LO = np.array([0.035, -0.030, -0.080])
_SPOON_BOX_HI = np.array([0.105, 0.030, -0.055])


_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


class ScoopingEnv(gym.Env):
    """4-DoF velocity-servoed arm with a spoon, two containers and persistent particles.

    Args:
        config: model options (:class:`ScoopingConfig`); keyword ``options`` override it.
        max_steps: steps per trial (65, thesis §3.3.4).
        dt: control period, s (0.2); a multiple of ``config.timestep``.
        u_max: bound of each acceleration command, rad/s per step (0.2).
        v_max: commanded-velocity limit, rad/s.
        init_noise: std of the start joint-angle perturbation, rad (0).
        particle_reset: "never" (the mess accumulates over trials) or "trial".
        render_mode: None or "rgb_array".
        camera: MJCF camera that ``render`` uses ("front", "side" or "top").
        info_particles: also put the particle centres (P, 3) in ``info``.
        info_qpos: also put the full ``qpos`` (nq,) in ``info`` (to replay trials as video).
        **options: fields of :class:`ScoopingConfig` (e.g. ``num_particles=100``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(
        self,
        config: ScoopingConfig | None = None,
        max_steps: int = NUM_STEPS,
        dt: float = DT,
        u_max: float = 0.2,
        v_max: float = 3.0,
        init_noise: float = 0.0,
        particle_reset: str = "never",
        render_mode: str | None = None,
        camera: str = "front",
        info_particles: bool = False,
        info_qpos: bool = False,
        **options,
    ):
        config = ScoopingConfig() if config is None else config
        try:
            config = dataclasses.replace(config, **options)
        except TypeError as e:
            names = [f.name for f in dataclasses.fields(ScoopingConfig)]
            raise ConfigError(f"unknown Scooping option in {sorted(options)}; valid: {names}") from e
        substeps = dt / config.timestep
        if abs(substeps - round(substeps)) > 1e-9 or round(substeps) < 1:
            raise ConfigError(f"dt={dt} is not a multiple of timestep={config.timestep}")
        if particle_reset not in ("never", "trial"):
            raise ConfigError(f"particle_reset must be 'never' or 'trial', got {particle_reset!r}")
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if not (isinstance(max_steps, int) and max_steps >= 1):
            raise ConfigError(f"max_steps must be an int >= 1, got {max_steps!r}")
        self.config, self.dt, self.u_max, self.v_max = config, float(dt), float(u_max), float(v_max)
        self.substeps, self.max_steps = int(round(substeps)), max_steps
        self.init_noise, self.particle_reset = float(init_noise), particle_reset
        self.render_mode, self.camera = render_mode, camera
        self.info_particles, self.info_qpos = bool(info_particles), bool(info_qpos)
        self.reference = scoop_reference(DT)
        self._q0 = tuple(float(q) for q in self.reference.joints[0])
        self.model = build_model(config)
        self.data = mujoco.MjData(self.model)
        if camera not in [self.model.camera(i).name for i in range(self.model.ncam)]:
            raise ConfigError(f"camera {camera!r} not in the scene")
        self.action_space = gym.spaces.Box(-u_max, u_max, shape=(NUM_ARM_JOINTS,), dtype=np.float64)
        self.observation_space = gym.spaces.Box(
            -np.inf, np.inf, shape=(2 * NUM_ARM_JOINTS,), dtype=np.float64
        )
        self._tool = self.model.site("tool").id
        self._ft_site = self.model.site("wrist_ft").id
        self._spoon = self.model.body("spoon").id
        self._force = self.model.sensor("wrist_force").adr[0]
        self._torque = self.model.sensor("wrist_torque").adr[0]
        self._ref_mocap = self.model.body("reference").mocapid[0]
        # the spoon's weight and its moment about the sensor, for the tare
        self._spoon_mass = float(self.model.body_subtreemass[self._spoon])
        self._v_cmd = np.zeros(NUM_ARM_JOINTS)
        self._t, self._fresh, self._force_max = 0, True, 0.0
        self._in_target = 0
        self._renderer = None

    # --- readings -------------------------------------------------------------------
    def _obs(self) -> np.ndarray:
        n = NUM_ARM_JOINTS
        return np.concatenate([self.data.qpos[:n], self.data.qvel[:n]]).astype(np.float64)

    def _wrist_ft(self) -> tuple[np.ndarray, np.ndarray]:
        """Tared F/T in the sensor frame: the reading minus what the spoon's weight causes."""
        rot = self.data.site_xmat[self._ft_site].reshape(3, 3)
        weight = rot.T @ (self._spoon_mass * self.model.opt.gravity)  # in the sensor frame
        com = rot.T @ (self.data.subtree_com[self._spoon] - self.data.site_xpos[self._ft_site])
        f = self.data.sensordata[self._force : self._force + 3] + weight
        tau = self.data.sensordata[self._torque : self._torque + 3] + np.cross(com, weight)
        return f, tau

    def _force_norm(self) -> float:
        return float(np.linalg.norm(self._wrist_ft()[0]))

    def particle_positions(self) -> np.ndarray:
        """Particle centres (P, 3) in m."""
        return particle_centres(self.config, self.data.qpos)

    def particle_counts(self) -> dict[str, int]:
        """How many particles are in the source, the target, the spoon, and elsewhere."""
        p = self.particle_positions()
        src = in_container(p, SOURCE_CENTER, self.config)
        tgt = in_container(p, TARGET_CENTER, self.config)
        rot = self.data.xmat[self._spoon].reshape(3, 3)
        local = (p - self.data.xpos[self._spoon]) @ rot
        spoon = np.all((local >= _SPOON_BOX_LO) & (local <= _SPOON_BOX_HI), axis=1) & ~src & ~tgt
        return {
            "particles_source": int(src.sum()),
            "particles_target": int(tgt.sum()),
            "particles_spoon": int(spoon.sum()),
            "particles_outside": int(len(p) - src.sum() - tgt.sum() - spoon.sum()),
        }

    def _info(self) -> dict:
        f, tau = self._wrist_ft()
        ref_k = min(self._t, self.reference.num_steps)
        self.data.mocap_pos[self._ref_mocap] = self.reference.positions[ref_k]
        info = {
            "t": self._t,
            "v_cmd": self._v_cmd.copy(),
            "spoon_pos": self.data.site_xpos[self._tool].copy(),
            "spoon_rot": self.data.xmat[self._spoon].reshape(3, 3).copy(),
            "spoon_pitch": float(np.sum(self.data.qpos[1:NUM_ARM_JOINTS])),
            "wrist_force": f.copy(),
            "wrist_torque": tau.copy(),
            "wrist_force_norm": float(np.linalg.norm(f)),
            "wrist_force_max": self._force_max,
            **self.particle_counts(),
        }
        if self.info_particles:
            info["particles"] = self.particle_positions()
        if self.info_qpos:
            info["qpos"] = self.data.qpos.copy()
        return info

    # --- Gymnasium API --------------------------------------------------------------
    # --- what persists between trials ---------------------------------------------------
    def physics_state(self) -> np.ndarray:
        """MuJoCo's full integration state (``mjSTATE_INTEGRATION``: time, qpos, qvel, act,
        the warm start, controls, applied forces, mocap): with ``particle_reset="never"``
        the pile is the one thing a trial hands the next, so a resumed run restores it."""
        state = np.empty(mujoco.mj_stateSize(self.model, _STATE))
        mujoco.mj_getState(self.model, self.data, state, _STATE)
        return state

    def restore_physics_state(self, state: np.ndarray) -> None:
        """Put back a :meth:`physics_state` of this scene; the next ``reset`` keeps its pile."""
        state = np.asarray(state, dtype=np.float64)
        size = mujoco.mj_stateSize(self.model, _STATE)
        if state.shape != (size,) or not np.all(np.isfinite(state)):
            raise ConfigError(
                f"a physics state of this scene has {size} finite entries, got shape {state.shape}"
            )
        mujoco.mj_setState(self.model, self.data, state, _STATE)
        mujoco.mj_forward(self.model, self.data)
        self._fresh = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Move the arm to the start pose at rest; restore the particles only on request."""
        super().reset(seed=seed)
        options = {} if options is None else dict(options)
        unknown = set(options) - {"reset_particles"}
        if unknown:
            raise ConfigError(f"unknown reset option(s) {sorted(unknown)}; valid: ['reset_particles']")
        n = NUM_ARM_JOINTS
        if self._fresh or self.particle_reset == "trial" or options.get("reset_particles", False):
            qpos, qvel, warm = settled_state(self.config, self._q0)
            mujoco.mj_resetData(self.model, self.data)
            self.data.qpos[:], self.data.qvel[:] = qpos, qvel
            self.data.qacc_warmstart[:] = warm
            self._fresh = False
        q0 = np.array(self._q0)
        if self.init_noise > 0:
            q0 = q0 + self.np_random.normal(0.0, self.init_noise, size=n)
        self.data.qpos[:n], self.data.qvel[:n] = q0, 0.0
        self.data.qacc_warmstart[:n] = 0.0
        self.data.ctrl[:] = 0.0
        self._v_cmd, self._t = np.zeros(n), 0
        mujoco.mj_forward(self.model, self.data)
        self._force_max = self._force_norm()
        info = self._info()
        self._in_target = info["particles_target"]
        return self._obs(), info

    def step(self, action):
        u = np.clip(check_action(action, NUM_ARM_JOINTS), -self.u_max, self.u_max)
        start = self.data.qvel[:NUM_ARM_JOINTS].copy()
        self._v_cmd = np.clip(start + u, -self.v_max, self.v_max)
        force_max = 0.0
        for i in range(self.substeps):
            # the command is an acceleration held over the step: v_cmd ramps to its target
            self.data.ctrl[:] = start + (self._v_cmd - start) * ((i + 1) / self.substeps)
            mujoco.mj_step(self.model, self.data)
            # sensors and site frames are those of the substep's start; take them as they come
            force_max = max(force_max, self._force_norm())
        # fresh poses for the readings; the F/T reading stays the last substep's (10 ms old)
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        self._force_max = force_max
        self._t += 1
        info = self._info()
        reward = float(info["particles_target"] - self._in_target)
        self._in_target = info["particles_target"]
        return self._obs(), reward, False, self._t >= self.max_steps, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, 480, 640)
        self._renderer.update_scene(self.data, camera=self.camera)
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
