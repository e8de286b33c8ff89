"""Saving and loading LGM-FF models as npz, with no pickle.

A model file holds every array of the model (sufficient statistics, hyperparameters and
the derived predictive arrays) under flat names, plus a JSON header with the format
version and the static configuration. Loading validates names, shapes and finiteness, so a
corrupt or foreign file raises :class:`~trmbrl.errors.ModelFileError` instead of producing
a model that silently predicts NaN. Writes are atomic (temp file + rename).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from trmbrl.errors import ModelFileError
from trmbrl.models import moments

FORMAT = "trmbrl.LGMFF"
VERSION = 1
_STATIC = ("state_dim", "control_dim", "shared", "delta")
_ARRAYS = (
    "omega",
    "lengthscales",
    "noise",
    "signal",
    "x_mean",
    "x_std",
    "y_mean",
    "y_std",
    "gram",
    "phi_y",
    "yty",
    "count",
)
_PRED_ARRAYS = ("W", "b", "weights", "weight_cov", "weight_root", "s_blocks", "out_mean", "noise_var")


def save_model(model, path) -> None:
    """Write ``model`` to ``path`` (npz) atomically."""
    path = Path(path)
    header = {"format": FORMAT, "version": VERSION}
    header.update({k: getattr(model, k) for k in _STATIC})
    arrays = {k: np.asarray(getattr(model, k)) for k in _ARRAYS}
    arrays.update({f"predictive.{k}": np.asarray(getattr(model.predictive, k)) for k in _PRED_ARRAYS})
    arrays["header"] = np.array(json.dumps(header))
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def load_model(cls, path):
    """Read a model written by :func:`save_model`; raises ModelFileError if invalid."""
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"model file {str(path)!r} does not exist")
    try:
        with np.load(path, allow_pickle=False) as data:
            contents = {k: data[k] for k in data.files}
    except Exception as exc:  # zip or format errors from a foreign file
        raise ModelFileError(f"{str(path)!r} is not a readable npz model file: {exc}") from exc
    if "header" not in contents:
        raise ModelFileError(f"{str(path)!r} has no header; not a trmbrl model file")
    header = json.loads(str(contents.pop("header")))
    if header.get("format") != FORMAT or header.get("version") != VERSION:
        raise ModelFileError(
            f"{str(path)!r} has format {header.get('format')!r} version "
            f"{header.get('version')!r}; expected {FORMAT!r} v{VERSION}"
        )
    derived = ("weight_root",)  # added after v1 files were written
    rebuild = any(f"predictive.{k}" not in contents for k in derived)
    if rebuild and "predictive.weight_cov" in contents:  # rebuilt from the statistics below
        for k in derived:
            contents.setdefault(f"predictive.{k}", np.zeros(1))
    expected = set(_ARRAYS) | {f"predictive.{k}" for k in _PRED_ARRAYS}
    missing = sorted(expected - set(contents))
    if missing:
        raise ModelFileError(f"{str(path)!r} is missing arrays {missing}")
    for name, arr in contents.items():
        if arr.dtype.kind != "f" or not np.all(np.isfinite(arr)):
            raise ModelFileError(
                f"{str(path)!r}: array {name!r} is non-finite or not float "
                f"(dtype {arr.dtype}); refusing a non-finite model"
            )
    static = {k: header[k] for k in _STATIC}
    pred = moments.Predictive(
        **{k: contents[f"predictive.{k}"] for k in _PRED_ARRAYS},
        shared=static["shared"],
        delta=static["delta"],
    )
    model = cls(**{k: contents[k] for k in _ARRAYS}, predictive=pred, **static)
    if rebuild:
        try:
            model = model._with_posterior()
        except (ValueError, IndexError, np.linalg.LinAlgError) as exc:
            raise ModelFileError(f"{str(path)!r}: cannot rebuild its posterior: {exc}") from exc
    _check_shapes(model, path)
    return model


def _check_shapes(model, path) -> None:
    d, nu = model.state_dim, model.control_dim
    g = 1 if model.shared else d
    n = model.omega.shape[1] if model.omega.ndim == 3 else -1
    m = 2 * n + 1
    want = {
        "omega": (g, n, d + nu),
        "lengthscales": (g, d + nu),
        "noise": (d,),
        "signal": (d,),
        "x_mean": (d + nu,),
        "x_std": (d + nu,),
        "y_mean": (d,),
        "y_std": (d,),
        "gram": (g, m, m),
        "phi_y": (d, m),
        "yty": (d,),
        "count": (),
    }
    pwant = {
        "W": (g, n, d + nu),
        "b": (g, n),
        "weights": (d, m),
        "weight_cov": (d, m, m),
        "weight_root": (d, m, m),
        "s_blocks": (d, 3, n, n),
        "out_mean": (d,),
        "noise_var": (d,),
    }
    for name, shape in want.items():
        if np.shape(getattr(model, name)) != shape:
            raise ModelFileError(
                f"{str(path)!r}: {name} has shape {np.shape(getattr(model, name))}, expected {shape}"
            )
    for name, shape in pwant.items():
        if np.shape(getattr(model.predictive, name)) != shape:
            raise ModelFileError(
                f"{str(path)!r}: predictive.{name} has shape "
                f"{np.shape(getattr(model.predictive, name))}, "
                f"expected {shape}"
            )
