"""The spring-loaded planar biped of thesis ch. 4 (Table 4.1, §4.3.1, Appendix A.2).

``SpringBipedEnv`` (id ``trmbrl/SpringBiped-v0``) is a MuJoCo model of the robot; the
sibling modules are small pure-function libraries a walking controller reads from:

* ``kinematics``: A.2 joint/task/world conversions; ``energies``: Eq. 4.4-4.6, 4.27 and the
  radial/tangential CoM velocity; ``phases``: the DS/SS detector; ``gait``: gait
  parameters, E* (Eq. 4.28), swing references, theoretical velocities (Eq. 4.33-4.36) and
  the reconstructed requirements; ``pd``: velocity-output PD holds; ``terrain``: flat and
  seeded uneven ground; ``scripted``: the "No pMPC" baseline controller.

DS/SS requirements (thesis Eq. 4.14-4.16 are missing from the text). Reconstructed from
§4.2.4, §4.3.3 and Fig. 4.2, and implemented in ``gait.ds_requirement`` /
``gait.ss_requirement`` and in the PD holds of ``scripted``:

* R^DS: the angle between the legs matches the stride, ψ^w_swg - ψ^w_sup = θ_stride, and
  the swing (front) leg holds the stance configuration, L_swg = L_stan (φ_swg = 14°).
  pMPC drives φ̇_sup (the kick); ψ_sup, ψ_swg and φ_swg are held by PD.
* R^SS: the support leg holds L_sup = L_stan and the torso holds θ_T = -5°, through the
  support hip (ψ_sup tracks ψ_sup + θ_T - θ_T*). pMPC drives the swing leg.
"""

import importlib

# name -> module: re-exported lazily, so importing a pure-NumPy module of this package
# (energies, states, gait, phases, pd) never imports MuJoCo.
_EXPORTS = {
    "ACTION_NAMES": "env",
    "OBS_NAMES": "env",
    "SpringBipedEnv": "env",
    "termination": "env",
    "SpringBipedConfig": "config",
    "make_config": "config",
    "BipedModelConfig": "model",
    "build_mjcf": "model",
    "DS": "phases",
    "SS": "phases",
    "PhaseState": "phases",
    "PhaseThresholds": "phases",
    "update_phase": "phases",
    "TerrainConfig": "terrain",
}


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = sorted(_EXPORTS)
