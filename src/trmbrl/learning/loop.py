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

import dataclasses
from collections.abc import Callable, Hashable, Mapping
from typing import Any

import jax
import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.learning.checkpoint import LoopState, is_checkpointable
from trmbrl.learning.config import LoopConfig
from trmbrl.learning.dataset import Dataset
from trmbrl.learning.step import ControlStep, StepLog
from trmbrl.learning.task import Task

__all__ = ["LearningResult", "LoopConfig", "TrialLog", "WarmStartFit", "default_fit", "learn", "run_trial"]


@dataclasses.dataclass(frozen=True)
class TrialLog:
    """Per-step record of one trial; T steps, D state entries, U controls, A actions.

    Attributes:
        states: observed x_t, (T, D).
        controls: pMPC controls u_t, (T, U); U is the widest phase's, narrower phases'
            entries are NaN-padded.
        next_states: the sample's target x_{t+1}, (T, D): the observed next state, in the
            phase and roles of time t (``Task.target_info``) where the task has them.
        predicted_mean, predicted_var: the model's one-step prediction of x_{t+1} from
            N(x_t, 0) and u_t, (T, D) each (NaN in exploration trials).
        lo, hi: bounds of the control space that u_t was chosen in, (T, U).
        k_s, k_t: K_s (T,) and K_t (T, U) of that space (Eq. 3.6-3.7; 1 and 0 for spaces
            without them, NaN in exploration trials).
        plan_time: wall-clock seconds of the planning call made at step t, (T,).
        plan_cost: its finite-horizon loss, (T,). plan_iterations: its iterations, (T,).
        plan_fallback: whether u_t is the phase's safe control because its plan was
            non-finite (``PlanInfo.finite``) or, in real time, late, (T,).
        rewards: env rewards, (T,).
        actions: the env actions the controls became (``Phase.act``), (T, A).
        phases: index of each step's phase in ``Task.labels``, (T,).
        extras: the logged env ``info`` entries (``Task.log_keys``), each (T, ...).
        exploration: whether all controls were random (no model yet).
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
    actions: np.ndarray
    phases: np.ndarray
    extras: dict
    exploration: bool
    plan_fallback: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, bool))

    @property
    def steps(self) -> int:
        return int(self.states.shape[0])

    def as_dict(self) -> dict[str, np.ndarray]:
        """Flat mapping of NumPy arrays (extras prefixed ``info.``), e.g. for ``np.savez``."""
        out = {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(self)
            if f.name not in ("extras", "exploration")
        }
        out.update({f"info.{k}": v for k, v in self.extras.items()})
        out["exploration"] = np.asarray(self.exploration)
        return out


@dataclasses.dataclass
class LearningResult:
    """What :func:`learn` returns: one log per trial, the last model and samples per phase."""

    trials: list[TrialLog]
    models: dict[Hashable, Any]
    datasets: dict[Hashable, Dataset]

    @property
    def model(self) -> Any:
        """The model of a one-phase task."""
        return _only(self.models, "models")

    @property
    def dataset(self) -> Dataset:
        """The samples of a one-phase task."""
        return _only(self.datasets, "datasets")


def _only(mapping: dict, what: str):
    if len(mapping) != 1:
        raise ConfigError(f"the task has {len(mapping)} phases; use .{what}[label]")
    return next(iter(mapping.values()))


class WarmStartFit:
    """``fit(X, Y, key) -> LGMFF`` with the config's feature and restart settings.

    Each refit is warm-started from the previous fit's hyperparameters (one instance per
    phase, so warm starts never mix phases). It is checkpointable
    (:mod:`trmbrl.learning.checkpoint`): its state is the last fit.
    """

    def __init__(self, config: LoopConfig):
        self.config, self.last = config, None

    def __call__(self, X, Y, key):
        from trmbrl.models import LGMFF, FitOptions

        self.last = LGMFF.fit(
            X,
            Y,
            num_frequencies=self.config.num_frequencies,
            key=key,
            shared_features=self.config.shared_features,
            delta_targets=self.config.delta_targets,
            options=FitOptions(restarts=self.config.fit_restarts),
            init=self.last,
        )
        return self.last

    def checkpoint(self) -> tuple[dict, dict[str, Any]]:
        return {}, ({} if self.last is None else {"last": self.last})

    def restore(self, state: dict, models: dict[str, Any]) -> None:
        self.last = models.get("last")


def default_fit(config: LoopConfig) -> WarmStartFit:
    """A warm-started LGM-FF fit with the config's settings (:class:`WarmStartFit`)."""
    return WarmStartFit(config)


def run_trial(
    task: Task,
    models: Mapping[Hashable, Any],
    spaces: Mapping[Hashable, Any],
    datasets: dict[Hashable, Dataset],
    *,
    trial: int,
    config: LoopConfig,
    key: jax.Array,
    rng: np.random.Generator,
) -> TrialLog:
    """One trial of Algorithm 1; appends its samples to ``datasets`` and returns its log.

    Args:
        task: the task (its env's ``step`` advances one control period).
        models: phase label -> trained model; a missing or None model means random
            exploration in that phase.
        spaces: phase label -> control space of this trial.
        datasets: phase label -> sample set to extend (created on a phase's first sample).
        trial: trial index (stored with the samples).
        config: loop settings.
        key: PRNG key of the planners.
        rng: NumPy generator for env reset seeds and exploration controls.
    """
    env = task.environment
    ctl = ControlStep(task, models, spaces, key, rng, config.explore_in)
    log = StepLog(task)
    ob = ctl.observe(*env.reset(seed=int(rng.integers(2**31))))
    steps = (
        config.exploration_steps
        if (trial < config.exploration_trials and config.exploration_steps)
        else config.max_steps
    )
    seen = {label: len(data) for label, data in datasets.items()}  # what the models hold
    for t in range(steps):
        plan = ctl.plan(ob, t)
        action = ctl.act(ob, plan.u)
        obs, reward, terminated, truncated, info = env.step(action)
        nxt = ctl.observe(obs, info)
        target = ctl.target(ob, nxt)
        if ob.phase not in datasets:
            datasets[ob.phase] = Dataset(ob.x.shape[0], task.phases[ob.phase].control_dim, phase=ob.phase)
        datasets[ob.phase].add(ob.x, plan.u, target, trial)
        if config.online_every and (t + 1) % config.online_every == 0:
            _update_online(ctl, datasets, seen)
        log.record(ob, plan, action, target, reward, nxt.info)
        ob = nxt
        if terminated or truncated or (task.terminate is not None and task.terminate(ob.x, ob.info)):
            break
    return log.finish()


def _update_online(ctl: ControlStep, datasets: dict[Hashable, Dataset], seen: dict[Hashable, int]) -> None:
    """Add each modelled phase's samples since its last update to its model (``update``)."""
    for label, data in datasets.items():
        start = seen.get(label, 0)
        if ctl.explores(label) or len(data) == start:
            continue
        ctl.models[label] = ctl.models[label].update(data.inputs[start:], data.targets[start:])
        seen[label] = len(data)


def learn(
    task: Task,
    config: LoopConfig | None = None,
    *,
    on_trial_end: Callable[[int, TrialLog, dict], None] | None = None,
    fit: Callable[[np.ndarray, np.ndarray, jax.Array], Any] | None = None,
    stop: Callable[[int, TrialLog], bool] | None = None,
    run: Callable[..., TrialLog] | None = None,
    resume: LoopState | None = None,
    on_checkpoint: Callable[[LoopState], None] | None = None,
) -> LearningResult:
    """Run Algorithm 1 on ``task`` for ``config.trials`` trials (or until ``stop`` says so).

    Before each trial every phase's model is refit on that phase's samples (Eq. 4.13) and
    every phase's control space gets its per-trial update (``for_trial(N)``, N = the
    phase's sample count; no recompilation).

    Args:
        task: the task (env, state, phases).
        config: loop settings; None uses ``task.loop``.
        on_trial_end: ``on_trial_end(trial_index, trial_log, models)`` after each trial,
            with the phase -> model mapping that controlled it (empty in exploration).
        fit: ``(X, Y, key) -> model`` used for every phase; default: a warm-started
            :func:`default_fit` per phase.
        stop: ``(trial_index, trial_log) -> bool`` ends learning early when True.
        run: how a trial runs, with :func:`run_trial`'s signature (default: simulated steps;
            :meth:`RealTimeRunner.learn` passes a wall-clock trial).
        resume: a :class:`LoopState` saved by an earlier call with the same task, config
            and fit: learning goes on from its trial as if it had never stopped.
        on_checkpoint: called with the :class:`LoopState` after each trial that does not
            stop learning (after ``on_trial_end``); needs checkpointable fits.

    Returns:
        The trials of this call (from ``resume.trial`` on when resuming), the last models
        and all samples.
    """
    config = task.loop if config is None else config
    run = run_trial if run is None else run
    fits = {label: (default_fit(config) if fit is None else fit) for label in task.labels}
    named = _named_fits(fits, shared=fit is not None)
    if on_checkpoint is not None or resume is not None:
        for name, f in named.items():
            if not is_checkpointable(f):
                what = getattr(f, "__qualname__", type(f).__name__)
                raise ConfigError(
                    f"fit {what!r} ({name}) cannot be checkpointed: it needs checkpoint() "
                    f"and restore() (trmbrl.learning.checkpoint)"
                )
    if resume is None:
        first, rng, key = 0, np.random.default_rng(config.seed), jax.random.key(config.seed)
        datasets: dict[Hashable, Dataset] = {}
        models: dict[Hashable, Any] = {}
    else:
        if set(resume.fits) != set(named):
            raise ConfigError(f"the resumed state has fits {sorted(resume.fits)}, this call {sorted(named)}")
        first, rng, key = resume.trial, resume.generator(), resume.key
        datasets = {label: data.copy() for label, data in resume.datasets.items()}  # state stays as saved
        models = dict(resume.models)
        for name, f in named.items():
            f.restore(*resume.fits[name])
    logs = []
    for trial in range(first, config.trials):
        key, k_fit, k_plan = jax.random.split(key, 3)
        if trial >= config.exploration_trials:
            for i, (label, data) in enumerate(sorted(datasets.items(), key=_order(task))):
                if len(data) < MIN_FIT_SAMPLES:  # the phase keeps exploring
                    continue
                k = k_fit if len(task.phases) == 1 else jax.random.fold_in(k_fit, i)
                models[label] = fits[label](data.inputs, data.targets, k)
        spaces = {
            label: phase.space
            if label not in datasets
            else phase.space.for_trial(max(1, len(datasets[label])))
            for label, phase in task.phases.items()
        }
        planning = planning_models(models, config)
        log = run(task, planning, spaces, datasets, trial=trial, config=config, key=k_plan, rng=rng)
        logs.append(log)
        if on_trial_end is not None:
            on_trial_end(trial, log, dict(models))
        if stop is not None and stop(trial, log):
            break
        if on_checkpoint is not None and trial + 1 < config.trials:
            state = {name: f.checkpoint() for name, f in named.items()}
            samples = {label: data.copy() for label, data in datasets.items()}  # they grow on
            on_checkpoint(LoopState(trial + 1, rng.bit_generator.state, key, samples, dict(models), state))
    return LearningResult(logs, models, datasets)


def _named_fits(fits: dict[Hashable, Any], shared: bool) -> dict[str, Any]:
    """The distinct fit objects by a stable name: one shared fit, or one per phase."""
    if shared:
        return {"shared": next(iter(fits.values()))}
    return {f"phase_{i}": f for i, f in enumerate(fits.values())}


# A fit normalises its data, which needs two samples. A phase reached only once in the
# exploration trials (the biped's DS after a moving start, fig4_9 box seed 4) has fewer.
MIN_FIT_SAMPLES = 2


def planning_models(models: dict[Hashable, Any], config: LoopConfig) -> dict[Hashable, Any]:
    """The models the planner propagates: with ε added under ``config.belief_noise``."""
    if not config.belief_noise:
        return models
    from trmbrl.models.process_noise import WithProcessNoise

    return {label: WithProcessNoise(m) for label, m in models.items()}


def _order(task: Task):
    return lambda item: task.labels.index(item[0])
