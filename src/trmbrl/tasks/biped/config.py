"""Typed, frozen configuration of :class:`SpringBipedEnv`, rejecting unknown keys."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from trmbrl.errors import ConfigError
from trmbrl.tasks.biped.gait import GaitParams
from trmbrl.tasks.biped.model import BipedModelConfig
from trmbrl.tasks.biped.phases import PhaseThresholds
from trmbrl.tasks.biped.terrain import TerrainConfig


@dataclass(frozen=True)
class SpringBipedConfig:
    """Everything that defines one biped environment.

    Attributes:
        control_dt: Control period [s] (40 Hz, §4.3.1); a whole number of physics steps.
        model: Physical and numerical MJCF parameters.
        terrain: Flat or uneven ground.
        terrain_seed: Seed of the uneven height field.
        new_terrain_each_reset: Draw a new uneven height field at every reset, from the
            env's seeded generator, so that every trial walks on ground it has not seen
            (Fig. 4.12); the seed in use is ``info["terrain_seed"]``.
        gait: Gait parameters (used for the initial pose and the phase-role conventions).
        thresholds: Phase-detector force thresholds.
        goal_distance: Success when the hip passes this x [m] (20 m, §4.3.4).
        fall_height: Fall when the hip height P_z ≤ this [m] (0.35 m).
        backward_velocity: Fall back when Ṗ_x ≤ this [m/s] (-0.75 m/s).
        max_episode_time: Truncate after this simulated time [s].
        initial_support: Leg that starts as the (rear) support leg, 0 left or 1 right.
        reset_noise: Half-width of a uniform perturbation of the initial actuator
            angles [rad] (0 = deterministic reset).
        settle_time: Physics time simulated at reset with the motors still [s], so that
            the feet are loaded when the first command arrives.
        start: "rest" (the settled DS stance) or "moving": the same stance with the hip
            moving forward so that 1ᵀE = E* (Eq. 4.28), as if the previous stride had
            delivered the target energy. The thesis does not say how a simulated trial
            starts; from rest the first DS must supply ≈ 2.7 J and the robot can hop.
        render_width, render_height: Size of ``render()`` frames [px].
    """

    control_dt: float = 0.025
    model: BipedModelConfig = field(default_factory=BipedModelConfig)
    terrain: TerrainConfig = field(default_factory=TerrainConfig)
    terrain_seed: int = 0
    new_terrain_each_reset: bool = False
    gait: GaitParams = field(default_factory=GaitParams)
    thresholds: PhaseThresholds = field(default_factory=PhaseThresholds)
    goal_distance: float = 20.0
    fall_height: float = 0.35
    backward_velocity: float = -0.75
    max_episode_time: float = 120.0
    initial_support: int = 0
    reset_noise: float = 0.0
    settle_time: float = 0.3
    start: str = "rest"
    render_width: int = 640
    render_height: int = 360

    def __post_init__(self):
        n = self.control_dt / self.model.timestep
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise ConfigError(
                f"control_dt={self.control_dt!r} must be a whole multiple of "
                f"model.timestep={self.model.timestep!r}"
            )
        if self.start not in ("rest", "moving"):
            raise ConfigError(f"start must be 'rest' or 'moving', got {self.start!r}")
        if self.initial_support not in (0, 1):
            raise ConfigError(f"initial_support must be 0 or 1, got {self.initial_support!r}")
        if self.terrain.length <= self.goal_distance:
            raise ConfigError(
                f"terrain.length={self.terrain.length!r} must exceed goal_distance={self.goal_distance!r}"
            )

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return int(round(self.control_dt / self.model.timestep))


def _build(cls, values: dict[str, Any], where: str):
    names = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ConfigError(f"unknown {where} key(s) {unknown}; valid keys: {sorted(names)}")
    out = {}
    for key, val in values.items():
        sub = _NESTED.get((cls, key))
        out[key] = _build(sub, val, f"{where}.{key}") if sub and isinstance(val, dict) else val
    return cls(**out)


_NESTED = {
    (SpringBipedConfig, "model"): BipedModelConfig,
    (SpringBipedConfig, "terrain"): TerrainConfig,
    (SpringBipedConfig, "gait"): GaitParams,
    (SpringBipedConfig, "thresholds"): PhaseThresholds,
}


def make_config(base: SpringBipedConfig | None = None, **overrides) -> SpringBipedConfig:
    """``base`` (default config if None) with ``overrides`` applied.

    Nested sections may be given as dicts, e.g. ``model={"timestep": 0.001}``; any unknown
    key, nested or not, raises a ConfigError that lists the valid keys.
    """
    base = base or SpringBipedConfig()
    if not overrides:
        return base
    merged = {}
    for key, val in overrides.items():
        sub = _NESTED.get((SpringBipedConfig, key))
        if sub and isinstance(val, dict):
            current = dataclasses.asdict(getattr(base, key))
            current.update(val)
            val = _build(sub, current, key)
        merged[key] = val
    names = {f.name for f in dataclasses.fields(SpringBipedConfig)}
    unknown = sorted(set(merged) - names)
    if unknown:
        raise ConfigError(f"unknown SpringBipedConfig key(s) {unknown}; valid keys: {sorted(names)}")
    return dataclasses.replace(base, **merged)
