"""MuJoCo model of the simulated mixing task (thesis §3.3.3), built from options.

The arm, stick and force sensing come from ``mixing.xml``; this module adds the bowl (a
flat bottom plus a ring of thick box walls, all fixed to the world) and the particles
(free spheres), sets the solver and contact options chosen for speed with 900 particles,
and settles the particles (:func:`settled_state`, cached per configuration).

Choices (measured with ``benchmarks/bench_mixing.py``):

- **Solver:** CG, 30 iterations. With 900 particles nv = 2 702 and the pile has about
  4 000 contacts; Newton's nv x nv factorisation is far slower there, and PGS at 10 sweeps
  costs the same as CG at 30 (its J M^-1 J^T projection takes a sixth of the step). Fewer
  CG iterations (25) leave the deep pile's contacts unconverged: 4 mm into the wall.
- **Timestep 10 ms** (10 substeps per 0.1 s control step), ``implicitfast``: the stick
  moves about 1 cm per substep at 1 m/s, below the particle radius plus the stick radius
  (2.5 cm), and the walls are 8 cm thick, so nothing tunnels. Settling, where particles
  fall onto the pile at ~3 m/s, runs at 5 ms and 50 iterations instead (once, cached).
- **Particle joints:** three slide joints per particle (translation only) by default,
  not a free joint: nv drops from 5 402 to 2 702 and each contact row touches 6 instead of
  12 dofs, which makes the step faster (benchmarks/bench_mixing.py). Particles then slide
  but do not roll; with
  frictionless particle-particle contacts rotation only mattered at the bowl and stick.
  ``particle_dofs=6`` keeps free joints.
- **Contacts:** pyramidal cone; particle-particle contacts are frictionless (condim 1, one
  constraint row instead of four), so the pile flows like a dense granular fluid that the
  stick pushes through; particle-bowl and particle-stick contacts keep friction (condim
  3). Only the stick, the bowl and the particles collide (the arm links have contype 0).
- **Actuators** are torque-limited (8 Nm, a small servo), so the arm cannot crush
  particles through the wall however hard the planner commands.

Units: m, kg, s, N.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import pathlib

from trmbrl.gl import choose_backend

choose_backend()  # before MuJoCo is imported: headless render()

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from trmbrl.errors import ConfigError
from trmbrl.tasks.toy.arm import PlanarArm

ASSET = pathlib.Path(__file__).with_name("mixing.xml")

# z of the bowl's inner bottom; the stick tip is at 0.6 - 0.5 = 0.1 m, 5 cm above it.
BOTTOM_Z = 0.05
WALL_TOP_Z = 0.58
STICK_TIP_Z = 0.1
WALL_THICKNESS = 0.08
N_WALLS = 32
SETTLE_TOP_Z = 1.6
#: Arm drives. ``servo``: a MuJoCo velocity actuator (k_v 40 / 30 Nm s/rad) tracks the
#: commanded velocity, so particle forces barely move the joints. ``series_elastic``: see
#: :data:`SEA_NOTE`.
ARMS = ("servo", "series_elastic")
#: Stiffness of the series-elastic joints, Nm/rad. HEBI states (forum answer by HEBI's
#: site admin, forums.hebi.us/viewtopic.php?f=3&t=16, 2019) that X-series actuators since
#: early 2019 are non-linear: about 30-70 Nm/rad around zero load, rising to 300-1000 Nm/rad
#: at full load (earlier revisions: linear, 70-170 Nm/rad). Stirring loads are small
#: (the bowl's top-5 % stick force is ~7 N, ~4 Nm at the shoulder, against the X5-9's 9 Nm
#: stall torque), so the linear spring takes the middle of the low-load range, 50 Nm/rad.
SEA_STIFFNESS = 50.0
#: Damping ratio of each series spring. No datasheet value exists; 10 %, as the biped's
#: series springs (``trmbrl.tasks.biped.model``).
SEA_DAMPING_RATIO = 0.1
SEA_NOTE = """The series-elastic arm: each joint's motor is an ideal velocity source whose
angle θ_m integrates the command (MuJoCo ``dyntype="integrator"``, θ_m in ``data.act``); a
spring of stiffness k and damping b joins it to the link, τ = k(θ_m - θ) - bθ̇, within the
servo's ±8 Nm. A blocked link stalls the motor: θ_m stays within ±8 Nm / k of θ (the env
clamps it after every physics step), so the spring never winds past the motor's torque.
The encoders read the link (output) side, so Θ and Θ̇ of Eq. 3.8 include the spring's
deflection and θ_m stays unobserved, as on the HEBI arm the thesis emulates
(lines 475, 482)."""

SETTLE_TIMESTEP = 0.005
SETTLE_ITERATIONS = 50


@dataclasses.dataclass(frozen=True)
class MixingConfig:
    """Options of the mixing model (defaults: thesis §3.3.3).

    Attributes:
        num_particles: particle count (900).
        particle_diameter: m (0.03).
        total_mass: kg, of all particles together (9).
        bowl_diameter: inner diameter, m (0.24).
        bowl_center: xy of the bowl, m; the default circle's centre (0.40, 0.20).
        timestep: physics step, s; must divide the 0.1 s control period.
        iterations: CG solver iterations per physics step.
        particle_condim: contact dimension between particles (1: frictionless).
        friction: sliding friction of the stick/bowl contacts with particles.
        sleep: let resting particles sleep (MuJoCo sleeping islands; off: the pile is one
            contact island that the moving stick keeps awake).
        settle_time: simulated settling time before the cached initial state, s.
        settle_seed: seed of the initial particle jitter (part of the cache key).
        particle_dofs: 3 (translation only: three slide joints, qpos = centre) or 6 (free
            joints, so particles also roll). 3 halves nv and the nonzeros per contact row.
        bottom_z: z of the bowl's inner bottom, m (the stick tip is at 0.1 m).
        rim_z: z of the top of the bowl's wall, m.
        arm: ``"servo"``, the stiff velocity servo every result before issue 15 used, or
            ``"series_elastic"``, HEBI X-series-like series elasticity (:data:`SEA_NOTE`).
        arm_stiffness: spring stiffness of each series-elastic joint, Nm/rad.
        arm_damping_ratio: damping ratio of each series spring with the link inertia it
            carries with the arm stretched out (q = 0, the shoulder's largest inertia).
    """

    num_particles: int = 900
    particle_diameter: float = 0.03
    total_mass: float = 9.0
    bowl_diameter: float = 0.24
    bowl_center: tuple[float, float] = (0.40, 0.20)
    timestep: float = 0.01
    iterations: int = 30
    particle_condim: int = 1
    friction: float = 0.5
    sleep: bool = False
    settle_time: float = 1.5
    settle_seed: int = 0
    particle_dofs: int = 3
    bottom_z: float = BOTTOM_Z
    rim_z: float = WALL_TOP_Z
    arm: str = "servo"
    arm_stiffness: float = SEA_STIFFNESS
    arm_damping_ratio: float = SEA_DAMPING_RATIO

    def __post_init__(self):
        if self.arm not in ARMS:
            raise ConfigError(f"arm must be one of {ARMS}, got {self.arm!r}")
        if not (self.arm_stiffness > 0 and self.arm_damping_ratio >= 0):
            raise ConfigError(
                f"need arm_stiffness > 0 and arm_damping_ratio >= 0, got "
                f"{self.arm_stiffness!r}, {self.arm_damping_ratio!r}"
            )
        if not (isinstance(self.num_particles, int) and self.num_particles >= 0):
            raise ConfigError(f"num_particles must be an int >= 0, got {self.num_particles!r}")
        for name in ("particle_diameter", "total_mass", "bowl_diameter", "timestep", "settle_time"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if self.particle_diameter >= 0.5 * self.bowl_diameter:
            raise ConfigError(
                f"particle_diameter={self.particle_diameter} m does not fit a bowl of {self.bowl_diameter} m"
            )
        if self.particle_condim not in (1, 3):
            raise ConfigError(f"particle_condim must be 1 or 3, got {self.particle_condim!r}")
        if self.particle_dofs not in (3, 6):
            raise ConfigError(f"particle_dofs must be 3 or 6, got {self.particle_dofs!r}")
        if not (isinstance(self.iterations, int) and self.iterations >= 1):
            raise ConfigError(f"iterations must be an int >= 1, got {self.iterations!r}")
        if not (0.0 < self.bottom_z < STICK_TIP_Z):
            raise ConfigError(f"bottom_z={self.bottom_z!r} m must lie in (0, {STICK_TIP_Z}): the stick tip")
        if not (self.bottom_z + self.particle_diameter < self.rim_z < SETTLE_TOP_Z):
            raise ConfigError(
                f"rim_z={self.rim_z!r} m must lie above bottom_z + one particle "
                f"({self.bottom_z + self.particle_diameter:.3f}) and below {SETTLE_TOP_Z}"
            )

    @property
    def particle_mass(self) -> float:
        """kg per particle."""
        return self.total_mass / max(self.num_particles, 1)


#: Named scenes. ``cylinder``: the thesis' literal numbers (900 x 0.03 m in a 0.24 m bowl,
#: which only fits as a 0.5 m-deep column: the stick is buried, its force is drag; the
#: committed results before issue 15 use it). ``bowl``: a shallow bowl whose rim the stick
#: can reach (line 556, Fig. 3.8): the same 900 particles and 9 kg, 0.015 m across, settle to
#: a bed 5.6 cm deep (95th percentile of the particle tops); the bottom sits 3 cm below the
#: stick tip so the tip stirs mid-bed without touching it (lines 514, 570), and the rim
#: stands 8 cm above the bottom, 2.4 cm above the bed. Neither depth is in the thesis.
_BOWL = {"particle_diameter": 0.015, "bottom_z": STICK_TIP_Z - 0.03, "rim_z": STICK_TIP_Z - 0.03 + 0.08}
SCENES: dict[str, dict] = {
    "cylinder": {},
    "bowl": _BOWL,
    # the bowl stirred by the HEBI-like series-elastic arm (issue 15, item 2)
    "bowl_sea": {**_BOWL, "arm": "series_elastic"},
}


def scene_config(scene: str = "cylinder", particle_diameter: float | None = None, **options) -> MixingConfig:
    """The :class:`MixingConfig` of a named scene (:data:`SCENES`), with ``options`` on top;
    ``particle_diameter=None`` keeps the scene's."""
    if scene not in SCENES:
        raise ConfigError(f"unknown mixing scene {scene!r}; valid: {sorted(SCENES)}")
    if particle_diameter is not None:
        options["particle_diameter"] = particle_diameter
    return MixingConfig(**{**SCENES[scene], **options})


def initial_particle_positions(config: MixingConfig, keep_out_xy) -> np.ndarray:
    """Loose hexagonal stack of particle centres (num_particles, 3) in m, before settling.

    Columns within a particle radius plus 1 cm of ``keep_out_xy`` (the stick) are left
    empty so the stick starts clear; a 1 mm jitter (``settle_seed``) breaks the symmetry.
    """
    if config.num_particles == 0:
        return np.zeros((0, 3))
    d = config.particle_diameter
    spacing = 1.08 * d
    r_max = 0.5 * config.bowl_diameter - 0.5 * d - 0.002
    cx, cy = config.bowl_center
    ij = np.arange(-int(r_max / spacing) - 1, int(r_max / spacing) + 2)
    gx, gy = np.meshgrid(ij, ij, indexing="ij")
    x = spacing * (gx + 0.5 * (gy % 2))
    y = spacing * gy * math.sqrt(3) / 2
    ok = x**2 + y**2 <= r_max**2
    ok &= (x + cx - keep_out_xy[0]) ** 2 + (y + cy - keep_out_xy[1]) ** 2 > (0.5 * d + 0.02) ** 2
    layer = np.stack([x[ok] + cx, y[ok] + cy], axis=-1)
    if len(layer) == 0:
        raise ConfigError("no particle fits between the bowl wall and the stick")
    n_layers = -(-config.num_particles // len(layer))
    z = config.bottom_z + 0.5 * d + 0.001 + spacing * np.arange(n_layers)
    pos = np.concatenate([np.column_stack([layer, np.full(len(layer), zk)]) for zk in z])
    rng = np.random.default_rng(config.settle_seed)
    pos = pos[: config.num_particles] + rng.uniform(-1e-3, 1e-3, (config.num_particles, 3))
    return pos


def set_solver_options(spec: mujoco.MjSpec, config) -> None:
    """The granular scenes' solver: CG with ``config.iterations``, a pyramidal cone, and
    MuJoCo's sleeping of resting bodies when ``config.sleep`` (mixing's and scooping's)."""
    opt = spec.option
    opt.timestep = config.timestep
    opt.solver = mujoco.mjtSolver.mjSOL_CG
    opt.iterations = config.iterations
    opt.ls_iterations = 10
    opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    if config.sleep:
        opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)


def add_particle(world, i: int, config, rgba, free_at=(0.0, 0.0, 0.0)) -> None:
    """Add particle ``i``: a sphere of ``config.particle_diameter`` on a free joint (6 dofs),
    or on three slide joints at the origin, so that a slide qpos is the absolute centre.

    ``config`` is a :class:`MixingConfig` or any config with its particle fields (scooping's).
    A free body starts at ``free_at``; a sliding one at the origin, placed by its qpos.
    """
    if config.particle_dofs == 6:
        body = world.add_body(name=f"particle{i}", pos=list(map(float, free_at)))
        body.add_freejoint()
    else:
        body = world.add_body(name=f"particle{i}", pos=[0, 0, 0])
        for axis in np.eye(3):
            body.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis.tolist())
    body.add_geom(
        name=f"particle{i}",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[0.5 * config.particle_diameter, 0, 0],
        mass=config.particle_mass,
        contype=1,
        conaffinity=1,
        condim=config.particle_condim,
        friction=[config.friction, 0.005, 1e-4],
        rgba=rgba,
    )


def build_model(config: MixingConfig, keep_out_xy=(0.45, 0.20)) -> tuple[mujoco.MjModel, np.ndarray]:
    """Compile the mixing model.

    Args:
        config: model options.
        keep_out_xy: stick xy (m) at the start pose; particles start clear of it.

    Returns:
        The model and the pre-settling positions (P, 3). Free-joint particles start there;
        slide-joint ones have qpos0 = 0 (their qpos is the absolute centre), so set
        ``qpos[2:] = positions.ravel()`` as :func:`settled_state` does. Their body at the
        origin keeps qpos bit-identical to the centre, which keeps runs reproducible.
    """
    spec = mujoco.MjSpec.from_file(str(ASSET))
    set_solver_options(spec, config)
    world = spec.worldbody
    cx, cy = config.bowl_center
    r_in = 0.5 * config.bowl_diameter
    wall_geom = dict(
        contype=1,
        conaffinity=1,
        condim=3,
        friction=[config.friction, 0.005, 1e-4],
        rgba=[0.75, 0.75, 0.8, 0.35],
    )
    world.add_geom(
        name="bowl_bottom",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[cx, cy, config.bottom_z - 0.1],
        size=[r_in + WALL_THICKNESS, r_in + WALL_THICKNESS, 0.1],
        **wall_geom,
    )
    half_h = 0.5 * (config.rim_z - config.bottom_z + 0.04)
    # walls overlap at the corners so the inscribed polygon leaves no gap to slip through
    half_w = (r_in + WALL_THICKNESS) * math.tan(math.pi / N_WALLS) + 0.002
    for k in range(N_WALLS):
        a = 2 * math.pi * k / N_WALLS
        rc = r_in + 0.5 * WALL_THICKNESS
        world.add_geom(
            name=f"bowl_wall{k}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[cx + rc * math.cos(a), cy + rc * math.sin(a), config.rim_z - half_h],
            size=[0.5 * WALL_THICKNESS, half_w, half_h],
            quat=[math.cos(a / 2), 0, 0, math.sin(a / 2)],
            **wall_geom,
        )
    # settling-only extension of the walls: the loose initial stack is taller than the bowl
    top_h = 0.5 * (SETTLE_TOP_Z - config.rim_z)
    for k in range(N_WALLS):
        a = 2 * math.pi * k / N_WALLS
        rc = r_in + 0.5 * WALL_THICKNESS
        world.add_geom(
            name=f"settle_wall{k}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[cx + rc * math.cos(a), cy + rc * math.sin(a), config.rim_z + top_h],
            size=[0.5 * WALL_THICKNESS, half_w, top_h],
            quat=[math.cos(a / 2), 0, 0, math.sin(a / 2)],
            **{**wall_geom, "rgba": [0.75, 0.75, 0.8, 0.0]},
        )
    pos = initial_particle_positions(config, keep_out_xy)
    for i, p in enumerate(pos):
        add_particle(spec.worldbody, i, config, rgba=[0.85, 0.65, 0.3, 1], free_at=p)
    if config.arm == "series_elastic":
        for act in spec.actuators:  # force = k·act - k·q - b·q̇, act integrates the command
            act.dyntype = mujoco.mjtDyn.mjDYN_INTEGRATOR
            act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
            act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
            act.gainprm = [config.arm_stiffness] + [0.0] * 9
            act.biasprm = [0.0, -config.arm_stiffness] + [0.0] * 8
    model = spec.compile()
    if config.arm == "series_elastic":
        set_series_damping(model, config)
    return model, pos


def set_series_damping(model: mujoco.MjModel, config: MixingConfig, q=(0.0, 0.0)) -> None:
    """b = 2ζ√(k M_jj) on each series-elastic drive, M_jj the arm's joint-space inertia at
    the pose ``q`` (in place; :data:`SEA_NOTE`)."""
    data = mujoco.MjData(model)
    data.qpos[:2] = q
    mujoco.mj_forward(model, data)
    inertia = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, inertia)
    for j in range(2):
        model.actuator_biasprm[j, 2] = (
            -2.0 * config.arm_damping_ratio * math.sqrt(config.arm_stiffness * inertia[j, j])
        )


def _per_particle_xyz(values: np.ndarray, width: int) -> np.ndarray:
    # the arm's two hinges come first; each particle then has ``width`` entries, xyz first
    return np.asarray(values)[2:].reshape(-1, width)[:, :3].copy()


def particle_centres(config: MixingConfig, qpos: np.ndarray) -> np.ndarray:
    """Particle centres (P, 3), m, from a full qpos of the mixing model."""
    return _per_particle_xyz(qpos, 3 if config.particle_dofs == 3 else 7)  # free: xyz + quat


def particle_velocities(config: MixingConfig, qvel: np.ndarray) -> np.ndarray:
    """Particle linear velocities (P, 3), m/s, from a full qvel of the mixing model."""
    return _per_particle_xyz(qvel, config.particle_dofs)


def disable_settle_walls(model: mujoco.MjModel) -> None:
    """Turn off the settling-only wall extension (in place)."""
    for k in range(N_WALLS):
        g = model.geom(f"settle_wall{k}").id
        model.geom_contype[g] = 0
        model.geom_conaffinity[g] = 0


@functools.lru_cache(maxsize=8)
def settled_state(config: MixingConfig, arm_q: tuple[float, float]):
    """Settle the particles once per (config, arm pose) and cache the result.

    The arm is held at ``arm_q`` (rad) while the particles fall into the bowl for
    ``config.settle_time`` s at 5 ms / 50 CG iterations.

    Returns:
        (qpos (nq,), qvel (nv,), qacc_warmstart (nv,)) after settling, read-only arrays.
    """
    model, pos = build_model(config, keep_out_xy=PlanarArm().point(arm_q))
    model.opt.timestep = min(SETTLE_TIMESTEP, config.timestep)
    model.opt.iterations = max(SETTLE_ITERATIONS, config.iterations)
    data = mujoco.MjData(model)
    if config.particle_dofs == 3:
        data.qpos[2:] = pos.ravel()  # slide joints' qpos0 is the origin (see build_model)
    data.qpos[:2] = arm_q
    for _ in range(int(round(config.settle_time / model.opt.timestep))):
        mujoco.mj_step(model, data)
        data.qpos[:2] = arm_q
        data.qvel[:2] = 0.0
        data.act[:] = arm_q[: model.na]  # a series-elastic motor rests with a relaxed spring
    out = tuple(np.array(a) for a in (data.qpos, data.qvel, data.qacc_warmstart))
    for a in out:
        a.flags.writeable = False
    return out
