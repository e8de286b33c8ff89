"""Headless MP4 videos of MuJoCo state sequences (offscreen EGL, fallback OSMesa).

Any code that has a ``mujoco.MjModel`` and a sequence of joint positions (and optionally
velocities) can turn it into a video::

    from trmbrl.lab.video import render_states_to_mp4
    render_states_to_mp4(model, qpos, path="trial_003.mp4", fps=10)

The GL backend is chosen before MuJoCo is first imported: ``MUJOCO_GL`` if set, else EGL
when ``libEGL`` is found, else OSMesa. If the renderer cannot start in this process with
EGL (no GPU, no display driver), rendering is retried once in a child process with
``MUJOCO_GL=osmesa`` (PyOpenGL fixes its platform at first import, so an in-process
switch is not possible).

Frames are RGB ``uint8`` arrays of shape (H, W, 3); videos are H.264 in yuv420p, written
with imageio-ffmpeg to a temporary file and renamed into place (atomic).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from trmbrl.errors import ShapeError, TrmbrlError
from trmbrl.gl import choose_backend

choose_backend()  # before MuJoCo is imported

import imageio_ffmpeg  # noqa: E402
import mujoco  # noqa: E402


class RenderError(TrmbrlError, RuntimeError):
    """The offscreen renderer could not start or a video could not be written."""


@dataclass(frozen=True)
class Camera:
    """Where the video looks from.

    Attributes:
        name: Name of a camera defined in the MJCF; ``None`` uses a free camera.
        distance: Free-camera distance to ``lookat`` [m]; ``None`` uses 1.5 x model extent.
        azimuth: Free-camera azimuth [deg].
        elevation: Free-camera elevation [deg] (negative looks down).
        lookat: Free-camera target point, shape (3,) [m]; ``None`` uses the model centre.
    """

    name: str | None = None
    distance: float | None = None
    azimuth: float = 90.0
    elevation: float = -45.0
    lookat: tuple[float, float, float] | None = None


def gl_backend() -> str:
    """Return the MuJoCo GL backend in use (the value of ``MUJOCO_GL``)."""
    return os.environ.get("MUJOCO_GL", "")


def _check_mocap(model: mujoco.MjModel, mocap_pos, t: int) -> np.ndarray | None:
    if mocap_pos is None:
        return None
    mocap_pos = np.asarray(mocap_pos, dtype=np.float64)
    if mocap_pos.shape != (t, model.nmocap, 3):
        raise ShapeError(
            f"mocap_pos must have shape (T={t}, nmocap={model.nmocap}, 3), got {mocap_pos.shape}"
        )
    return mocap_pos


def _check_states(model: mujoco.MjModel, qpos, qvel) -> tuple[np.ndarray, np.ndarray | None]:
    qpos = np.asarray(qpos, dtype=np.float64)
    if qpos.ndim != 2 or qpos.shape[1] != model.nq:
        raise ShapeError(
            f"qpos must have shape (T, nq={model.nq}), got {qpos.shape}; a run "
            f"recorded with another model (e.g. by an older trmbrl) must be re-run"
        )
    if qpos.shape[0] == 0:
        raise ShapeError("qpos holds no states (T = 0); a video needs at least one frame")
    if qvel is not None:
        qvel = np.asarray(qvel, dtype=np.float64)
        if qvel.shape != (qpos.shape[0], model.nv):
            raise ShapeError(f"qvel must have shape (T={qpos.shape[0]}, nv={model.nv}), got {qvel.shape}")
    return qpos, qvel


def _mjv_camera(model: mujoco.MjModel, camera: Camera) -> mujoco.MjvCamera | int:
    if camera.name is not None:
        cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera.name)
        if cam_id < 0:
            names = [model.camera(i).name for i in range(model.ncam)]
            raise TrmbrlError(f"camera {camera.name!r} not in model; valid cameras: {names}")
        return cam_id
    cam = mujoco.MjvCamera()
    mujoco.mjv_defaultFreeCamera(model, cam)
    cam.distance = camera.distance if camera.distance is not None else 1.5 * model.stat.extent
    cam.azimuth, cam.elevation = camera.azimuth, camera.elevation
    if camera.lookat is not None:
        cam.lookat[:] = camera.lookat
    return cam


def render_frames(
    model: mujoco.MjModel,
    qpos,
    qvel=None,
    *,
    width: int = 640,
    height: int = 480,
    camera: Camera = Camera(),
    mocap_pos=None,
) -> np.ndarray:
    """Render one RGB frame per state in this process.

    Args:
        model: The MuJoCo model (not modified; a copy is enlarged if its offscreen buffer
            is smaller than the requested frame).
        qpos: Joint positions, shape (T, nq), in MuJoCo units ([m], [rad], quaternions).
        qvel: Optional joint velocities, shape (T, nv) [m/s], [rad/s].
        width: Frame width [px].
        height: Frame height [px].
        camera: The viewpoint.
        mocap_pos: Optional mocap body positions, shape (T, nmocap, 3) [m] (e.g. a
            moving reference marker).

    Returns:
        Frames, shape (T, height, width, 3), dtype uint8.

    Raises:
        ShapeError: ``qpos`` or ``qvel`` has the wrong shape.
        RenderError: The offscreen renderer could not start.
    """
    qpos, qvel = _check_states(model, qpos, qvel)
    mocap_pos = _check_mocap(model, mocap_pos, qpos.shape[0])
    if model.vis.global_.offwidth < width or model.vis.global_.offheight < height:
        model = _copy_model(model)
        model.vis.global_.offwidth = max(width, model.vis.global_.offwidth)
        model.vis.global_.offheight = max(height, model.vis.global_.offheight)
    data = mujoco.MjData(model)
    cam = _mjv_camera(model, camera)
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # the GL stack raises many unrelated types
        raise RenderError(
            f"MuJoCo offscreen renderer failed with MUJOCO_GL={gl_backend()!r}: {exc}. "
            "Run scripts/system_deps.sh, or set MUJOCO_GL=osmesa."
        ) from exc
    frames = np.empty((qpos.shape[0], height, width, 3), dtype=np.uint8)
    with renderer:
        for t in range(qpos.shape[0]):
            data.qpos[:] = qpos[t]
            if qvel is not None:
                data.qvel[:] = qvel[t]
            if mocap_pos is not None:
                data.mocap_pos[:] = mocap_pos[t]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=cam)
            frames[t] = renderer.render()
    return frames


def _copy_model(model: mujoco.MjModel) -> mujoco.MjModel:
    buf_size = mujoco.mj_sizeModel(model)
    buf = np.empty(buf_size, dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buf)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "model.mjb"
        path.write_bytes(buf.tobytes())
        return mujoco.MjModel.from_binary_path(str(path))


def write_mp4(frames: np.ndarray, path: str | os.PathLike, fps: float = 30.0) -> Path:
    """Write frames (T, H, W, 3) uint8 to an H.264 MP4 atomically; H and W must be even."""
    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or frames.dtype != np.uint8:
        raise ShapeError(f"frames must be uint8 of shape (T, H, W, 3), got {frames.dtype} {frames.shape}")
    t, h, w, _ = frames.shape
    if h % 2 or w % 2:
        raise ShapeError(f"frame height and width must be even for yuv420p, got {h}x{w}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.partial.mp4")  # ffmpeg picks the format by suffix
    try:
        writer = imageio_ffmpeg.write_frames(
            str(tmp), (w, h), fps=fps, codec="libx264", macro_block_size=2, quality=7
        )
        writer.send(None)
        for frame in frames:
            writer.send(np.ascontiguousarray(frame))
        writer.close()
    except Exception as exc:
        tmp.unlink(missing_ok=True)
        raise RenderError(f"could not write {path}: {exc}") from exc
    os.replace(tmp, path)
    return path


def save_png(frame: np.ndarray, path: str | os.PathLike) -> Path:
    """Save one RGB frame (H, W, 3) uint8 as a PNG (for checking a video by eye)."""
    import imageio.v3 as iio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, np.asarray(frame, dtype=np.uint8))
    return path


def render_states_to_mp4(
    model: mujoco.MjModel,
    qpos,
    qvel=None,
    *,
    path: str | os.PathLike,
    fps: float = 30.0,
    width: int = 640,
    height: int = 480,
    camera: Camera = Camera(),
    mocap_pos=None,
) -> Path:
    """Render a state sequence to an MP4 (see :func:`render_frames` for the arguments).

    Falls back to OSMesa in a child process if EGL cannot start here.

    Returns:
        The path of the written video.
    """
    qpos, qvel = _check_states(model, qpos, qvel)
    mocap_pos = _check_mocap(model, mocap_pos, qpos.shape[0])
    try:
        frames = render_frames(
            model, qpos, qvel, width=width, height=height, camera=camera, mocap_pos=mocap_pos
        )
    except RenderError:
        if gl_backend() != "egl" or os.environ.get("_TRMBRL_VIDEO_CHILD"):
            raise
        return _render_in_child(model, qpos, qvel, Path(path), fps, width, height, camera, mocap_pos)
    return write_mp4(frames, path, fps)


def _render_in_child(model, qpos, qvel, path, fps, width, height, camera, mocap_pos=None) -> Path:
    with tempfile.TemporaryDirectory() as tmp:
        buf = np.empty(mujoco.mj_sizeModel(model), dtype=np.uint8)
        mujoco.mj_saveModel(model, None, buf)
        (Path(tmp) / "model.mjb").write_bytes(buf.tobytes())
        arrays = {"qpos": qpos}
        arrays.update({k: v for k, v in (("qvel", qvel), ("mocap_pos", mocap_pos)) if v is not None})
        np.savez(Path(tmp) / "states.npz", **arrays)
        args = [tmp, str(path), str(fps), str(width), str(height), json.dumps(asdict(camera))]
        env = dict(os.environ, MUJOCO_GL="osmesa", PYOPENGL_PLATFORM="osmesa", _TRMBRL_VIDEO_CHILD="1")
        proc = subprocess.run(
            [sys.executable, "-m", "trmbrl.lab.video", *args],
            env=env,
            capture_output=True,
            text=True,
        )
        if proc.returncode != 0:
            raise RenderError(f"EGL failed and the OSMesa fallback failed too:\n{proc.stderr}")
    return path


def _child_main(argv: list[str]) -> None:
    tmp, path, fps, width, height, camera = argv
    model = mujoco.MjModel.from_binary_path(str(Path(tmp) / "model.mjb"))
    states = np.load(Path(tmp) / "states.npz")
    qvel = states["qvel"] if "qvel" in states.files else None
    mocap_pos = states["mocap_pos"] if "mocap_pos" in states.files else None
    render_states_to_mp4(
        model,
        states["qpos"],
        qvel,
        path=path,
        fps=float(fps),
        width=int(width),
        height=int(height),
        camera=_camera_from_json(camera),
        mocap_pos=mocap_pos,
    )


def _camera_from_json(text: str) -> Camera:
    fields = json.loads(text)
    if fields.get("lookat") is not None:
        fields["lookat"] = tuple(fields["lookat"])
    return Camera(**fields)


if __name__ == "__main__":
    _child_main(sys.argv[1:])
