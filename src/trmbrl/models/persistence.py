"""Saving and loading LGM-FF models as npz, with no pickle.

A model file holds every array of the model (sufficient statistics, hyperparameters and
the derived predictive arrays) under flat names, plus a JSON header with the format
version and the static configuration. Loading validates names, shapes and finiteness, so a
corrupt or foreign file raises :class:`~trmbrl.errors.ModelFileError` instead of producing
a model that silently predicts NaN. Writes are atomic (temp file + rename).

A load also catches a file that was edited but is still well formed:

- the header carries a SHA-256 digest of the static configuration and every array, so a
  flipped flag (``delta``, ``shared``) or an edited array no longer matches it;
- the stored predictive arrays are recomputed from the stored statistics and
  hyperparameters (Eq. 2.8-2.9) and must agree to a tolerance, so even a file whose digest
  was rewritten cannot predict with weights its statistics do not give.
"""

from __future__ import annotations

import hashlib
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
    header["digest"] = _digest(header, arrays)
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
    header = _read_header(contents.pop("header"), path)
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
    if "digest" in header and header["digest"] != _digest(header, contents):
        raise ModelFileError(
            f"{str(path)!r}: its contents do not match the digest in its header; "
            "the file was edited or damaged after it was saved"
        )
    static = {k: header[k] for k in _STATIC}
    pred = moments.Predictive(
        **{k: contents[f"predictive.{k}"] for k in _PRED_ARRAYS},
        shared=static["shared"],
        delta=static["delta"],
    )
    model = cls(**{k: contents[k] for k in _ARRAYS}, predictive=pred, **static)
    if not rebuild:
        _check_shapes(model, path)
    try:
        fresh = model._with_posterior()
    except (ValueError, IndexError, np.linalg.LinAlgError) as exc:
        raise ModelFileError(f"{str(path)!r}: cannot rebuild its posterior: {exc}") from exc
    if rebuild:
        _check_shapes(fresh, path)
        return fresh
    _check_agreement(model.predictive, fresh.predictive, path)
    return model


def _digest(header: dict, arrays: dict) -> str:
    """SHA-256 over the static configuration and every array's name, dtype, shape and bytes."""
    h = hashlib.sha256(json.dumps({k: header[k] for k in _STATIC}, sort_keys=True).encode())
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}:{a.dtype.str}:{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _read_header(raw, path) -> dict:
    """The JSON header as a dict with valid static fields, else a ModelFileError."""
    try:
        header = json.loads(str(raw.item() if raw.shape == () else raw))
    except (ValueError, TypeError) as exc:
        raise ModelFileError(f"{str(path)!r}: its header is not valid JSON: {exc}") from exc
    if not isinstance(header, dict):
        raise ModelFileError(f"{str(path)!r}: its header must be a JSON object, got {type(header).__name__}")
    if header.get("format") != FORMAT or header.get("version") != VERSION:
        raise ModelFileError(
            f"{str(path)!r} has format {header.get('format')!r} version "
            f"{header.get('version')!r}; expected {FORMAT!r} v{VERSION}"
        )
    for key, kind in (("state_dim", int), ("control_dim", int), ("shared", bool), ("delta", bool)):
        if key not in header:
            raise ModelFileError(f"{str(path)!r}: its header has no {key!r}")
        value = header[key]
        ok = isinstance(value, bool) if kind is bool else type(value) is int and value >= 1
        if not ok:
            want = "true or false" if kind is bool else "an int >= 1"
            raise ModelFileError(f"{str(path)!r}: header field {key!r} must be {want}, got {value!r}")
    if "digest" in header and not isinstance(header["digest"], str):
        raise ModelFileError(f"{str(path)!r}: header field 'digest' must be a string")
    return header


_AGREE_RTOL = 1e-6  # relative to each array's largest entry; recomputation differs by ~1e-12


def _check_agreement(stored, fresh, path) -> None:
    """The stored predictive arrays must be what the stored statistics give (Eq. 2.8-2.9)."""
    # weight_root's rows carry an arbitrary eigenvector sign: compare RᵀR with A⁻¹ instead
    root = np.asarray(stored.weight_root, np.float64)
    pairs = [(k, getattr(stored, k), getattr(fresh, k)) for k in _PRED_ARRAYS if k != "weight_root"]
    pairs.append(("weight_root", np.swapaxes(root, -1, -2) @ root, fresh.weight_cov))
    for name, a, b in pairs:
        a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
        scale = max(float(np.max(np.abs(b), initial=0.0)), 1e-300)
        err = float(np.max(np.abs(a - b), initial=0.0)) / scale
        if not err <= _AGREE_RTOL:
            raise ModelFileError(
                f"{str(path)!r}: predictive.{name} disagrees with the stored statistics "
                f"(relative error {err:.2e} > {_AGREE_RTOL:g}); the file is inconsistent"
            )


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
