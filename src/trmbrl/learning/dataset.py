"""The growing sample set of Algorithm 1: inputs x̃_t = [x_t, u_t] and targets y_t = x_{t+1}.

Samples from every trial are kept (the model retrains on all of them between trials,
§2.3.1). A task with phases keeps one sample set per phase (Eq. 4.13), each labelled with
its ``phase``; its control width is that phase's U. Storage is a pre-allocated float64
buffer that doubles when full, so appending a sample is amortised O(1) and
``inputs``/``targets`` are views, not copies.
"""

from __future__ import annotations

import numpy as np

from trmbrl.errors import ShapeError, check_finite


class Dataset:
    """Samples (x̃_t, y_t) with x̃ = [x (D,), u (U,)] and y = x_{t+1} (D,).

    Args:
        state_dim: D.
        control_dim: U.
        capacity: initial buffer size (grows as needed).
        phase: label of the phase whose samples these are (None: a one-phase task's).
    """

    def __init__(self, state_dim: int, control_dim: int, capacity: int = 1024, phase=None):
        self.state_dim, self.control_dim = int(state_dim), int(control_dim)
        self.phase = phase
        self._x = np.empty((capacity, self.state_dim + self.control_dim))
        self._y = np.empty((capacity, self.state_dim))
        self._trial = np.empty(capacity, dtype=np.int64)
        self._n = 0

    @classmethod
    def from_arrays(cls, inputs, targets, trials, control_dim: int, phase=None) -> Dataset:
        """Samples from arrays: inputs x̃ (N, D + U), targets (N, D), trial indices (N,)."""
        inputs, targets = np.asarray(inputs, np.float64), np.asarray(targets, np.float64)
        trials = np.asarray(trials)
        d = inputs.shape[1] - int(control_dim)
        if d < 0 or targets.shape != (inputs.shape[0], d) or trials.shape != inputs.shape[:1]:
            raise ShapeError(
                f"need inputs (N, D + {control_dim}), targets (N, D), trials (N,); got "
                f"{inputs.shape}, {targets.shape}, {trials.shape}"
            )
        data = cls(d, control_dim, capacity=max(1, inputs.shape[0]), phase=phase)
        data.extend(inputs[:, :d], inputs[:, d:], targets)
        data._trial[: len(data)] = trials
        return data

    def copy(self) -> Dataset:
        """An independent copy (later samples added to either stay out of the other)."""
        return Dataset.from_arrays(self.inputs, self.targets, self.trials, self.control_dim, phase=self.phase)

    def __len__(self) -> int:
        return self._n

    def _grow(self, need: int) -> None:
        cap = self._x.shape[0]
        if need <= cap:
            return
        new = max(need, 2 * cap)
        self._x = np.concatenate([self._x, np.empty((new - cap, self._x.shape[1]))])
        self._y = np.concatenate([self._y, np.empty((new - cap, self._y.shape[1]))])
        self._trial = np.concatenate([self._trial, np.empty(new - cap, dtype=np.int64)])

    def add(self, x, u, y, trial: int = 0) -> None:
        """Append one sample: state x (D,), control u (U,), next state y (D,)."""
        self.extend(np.asarray(x)[None], np.asarray(u)[None], np.asarray(y)[None], trial)

    def extend(self, x, u, y, trial: int = 0) -> None:
        """Append samples: x (N, D), u (N, U), y (N, D); all finite."""
        x, u, y = (check_finite(n, np.asarray(a, np.float64)) for n, a in (("x", x), ("u", u), ("y", y)))
        n = x.shape[0]
        if (
            x.shape != (n, self.state_dim)
            or u.shape != (n, self.control_dim)
            or y.shape != (n, self.state_dim)
        ):
            raise ShapeError(
                f"need x (N, {self.state_dim}), u (N, {self.control_dim}), "
                f"y (N, {self.state_dim}); got {x.shape}, {u.shape}, {y.shape}"
            )
        self._grow(self._n + n)
        sl = slice(self._n, self._n + n)
        self._x[sl, : self.state_dim], self._x[sl, self.state_dim :] = x, u
        self._y[sl] = y
        self._trial[sl] = trial
        self._n += n

    @property
    def inputs(self) -> np.ndarray:
        """x̃ = [x, u], shape (N, D + U)."""
        return self._x[: self._n]

    @property
    def targets(self) -> np.ndarray:
        """y = next states, shape (N, D)."""
        return self._y[: self._n]

    @property
    def trials(self) -> np.ndarray:
        """Trial index of each sample, shape (N,)."""
        return self._trial[: self._n]
