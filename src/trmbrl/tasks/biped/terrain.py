"""Flat and uneven terrain for the biped (thesis §4.3.5, Fig. 4.11).

Uneven terrain is a seeded random height field: the ground is split into patches of
``patch_length`` along x, each raised by an independent U(0, max_height) draw (0-10 mm
or 0-15 mm in the thesis, 2 % and 3 % of the leg length). MuJoCo interpolates linearly
between height-field samples, so neighbouring patches meet in ramps one sample
(``resolution``) long. The first ``flat_start`` metres (around the start pose) are flat
at height 0 so that every reset starts from the same standing pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trmbrl.errors import ConfigError

#: The height field starts this far behind the origin [m].
X_BEHIND = 1.0


@dataclass(frozen=True)
class TerrainConfig:
    """Which ground the robot walks on.

    Attributes:
        kind: "flat" (a plane) or "uneven" (a seeded height field).
        max_height: Largest patch height [m] (uneven only), e.g. 0.010 or 0.015.
        patch_length: Length of one constant-height patch along x [m].
        resolution: Height-field sample spacing along x [m].
        length: Terrain length ahead of the origin [m] (must exceed the goal distance).
        flat_start: Flat run-up from the origin [m].
    """

    kind: str = "flat"
    max_height: float = 0.010
    patch_length: float = 0.05
    resolution: float = 0.01
    length: float = 24.0
    flat_start: float = 0.3

    def __post_init__(self):
        if self.kind not in ("flat", "uneven"):
            raise ConfigError(f"terrain kind must be 'flat' or 'uneven', got {self.kind!r}")
        if self.kind == "uneven" and not self.max_height > 0.0:
            raise ConfigError(f"uneven terrain needs max_height > 0, got {self.max_height!r}")
        if not (self.resolution > 0 and self.patch_length >= self.resolution):
            raise ConfigError(
                f"need 0 < resolution <= patch_length, got resolution={self.resolution!r}, "
                f"patch_length={self.patch_length!r}"
            )


def sample_x(cfg: TerrainConfig) -> np.ndarray:
    """World x of every height-field sample, shape (ncol,) [m]."""
    ncol = int(round((cfg.length + X_BEHIND) / cfg.resolution)) + 1
    return -X_BEHIND + cfg.resolution * np.arange(ncol)


def heights(cfg: TerrainConfig, seed: int) -> np.ndarray:
    """Ground height at every sample of :func:`sample_x`, shape (ncol,) [m], in [0, max_height].

    Deterministic in ``seed``; zero on the flat start (x < flat_start) and for "flat".
    """
    x = sample_x(cfg)
    if cfg.kind == "flat":
        return np.zeros_like(x)
    rng = np.random.default_rng(seed)
    patch = np.floor((x + X_BEHIND) / cfg.patch_length).astype(np.int64)
    draws = rng.uniform(0.0, cfg.max_height, size=int(patch.max()) + 1)
    h = draws[patch]
    h[x < cfg.flat_start] = 0.0
    return h


def hfield_spec(cfg: TerrainConfig) -> tuple[int, int, float, float, float, float] | None:
    """(nrow, ncol, size_x, size_y, size_z, base) for :class:`BipedModelConfig.hfield`."""
    if cfg.kind == "flat":
        return None
    ncol = sample_x(cfg).shape[0]
    half_x = 0.5 * (ncol - 1) * cfg.resolution
    return (2, ncol, half_x, 2.0, cfg.max_height, 0.05)


def hfield_data(cfg: TerrainConfig, seed: int) -> np.ndarray:
    """MuJoCo ``hfield_data`` (heights / max_height, both rows equal), shape (2 * ncol,)."""
    h = heights(cfg, seed) / cfg.max_height
    return np.concatenate([h, h]).astype(np.float32)


def ground_height(cfg: TerrainConfig, h: np.ndarray, x) -> np.ndarray:
    """Ground height below world x [m] (linear interpolation, as MuJoCo does)."""
    return np.interp(x, sample_x(cfg), h)
