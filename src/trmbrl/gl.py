"""The one MuJoCo GL policy: chosen once per process, before MuJoCo is first imported.

MuJoCo reads ``MUJOCO_GL`` once, when it is imported. Every module that imports MuJoCo
calls :func:`choose_backend` first: the user's ``MUJOCO_GL`` if set, else EGL when its
library is found, else OSMesa (both headless; ``scripts/system_deps.sh`` installs them).
"""

from __future__ import annotations

import os
import sys


def choose_backend() -> str:
    """Set ``MUJOCO_GL`` if MuJoCo is not imported yet and the user set none; return it."""
    if "mujoco" not in sys.modules and not os.environ.get("MUJOCO_GL"):
        import ctypes.util

        os.environ["MUJOCO_GL"] = "egl" if ctypes.util.find_library("EGL") else "osmesa"
    return os.environ.get("MUJOCO_GL", "")
