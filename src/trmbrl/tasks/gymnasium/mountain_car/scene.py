"""A rendering-only MuJoCo scene of ``MountainCarContinuous-v0`` (for ``trmbrl video``).

Gymnasium draws this env with pygame, which trmbrl does not install; this scene draws the
same picture in MuJoCo so that a recorded run renders like the other tasks. Nothing here
is simulated: the env's hill y = 0.45 sin(3x) + 0.55 (:func:`height`, in the env's units,
drawn as metres) is a chain of capsules over x ∈ [-1.2, 0.6] with a filled slope below it,
the goal flag stands at x = 0.45, and the car is a body moved by its qpos
[x, y, tilt] (:func:`car_qpos`): two slide joints put it on the curve and a hinge tilts it
along the slope, so its wheels touch the hill. The camera ``front`` looks at the x–z plane.
"""

from __future__ import annotations

import numpy as np

MIN_POSITION, MAX_POSITION = -1.2, 0.6  # the env's bounds
GOAL_POSITION = 0.45
WHEEL_RADIUS = 0.035  # m
SEGMENTS = 120  # capsules along the hill


def height(x):
    """The env's hill: 0.45 sin(3x) + 0.55 (its ``_height``)."""
    return 0.45 * np.sin(3.0 * np.asarray(x, dtype=np.float64)) + 0.55


def slope(x):
    """dy/dx of the hill."""
    return 1.35 * np.cos(3.0 * np.asarray(x, dtype=np.float64))


def car_qpos(position) -> np.ndarray:
    """qpos (T, 3) of the car body for env positions (T,): [x, height(x), atan(slope)]."""
    p = np.asarray(position, dtype=np.float64).reshape(-1)
    return np.column_stack([p, height(p), np.arctan(slope(p))])


def xml() -> str:
    """The scene's MJCF."""
    xs = np.linspace(MIN_POSITION, MAX_POSITION, SEGMENTS + 1)
    ys = height(xs)
    hill, fill = [], []
    for i in range(SEGMENTS):
        x0, y0, x1, y1 = xs[i], ys[i], xs[i + 1], ys[i + 1]
        hill.append(
            f'<geom type="capsule" size="0.012" fromto="{x0:.5f} 0 {y0:.5f} {x1:.5f} 0 {y1:.5f}" '
            'rgba=".25 .45 .2 1"/>'
        )
        top = 0.5 * (y0 + y1)
        fill.append(
            f'<geom type="box" size="{0.5 * (x1 - x0):.5f} 0.02 {0.5 * top:.5f}" '
            f'pos="{0.5 * (x0 + x1):.5f} 0.03 {0.5 * top:.5f}" rgba=".55 .75 .45 1"/>'
        )
    flag_top = float(height(GOAL_POSITION)) + 0.15
    r = WHEEL_RADIUS
    return f"""<mujoco model="mountain_car_render">
  <visual><global offwidth="640" offheight="480"/><quality shadowsize="0"/></visual>
  <worldbody>
    <light pos="-0.3 -3 3" dir="0 1 -1"/>
    <camera name="front" pos="-0.3 -1.9 0.5" xyaxes="1 0 0 0 0 1" fovy="45"/>
    <geom name="sky" type="plane" size="2 2 0.01" pos="-0.3 0.1 0" zaxis="0 -1 0" rgba=".85 .9 .97 1"/>
    {"".join(hill)}
    {"".join(fill)}
    <geom name="pole" type="capsule" size="0.006"
          fromto="{GOAL_POSITION} -0.01 {height(GOAL_POSITION):.5f} {GOAL_POSITION} -0.01 {flag_top:.5f}"
          rgba=".3 .3 .3 1"/>
    <geom name="flag" type="box" size="0.04 0.003 0.025"
          pos="{GOAL_POSITION + 0.04} -0.01 {flag_top - 0.025:.5f}" rgba=".95 .8 .1 1"/>
    <body name="car">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 0 1"/>
      <joint name="tilt" type="hinge" axis="0 -1 0"/>
      <geom name="body" type="box" size="0.08 0.015 0.03" pos="0 -0.04 {2 * r + 0.015:.4f}"
            rgba=".15 .15 .2 1"/>
      <geom name="wheel_rear" type="cylinder" size="{r} 0.01" pos="-0.055 -0.06 {r}" zaxis="0 1 0"
            rgba=".5 .5 .5 1"/>
      <geom name="wheel_front" type="cylinder" size="{r} 0.01" pos="0.055 -0.06 {r}" zaxis="0 1 0"
            rgba=".5 .5 .5 1"/>
    </body>
  </worldbody>
</mujoco>
"""


def mujoco_model(config=None, seed: int = 0):
    """The scene as an ``MjModel`` (the ``trmbrl video`` hook; config and seed unused)."""
    import mujoco

    return mujoco.MjModel.from_xml_string(xml())
