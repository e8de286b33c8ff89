"""MuJoCo model of the simulated scooping task (thesis §3.3.4), built from options.

``scene.xml`` holds the arm, the spoon and the wrist F/T sensor; this module adds the two
containers (a cylindrical floor plus a ring of box walls, fixed to the world) and the
particles, sets the solver options, and settles the particles in the source container
once per configuration (:func:`settled_state`, cached).

Choices (measured with ``benchmarks/bench_scooping.py``, which also runs the rejected
variants as baselines):

- **Particles** stand in for the thesis' cut drinking straws (≈ 6-7 mm wide, 1-1.5 cm
  long, a few hundredths of a gram): 250 spheres of 12 mm diameter and 0.05 g, which fill
  the source container about 2.5 cm deep; the spoon carries ~20 of them per scoop.
  250 x 12 mm rather than 400 x 10 mm for speed (400 x 10 mm runs at 0.6x the speed).
- **Free joints** (particles translate and rotate), not mixing's three slide joints: a
  particle that cannot rotate slips against the spoon's walls whenever the spoon turns
  about the vertical axis, and the friction of that slip walks the load out of the spoon
  during the 90° transport (slide joints: 5 transferred, 14 scattered, vs 21 and 0).
- **Particle-particle friction** (condim 3), unlike mixing's frictionless pile: straw
  cuts interlock, and a frictionless heap flows over the spoon's 1.5 cm rim (15 instead of
  21 transferred); it costs 1.7x, affordable at 250 particles.
- **Table:** rolling friction (condim 6, 5 mm): a straw cut that lands on the table
  stays within a few cm, where a free sphere would roll on for metres.
- **Containers:** 15 cm inner diameter (issue 14), 6 cm high walls, 1 cm thick; centres
  0.30 m from the arm's base at yaw ∓45°, so the transfer is a 90° turn of the base.
- **Solver:** CG with 30 iterations and a pyramidal cone, as in mixing; 10 ms physics step
  (20 substeps per 0.2 s control step): the spoon moves ≤ 3 mm per substep at its top
  speed, less than a particle radius, and the walls are 1 cm thick. A conservative 5 ms /
  100 iterations runs at 0.46x the speed. Settling runs once at 5 ms and 50 iterations.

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
from trmbrl.tasks.mixing.scene import BOTTOM_Z as _MIXING_BOTTOM_Z
from trmbrl.tasks.mixing.scene import (
    MixingConfig,
    add_particle,
    initial_particle_positions,
    set_solver_options,
)

ASSET = pathlib.Path(__file__).with_name("scene.xml")
NUM_ARM_JOINTS = 4
FLOOR_Z = 0.006  # m, top of a container's floor plate
WALL_HEIGHT = 0.06  # m, above the floor
WALL_THICKNESS = 0.01
N_WALLS = 24
CONTAINER_RADIUS_M = 0.30  # distance of both centres from the base
CONTAINER_YAW = (-math.radians(45.0), math.radians(45.0))  # source, target
SETTLE_TIMESTEP = 0.005
SETTLE_ITERATIONS = 50


def container_center(yaw: float) -> tuple[float, float]:
    """xy (m) of a container centre at ``yaw`` rad on the 0.30 m circle around the base."""
    return (CONTAINER_RADIUS_M * math.cos(yaw), CONTAINER_RADIUS_M * math.sin(yaw))


SOURCE_CENTER = container_center(CONTAINER_YAW[0])
TARGET_CENTER = container_center(CONTAINER_YAW[1])


@dataclasses.dataclass(frozen=True)
class ScoopingConfig:
    """Options of the scooping model.

    Attributes:
        num_particles: particle count (250).
        particle_diameter: m (0.012).
        particle_mass: kg per particle (5e-5, a straw cut).
        container_diameter: inner diameter of both containers, m (0.15).
        timestep: physics step, s; must divide the 0.2 s control period.
        iterations: CG iterations per physics step.
        friction: sliding friction of particle contacts with the spoon, containers, table.
        settle_time: simulated settling before the cached initial state, s.
        settle_seed: seed of the initial particle jitter (part of the cache key).
        particle_condim: contact dimension between particles (3: with friction; 1:
            frictionless, one constraint row instead of three).
        particle_dofs: 6 (free joints: particles translate and rotate) or 3 (three slide
            joints: translation only, half the dofs).
        sleep: let resting particles sleep (MuJoCo sleeping islands).
    """

    num_particles: int = 250
    particle_diameter: float = 0.012
    particle_mass: float = 5e-5
    container_diameter: float = 0.15
    timestep: float = 0.01
    iterations: int = 30
    friction: float = 0.5
    settle_time: float = 1.0
    settle_seed: int = 0
    particle_condim: int = 3
    particle_dofs: int = 6
    sleep: bool = False

    def __post_init__(self):
        if not (isinstance(self.num_particles, int) and self.num_particles >= 0):
            raise ConfigError(f"num_particles must be an int >= 0, got {self.num_particles!r}")
        for name in ("particle_diameter", "particle_mass", "container_diameter", "timestep", "settle_time"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if not (isinstance(self.iterations, int) and self.iterations >= 1):
            raise ConfigError(f"iterations must be an int >= 1, got {self.iterations!r}")
        if self.particle_dofs not in (3, 6):
            raise ConfigError(f"particle_dofs must be 3 or 6, got {self.particle_dofs!r}")
        if self.particle_condim not in (1, 3):
            raise ConfigError(f"particle_condim must be 1 or 3, got {self.particle_condim!r}")
        if self.particle_diameter >= 0.25 * self.container_diameter:
            raise ConfigError(
                f"particle_diameter={self.particle_diameter} m is too large for "
                f"a {self.container_diameter} m container"
            )


def _add_container(world, name: str, center, config: ScoopingConfig, rgba) -> None:
    r_in = 0.5 * config.container_diameter
    geom = dict(contype=1, conaffinity=1, condim=3, friction=[config.friction, 0.005, 1e-4], rgba=rgba)
    world.add_geom(
        name=f"{name}_floor",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        pos=[center[0], center[1], 0.5 * FLOOR_Z],
        size=[r_in + WALL_THICKNESS, 0.5 * FLOOR_Z, 0],
        **geom,
    )
    # walls overlap at the corners so the inscribed polygon leaves no gap
    half_w = (r_in + WALL_THICKNESS) * math.tan(math.pi / N_WALLS) + 0.001
    rc = r_in + 0.5 * WALL_THICKNESS
    for k in range(N_WALLS):
        a = 2 * math.pi * k / N_WALLS
        world.add_geom(
            name=f"{name}_wall{k}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[center[0] + rc * math.cos(a), center[1] + rc * math.sin(a), FLOOR_Z + 0.5 * WALL_HEIGHT],
            size=[0.5 * WALL_THICKNESS, half_w, 0.5 * WALL_HEIGHT],
            quat=[math.cos(a / 2), 0, 0, math.sin(a / 2)],
            **geom,
        )


def initial_positions(config: ScoopingConfig) -> np.ndarray:
    """Loose hexagonal stack (num_particles, 3), m, in the source container, before settling.

    The mixing model's stacking (a disc of hexagonal layers with a 1 mm jitter) is reused,
    lifted from the mixing bowl's floor to the container's.
    """
    disc = MixingConfig(
        num_particles=config.num_particles,
        particle_diameter=config.particle_diameter,
        bowl_diameter=config.container_diameter,
        bowl_center=SOURCE_CENTER,
        settle_seed=config.settle_seed,
    )
    pos = initial_particle_positions(disc, keep_out_xy=(10.0, 10.0))
    pos[:, 2] += FLOOR_Z - _MIXING_BOTTOM_Z
    if len(pos) and pos[:, 2].max() + 0.5 * config.particle_diameter > FLOOR_Z + WALL_HEIGHT:
        raise ConfigError(
            f"{config.num_particles} particles of {config.particle_diameter} m "
            f"stack above the {WALL_HEIGHT} m container walls"
        )
    return pos


def build_model(config: ScoopingConfig) -> mujoco.MjModel:
    """Compile the scooping model: scene.xml + two containers + ``num_particles`` particles.

    Particle bodies sit at the origin, so a particle's joint position is its absolute
    centre (:func:`settled_state` places them).
    """
    spec = mujoco.MjSpec.from_file(str(ASSET))
    set_solver_options(spec, config)
    world = spec.worldbody
    _add_container(world, "source", SOURCE_CENTER, config, [0.45, 0.45, 0.5, 0.6])
    _add_container(world, "target", TARGET_CENTER, config, [0.75, 0.75, 0.8, 0.6])
    for i in range(config.num_particles):
        add_particle(world, i, config, rgba=[0.95, 0.75, 0.25, 1])
    return spec.compile()


def particle_centres(config: ScoopingConfig, qpos: np.ndarray) -> np.ndarray:
    """Particle centres (P, 3), m, from a full qpos of the scooping model."""
    width = 7 if config.particle_dofs == 6 else 3  # free joint: xyz + quaternion
    return np.asarray(qpos)[NUM_ARM_JOINTS:].reshape(-1, width)[:, :3].copy()


def set_particle_centres(config: ScoopingConfig, qpos: np.ndarray, centres: np.ndarray) -> None:
    """Write particle centres (P, 3), m, into a full qpos (in place; free joints unrotated)."""
    if config.particle_dofs == 6:
        block = np.zeros((len(centres), 7))
        block[:, :3], block[:, 3] = centres, 1.0
    else:
        block = np.asarray(centres)
    qpos[NUM_ARM_JOINTS:] = block.ravel()


def in_container(points: np.ndarray, center, config: ScoopingConfig, tolerance: float = 0.005) -> np.ndarray:
    """Which particle centres (P, 3) lie inside the container at ``center`` (bool (P,)).

    Inside: within the inner radius (+ ``tolerance``) and below the wall top plus one
    particle diameter (a heaped particle still counts).
    """
    p = np.asarray(points)
    rho = np.hypot(p[:, 0] - center[0], p[:, 1] - center[1])
    top = FLOOR_Z + WALL_HEIGHT + config.particle_diameter
    return (rho <= 0.5 * config.container_diameter + tolerance) & (p[:, 2] <= top)


@functools.lru_cache(maxsize=8)
def settled_state(config: ScoopingConfig, arm_q: tuple[float, ...]):
    """Settle the particles once per (config, arm pose) and cache the result.

    The arm is held at ``arm_q`` (rad) while the particles fall into the source container
    for ``config.settle_time`` s at 5 ms / 50 CG iterations.

    Returns:
        (qpos (nq,), qvel (nv,), qacc_warmstart (nv,)) after settling, read-only arrays.
    """
    model = build_model(config)
    model.opt.timestep = min(SETTLE_TIMESTEP, config.timestep)
    model.opt.iterations = max(SETTLE_ITERATIONS, config.iterations)
    data = mujoco.MjData(model)
    set_particle_centres(config, data.qpos, initial_positions(config))
    data.qpos[:NUM_ARM_JOINTS] = arm_q
    for _ in range(int(round(config.settle_time / model.opt.timestep))):
        mujoco.mj_step(model, data)
        data.qpos[:NUM_ARM_JOINTS] = arm_q
        data.qvel[:NUM_ARM_JOINTS] = 0.0
    data.qvel[NUM_ARM_JOINTS:] = 0.0  # start the first trial at rest
    out = tuple(np.array(a) for a in (data.qpos, data.qvel, data.qacc_warmstart))
    for a in out:
        a.flags.writeable = False
    return out
