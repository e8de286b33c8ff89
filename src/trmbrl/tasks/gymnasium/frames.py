"""A strip of evenly spaced frames of a video, to check a rendered run by eye.

``python -m trmbrl.tasks.gymnasium.frames VIDEO.mp4 --n 6 --out FRAMES.png`` reads the
MP4 that ``trmbrl video`` wrote (no second rendering, so it works wherever the video was
made) and writes its frames 0, T/(n-1), ..., T-1 side by side, separated by black bars.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from trmbrl.errors import ConfigError


def pick(total: int, n: int) -> np.ndarray:
    """Indices of ``n`` evenly spaced frames of ``total``, first and last included."""
    if total < 1 or n < 1:
        raise ConfigError(f"need at least one frame and n >= 1, got {total} frames and n = {n}")
    return np.unique(np.round(np.linspace(0, total - 1, min(n, total))).astype(int))


def strip(frames: np.ndarray, gap: int = 8) -> np.ndarray:
    """Frames (K, H, W, 3) side by side with ``gap`` black pixels between them."""
    frames = np.asarray(frames, dtype=np.uint8)
    k, h, w, c = frames.shape
    out = np.zeros((h, k * w + (k - 1) * gap, c), dtype=np.uint8)
    for i, frame in enumerate(frames):
        out[:, i * (w + gap) : i * (w + gap) + w] = frame
    return out


def video_strip(video: str | Path, out: str | Path, n: int = 6) -> Path:
    """Write ``n`` evenly spaced frames of ``video`` as one PNG strip; returns its path."""
    import imageio.v3 as iio

    from trmbrl.lab.video import save_png

    frames = iio.imread(video)  # (T, H, W, 3) through imageio-ffmpeg
    return save_png(strip(frames[pick(len(frames), n)]), out)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("video", type=Path)
    ap.add_argument("--n", type=int, default=6, help="frames in the strip")
    ap.add_argument("--out", type=Path, required=True, help="the PNG to write")
    args = ap.parse_args(argv)
    print(video_strip(args.video, args.out, args.n))


if __name__ == "__main__":
    main()
