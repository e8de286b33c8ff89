"""The MBRL loop of Algorithm 1 (thesis §2.3.1-2.3.2): trials, ahead pMPC, retraining.

Each trial resets the robot, trains the model on all samples collected so far, plans the n
ahead controls from the initial state (Alg. 1's initial loop), then repeats fixed-rate
steps until a termination condition: observe x_t, operate the already-planned u_t, plan
u_{t+n} from the predicted x̂_{t+n}, and store the sample (x̃_t = [x_t, u_t], y_t = x_{t+1}).
The first ``exploration_trials`` trials have no model yet and apply uniformly random
controls (the robot learns from scratch), by default inside the standard space U, so the
first trial is the same for every control space under a seed and a comparison of control
spaces measures what they do with a model (``explore_in="control_space"`` samples inside
the state-dependent space instead).

Steps are simulated in sequence here (the env advances by one control period per
``step``); :mod:`trmbrl.learning.realtime` runs the same planner against wall-clock time.
Every step's state, control, bounds, K_s/K_t, one-step prediction vs outcome and plan time
is logged (:class:`TrialLog`, NumPy arrays), so every figure can be redrawn.
"""

from __future__ import annotations

import collections
import dataclasses
import time
from typing import Any, Callable

import jax
import jax.numpy as jnp
import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.learning.dataset import Dataset
from trmbrl.planning.ahead import AheadPMPC


@dataclasses.dataclass(frozen=True)
class LoopConfig:
    """Settings of the MBRL loop.

    Attributes:
        trials: number of trials (the thesis' mixing task: 12).
        max_steps: step limit per trial (100); the env may end a trial earlier.
        exploration_trials: initial trials with random controls, before any model (>= 1).
        num_frequencies: n of the LGM-FF, M = 2n + 1 (32 gives the thesis' M = 65).
        shared_features: one feature set for all outputs (see ``LGMFF.fit``).
        delta_targets: learn x' - x instead of x'.
        seed: seeds env resets, exploration, model fits and the planner.
        info_keys: env ``info`` entries to log per step (e.g. "tracking_error").
        explore_in: where exploration controls are drawn: "standard" (the space's box U)
            or "control_space" (its state-dependent bounds at the observed state).
    """

    trials: int = 12
    max_steps: int = 100
    exploration_trials: int = 1
    num_frequencies: int = 32
    shared_features: bool = False
    delta_targets: bool = False
    seed: int = 0
    info_keys: tuple[str, ...] = ()
    explore_in: str = "standard"

    def __post_init__(self):
        if self.explore_in not in ("standard", "control_space"):
            raise ConfigError(f"LoopConfig.explore_in must be 'standard' or 'control_space', "
                              f"got {self.explore_in!r}")
        for name in ("trials", "max_steps", "exploration_trials", "num_frequencies"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ConfigError(f"LoopConfig.{name} must be an int >= 1, got {v!r}")

    @classmethod
    def from_dict(cls, d: dict) -> "LoopConfig":
        """Build from a mapping, rejecting unknown keys by name."""
        valid = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - valid)
        if unknown:
            raise ConfigError(f"unknown LoopConfig keys {unknown}; valid keys: {sorted(valid)}")
        d = dict(d)
        if "info_keys" in d:
            d["info_keys"] = tuple(d["info_keys"])
        return cls(**d)


@dataclasses.dataclass(frozen=True)
class TrialLog:
    """Per-step record of one trial; T steps, D state entries, U controls.

    Attributes:
        states: observed x_t, (T, D).
        controls: applied u_t, (T, U).
        next_states: observed x_{t+1}, (T, D).
        predicted_mean, predicted_var: the model's one-step prediction of x_{t+1} from
            N(x_t, 0) and u_t, (T, D) each (NaN in exploration trials).
        lo, hi: bounds of the control space that u_t was chosen in, (T, U).
        k_s, k_t: K_s (T,) and K_t (T, U) of that space (Eq. 3.6-3.7; 1 and 0 for spaces
            without them, NaN in exploration trials).
        plan_time: wall-clock seconds of the planning call made at step t, (T,).
        plan_cost: its finite-horizon loss, (T,). plan_iterations: its iterations, (T,).
        rewards: env rewards, (T,).
        extras: the logged env ``info`` entries, each (T, ...).
        exploration: whether the controls were random (no model yet).
    """

    states: np.ndarray
    controls: np.ndarray
    next_states: np.ndarray
    predicted_mean: np.ndarray
    predicted_var: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    k_s: np.ndarray
    k_t: np.ndarray
    plan_time: np.ndarray
    plan_cost: np.ndarray
    plan_iterations: np.ndarray
    rewards: np.ndarray
    extras: dict
    exploration: bool

    @property
    def steps(self) -> int:
        return int(self.states.shape[0])

    def as_dict(self) -> dict[str, np.ndarray]:
        """Flat mapping of NumPy arrays (extras prefixed ``info.``), e.g. for ``np.savez``."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
               if f.name not in ("extras", "exploration")}
        out.update({f"info.{k}": v for k, v in self.extras.items()})
        out["exploration"] = np.asarray(self.exploration)
        return out


@dataclasses.dataclass
class LearningResult:
    """What :func:`learn` returns: one log per trial, the last model and all samples."""

    trials: list[TrialLog]
    model: Any
    dataset: Dataset


def default_fit(config: LoopConfig, options=None) -> Callable[[np.ndarray, np.ndarray, jax.Array],
                                                               Any]:
    """``fit(X, Y, key) -> LGMFF`` with the config's feature settings.

    Each refit is warm-started from the previous trial's hyperparameters. ``options`` is a
    :class:`trmbrl.models.FitOptions` (default settings when None).
    """
    from trmbrl.models import LGMFF, FitOptions

    options = FitOptions() if options is None else options

    last = None

    def fit(X, Y, key):
        nonlocal last
        last = LGMFF.fit(X, Y, num_frequencies=config.num_frequencies, key=key,
                         shared_features=config.shared_features,
                         delta_targets=config.delta_targets, options=options, init=last)
        return last

    return fit


@jax.jit
def _one_step(model, x, u):
    return model.propagate(x, jnp.zeros_like(x), u)


@jax.jit
def _bounds(space, s):
    return space.bounds(s)


@jax.jit
def _factors(space, s):
    return space.factors(s)


def _space_factors(space, s):
    if hasattr(space, "factors"):
        k_s, k_t = _factors(space, s)
        return float(k_s), np.asarray(k_t)
    return np.nan, np.full(np.shape(_bounds(space, s).lo), np.nan)


def run_trial(env, state_fn, planner: AheadPMPC, model, space, dataset: Dataset, *,
              trial: int, config: LoopConfig, key: jax.Array, rng: np.random.Generator,
              terminate: Callable[[np.ndarray, dict], bool] | None = None) -> TrialLog:
    """One trial of Algorithm 1; appends its samples to ``dataset`` and returns its log.

    Args:
        env: a Gymnasium env; its ``step`` advances one control period.
        state_fn: the state reformulation, ``(observation, info) -> x (D,)``.
        planner: the ahead pMPC (``steps_ahead`` = n).
        model: the trained dynamics model, or None for a random exploration trial.
        space: the control space (a pytree with ``bounds``).
        dataset: the sample set to extend.
        trial: trial index (stored with the samples).
        config: loop settings.
        key: PRNG key of the planner.
        rng: NumPy generator for exploration controls.
        terminate: optional extra condition ``(x_t, info) -> bool`` (the set X_end).
    """
    obs, info = env.reset(seed=int(rng.integers(2**31)))
    x = state_fn(obs, info)
    d, u_dim = x.shape[0], planner.pmpc.control_dim
    rec = collections.defaultdict(list)
    explore = model is None
    explore_space = getattr(space, "box", space) if config.explore_in == "standard" else space
    if not explore:
        ahead_state, infos = planner.start(key, x, model, space, 0)
        infos = collections.deque(infos)
    for t in range(config.max_steps):
        s0 = np.concatenate([x, np.zeros(d)])
        tic = time.perf_counter()
        if explore:
            lo, hi = (np.asarray(b) for b in _bounds(explore_space, jnp.asarray(s0)))
            u = rng.uniform(lo, hi)
            cost, iters, k_s, k_t = np.nan, 0, np.nan, np.full(u_dim, np.nan)
            pred_m, pred_v = np.full(d, np.nan), np.full(d, np.nan)
        else:
            u, ahead_state, plan_info, _ = planner.step(ahead_state, x, model, space, t)
            u = np.asarray(jax.block_until_ready(u))
            infos.append(plan_info)
            applied = infos.popleft()  # the plan that produced u_t (n steps ago)
            lo, hi = np.asarray(applied.lo[0]), np.asarray(applied.hi[0])
            k_s, k_t = _space_factors(space, applied.states[0])
            cost, iters = float(plan_info.cost), int(plan_info.iterations)
            pred_m, pred_v = (np.asarray(a) for a in _one_step(model, jnp.asarray(x),
                                                                jnp.asarray(u)))
        plan_time = time.perf_counter() - tic
        obs, reward, terminated, truncated, info = env.step(u)
        x_next = state_fn(obs, info)
        dataset.add(x, u, x_next, trial)
        for name, val in (("states", x), ("controls", u), ("next_states", x_next),
                          ("predicted_mean", pred_m), ("predicted_var", pred_v), ("lo", lo),
                          ("hi", hi), ("k_s", k_s), ("k_t", k_t), ("plan_time", plan_time),
                          ("plan_cost", cost), ("plan_iterations", iters), ("rewards", reward)):
            rec[name].append(np.asarray(val, dtype=np.float64))
        for k in config.info_keys:
            if k not in info:
                raise ConfigError(f"info key {k!r} not in the env's info {sorted(info)}")
            rec[f"info.{k}"].append(np.asarray(info[k]))
        x = x_next
        if terminated or truncated or (terminate is not None and terminate(x, info)):
            break
    arrays = {k: np.stack(v) for k, v in rec.items()}
    extras = {k[5:]: arrays.pop(k) for k in list(arrays) if k.startswith("info.")}
    arrays["plan_iterations"] = arrays["plan_iterations"].astype(np.int64)
    return TrialLog(**arrays, extras=extras, exploration=explore)


def learn(env, state_fn, planner: AheadPMPC, space, config: LoopConfig = LoopConfig(), *,
          fit: Callable[[np.ndarray, np.ndarray, jax.Array], Any] | None = None,
          on_trial_end: Callable[[int, TrialLog, Any], None] | None = None,
          terminate: Callable[[np.ndarray, dict], bool] | None = None,
          stop: Callable[[int, TrialLog], bool] | None = None) -> LearningResult:
    """Run Algorithm 1 for ``config.trials`` trials (or until ``stop`` says so).

    Args:
        env: Gymnasium env (reset/step), one control period per step.
        state_fn: state reformulation ``(observation, info) -> x (D,)``.
        planner: the ahead pMPC.
        space: control space; one with ``with_num_samples`` (linear changing) is updated to
            the current sample count before each trial (no recompilation).
        config: loop settings.
        fit: ``(X, Y, key) -> model``; defaults to ``LGMFF.fit`` with the config's settings.
        on_trial_end: called as ``on_trial_end(trial_index, trial_log, model)`` after each
            trial with the model that controlled it (None in exploration trials), e.g. to
            store logs and models.
        terminate: extra per-step termination ``(x, info) -> bool``.
        stop: ``(trial_index, trial_log) -> bool`` ends learning early when True.
    """
    fit = default_fit(config) if fit is None else fit
    rng = np.random.default_rng(config.seed)
    key = jax.random.key(config.seed)
    dataset: Dataset | None = None
    model, logs = None, []
    for trial in range(config.trials):
        key, k_fit, k_plan = jax.random.split(key, 3)
        if trial >= config.exploration_trials:
            model = fit(dataset.inputs, dataset.targets, k_fit)
        sp = space.with_num_samples(max(1, len(dataset))) if (
            hasattr(space, "with_num_samples") and dataset is not None) else space
        if dataset is None:
            obs, info = env.reset(seed=config.seed)
            dataset = Dataset(np.shape(state_fn(obs, info))[0], planner.pmpc.control_dim)
        log = run_trial(env, state_fn, planner, model, sp, dataset, trial=trial, config=config,
                        key=k_plan, rng=rng, terminate=terminate)
        logs.append(log)
        if on_trial_end is not None:
            on_trial_end(trial, log, model)
        if stop is not None and stop(trial, log):
            break
    return LearningResult(logs, model, dataset)
