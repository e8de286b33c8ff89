"""Algorithm 1 between two trials, saved and restored bit for bit (resume after a kill).

Everything the next trial of :func:`trmbrl.learning.learn` depends on is in a
:class:`LoopState`: the next trial's index, the NumPy generator (env reset seeds and
exploration) and the JAX key of the fits and planners, every phase's samples, the models
that controlled the last trial, and the state of the fit functions (the warm start of
:class:`WarmStartFit`, the full-refit bookkeeping of the biped's refitter). A run resumed
from it makes the same trials as one that was never stopped: each trial is a pure function
of these (tests/learning/test_checkpoint.py checks it against an uninterrupted run).

A fit function is checkpointable if it has ``checkpoint() -> (json dict, {name: model})``
and ``restore(json dict, {name: model})``. On disk (:func:`save_loop_state`) a state is
``state.json`` (indices, generator state, key data, fit bookkeeping), ``datasets.npz`` and
one npz per distinct model (``model.save``): no pickle. Models are loaded with their
class's ``load``, which must be a ``trmbrl`` class.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
from collections.abc import Hashable
from pathlib import Path
from typing import Any

import jax
import numpy as np

from trmbrl.errors import TrmbrlError
from trmbrl.learning.dataset import Dataset

__all__ = ["CheckpointError", "LoopState", "is_checkpointable", "load_loop_state", "save_loop_state"]

FORMAT, VERSION = "trmbrl.LoopState", 1
STATE, DATASETS = "state.json", "datasets.npz"


class CheckpointError(TrmbrlError):
    """A saved loop state cannot be read or does not belong to this task."""


@dataclasses.dataclass
class LoopState:
    """Algorithm 1 after a trial, before the next one's refit.

    Attributes:
        trial: index of the next trial.
        rng: ``bit_generator.state`` of the loop's NumPy generator.
        key: the loop's JAX key (split once per trial).
        datasets: phase label -> its samples so far.
        models: phase label -> the model that controlled the last trial.
        fits: fit name -> ``(json dict, {name: model})`` of each checkpointable fit.
    """

    trial: int
    rng: dict
    key: jax.Array
    datasets: dict[Hashable, Dataset]
    models: dict[Hashable, Any]
    fits: dict[str, tuple[dict, dict[str, Any]]]

    def generator(self) -> np.random.Generator:
        """A NumPy generator in the saved state."""
        rng = np.random.default_rng()
        rng.bit_generator.state = self.rng
        return rng


def is_checkpointable(fit: Any) -> bool:
    """Whether ``fit`` can save and restore its state (``checkpoint``/``restore``)."""
    return callable(getattr(fit, "checkpoint", None)) and callable(getattr(fit, "restore", None))


def _class_path(obj: Any) -> str:
    cls = type(obj)
    return f"{cls.__module__}:{cls.__qualname__}"


def _load_class(path: str):
    module, _, name = path.partition(":")
    if not (module == "trmbrl" or module.startswith("trmbrl.")) or not name:
        raise CheckpointError(f"a checkpoint's model class must be a trmbrl class, got {path!r}")
    try:
        cls = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise CheckpointError(f"cannot import the checkpoint's model class {path!r}: {exc}") from None
    if not callable(getattr(cls, "load", None)):
        raise CheckpointError(f"model class {path!r} has no load(path)")
    return cls


def save_loop_state(state: LoopState, directory: str | Path, labels: tuple[Hashable, ...]) -> None:
    """Write ``state`` into the (new, empty) ``directory``; phases are stored by their
    index in ``labels`` (the task's), so any hashable label works."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    files: dict[int, str] = {}  # id(model) -> file: a model held twice is saved once
    classes: dict[str, str] = {}

    def model_ref(model) -> str:
        if id(model) not in files:
            name = f"model_{len(files)}.npz"
            model.save(directory / name)
            files[id(model)] = name
            classes[name] = _class_path(model)
        return files[id(model)]

    index = {label: i for i, label in enumerate(labels)}
    arrays, datasets = {}, []
    for label, data in state.datasets.items():
        i = index[label]
        arrays.update({f"{i}.inputs": data.inputs, f"{i}.targets": data.targets, f"{i}.trials": data.trials})
        datasets.append({"phase": i, "state_dim": data.state_dim, "control_dim": data.control_dim})
    np.savez(directory / DATASETS, **arrays)
    header = {
        "format": FORMAT,
        "version": VERSION,
        "labels": [repr(label) for label in labels],
        "trial": int(state.trial),
        "rng": state.rng,
        "key": np.asarray(jax.random.key_data(state.key)).tolist(),
        "key_impl": str(jax.random.key_impl(state.key)),
        "datasets": datasets,
        "models": {str(index[label]): model_ref(m) for label, m in state.models.items()},
        "fits": {
            name: {"state": js, "models": {k: model_ref(m) for k, m in models.items()}}
            for name, (js, models) in state.fits.items()
        },
    }
    header["classes"] = classes
    (directory / STATE).write_text(json.dumps(header))


def load_loop_state(directory: str | Path, labels: tuple[Hashable, ...]) -> LoopState:
    """Read a state written by :func:`save_loop_state` for a task with these ``labels``.

    Raises:
        CheckpointError: the files are missing or corrupt, or were written for other phases.
    """
    directory = Path(directory)
    try:
        header = json.loads((directory / STATE).read_text())
        if header.get("format") != FORMAT or header.get("version") != VERSION:
            raise CheckpointError(f"{directory} is not a trmbrl loop state (version {VERSION})")
        if header["labels"] != [repr(label) for label in labels]:
            raise CheckpointError(
                f"{directory} was saved for phases {header['labels']}, this task has "
                f"{[repr(label) for label in labels]}"
            )
        loaded: dict[str, Any] = {}

        def model(name: str):
            if name not in loaded:
                loaded[name] = _load_class(header["classes"][name]).load(directory / name)
            return loaded[name]

        datasets = {}
        with np.load(directory / DATASETS, allow_pickle=False) as arrays:
            for spec in header["datasets"]:
                i = spec["phase"]
                data = Dataset.from_arrays(
                    arrays[f"{i}.inputs"],
                    arrays[f"{i}.targets"],
                    arrays[f"{i}.trials"],
                    spec["control_dim"],
                    phase=labels[i],
                )
                datasets[labels[i]] = data
        key = jax.random.wrap_key_data(np.asarray(header["key"], np.uint32), impl=header["key_impl"])
        return LoopState(
            trial=int(header["trial"]),
            rng=header["rng"],
            key=key,
            datasets=datasets,
            models={labels[int(i)]: model(name) for i, name in header["models"].items()},
            fits={
                name: (fit["state"], {k: model(v) for k, v in fit["models"].items()})
                for name, fit in header["fits"].items()
            },
        )
    except CheckpointError:
        raise
    except (OSError, ValueError, KeyError, TypeError, IndexError, TrmbrlError) as exc:
        why = f"{type(exc).__name__}: {exc}"
        raise CheckpointError(f"cannot read the loop state in {directory}: {why}") from None
