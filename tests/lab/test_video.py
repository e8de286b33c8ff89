"""Videos of MuJoCo state sequences: shapes, pixels that move with the state, MP4 round trip."""

from __future__ import annotations

import os
import subprocess
import sys

import imageio_ffmpeg
import numpy as np
import pytest

from trmbrl.errors import ShapeError, TrmbrlError
from trmbrl.lab import video

# A red 2-link arm over a grey floor, seen from straight above (camera "top").
ARM_XML = """
<mujoco>
  <visual><global offwidth="160" offheight="120"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <camera name="top" pos="0 0 2.0" xyaxes="1 0 0 0 1 0"/>
    <geom type="plane" size="1 1 .1" rgba=".5 .5 .5 1"/>
    <body name="marker" mocap="true" pos="0 -.5 .1">
      <geom type="sphere" size=".06" rgba="0 0 1 1" contype="0" conaffinity="0"/>
    </body>
    <body pos="0 0 .1">
      <joint name="j1" type="hinge" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 .3 0 0" size=".04" rgba="1 0 0 1"/>
      <body pos=".3 0 0">
        <joint name="j2" type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 .3 0 0" size=".04" rgba="1 0 0 1"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def arm():
    return video.mujoco.MjModel.from_xml_string(ARM_XML)


def _red_mask(frame: np.ndarray) -> np.ndarray:
    r, g, b = (frame[..., i].astype(int) for i in range(3))
    return (r > 120) & (g < 80) & (b < 80)


def test_frames_follow_the_state(arm):
    # Arm stretched along +x, then rotated to +y: red pixels must move from right to top.
    qpos = np.array([[0.0, 0.0], [np.pi / 2, 0.0]])
    frames = video.render_frames(arm, qpos, width=160, height=120, camera=video.Camera("top"))
    assert frames.shape == (2, 120, 160, 3) and frames.dtype == np.uint8
    ys0, xs0 = np.nonzero(_red_mask(frames[0]))
    ys1, xs1 = np.nonzero(_red_mask(frames[1]))
    assert len(xs0) > 50 and len(xs1) > 50
    # Frame 0: arm right of centre (x > W/2), spread horizontally.
    assert xs0.mean() > 80 + 10 and np.ptp(xs0) > np.ptp(ys0)
    # Frame 1: arm above centre (image rows grow downwards), spread vertically.
    assert ys1.mean() < 60 - 10 and np.ptp(ys1) > np.ptp(xs1)


def test_mocap_marker_follows_mocap_pos(arm):
    mocap = np.array([[[-0.5, -0.5, 0.1]], [[0.5, -0.5, 0.1]]])
    frames = video.render_frames(
        arm, np.zeros((2, 2)), width=160, height=120, camera=video.Camera("top"), mocap_pos=mocap
    )
    blue = [(f[..., 2] > 120) & (f[..., 0] < 80) & (f[..., 1] < 80) for f in frames]
    xs = [np.nonzero(b)[1].mean() for b in blue]
    assert xs[0] < 80 - 10 and xs[1] > 80 + 10
    with pytest.raises(ShapeError, match="nmocap=1"):
        video.render_frames(arm, np.zeros((2, 2)), mocap_pos=np.zeros((2, 2, 3)))


def test_mp4_round_trip(arm, tmp_path):
    t = 12
    qpos = np.stack([np.linspace(0, np.pi, t), np.zeros(t)], axis=1)
    qvel = np.zeros((t, arm.nv))
    path = video.render_states_to_mp4(
        arm, qpos, qvel, path=tmp_path / "arm.mp4", fps=10, width=160, height=120
    )
    assert path.exists() and path.stat().st_size > 0
    assert not list(tmp_path.glob(".*partial*"))  # the temporary file was renamed away
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    decoded = [np.frombuffer(f, np.uint8).reshape(120, 160, 3) for f in reader]
    assert meta["size"] == (160, 120) and len(decoded) == t
    # Lossy codec: decoded frames stay close to the rendered ones.
    direct = video.render_frames(arm, qpos, width=160, height=120)
    assert np.abs(decoded[0].astype(int) - direct[0].astype(int)).mean() < 8
    video.save_png(decoded[-1], tmp_path / "last.png")
    assert (tmp_path / "last.png").stat().st_size > 0


def test_large_frames_do_not_modify_the_model(arm):
    frames = video.render_frames(arm, np.zeros((1, 2)), width=320, height=240)
    assert frames.shape == (1, 240, 320, 3)
    assert arm.vis.global_.offwidth == 160  # the caller's model is untouched


def test_bad_inputs_are_named(arm, tmp_path):
    with pytest.raises(ShapeError, match="nq=2"):
        video.render_frames(arm, np.zeros((3, 5)))
    with pytest.raises(ShapeError, match="qvel"):
        video.render_frames(arm, np.zeros((3, 2)), np.zeros((2, 2)))
    with pytest.raises(TrmbrlError, match="valid cameras: \\['top'\\]"):
        video.render_frames(arm, np.zeros((1, 2)), camera=video.Camera("side"))
    with pytest.raises(ShapeError, match="even"):
        video.write_mp4(np.zeros((1, 11, 10, 3), np.uint8), tmp_path / "x.mp4")


def test_osmesa_child_renders_same_scene(arm, tmp_path):
    # The OSMesa fallback path, exercised directly through the child entry point.
    if not __import__("ctypes.util").util.find_library("OSMesa"):
        pytest.skip("libOSMesa not installed (scripts/system_deps.sh installs it)")
    qpos = np.zeros((2, 2))
    out = video._render_in_child(arm, qpos, None, tmp_path / "o.mp4", 10.0, 160, 120, video.Camera("top"))
    reader = imageio_ffmpeg.read_frames(str(out))
    next(reader)
    frame = np.frombuffer(next(reader), np.uint8).reshape(120, 160, 3)
    assert _red_mask(frame).sum() > 50


def test_backend_is_headless():
    code = "import trmbrl.lab.video as v; print(v.gl_backend())"
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.strip() in ("egl", "osmesa"), out.stderr
