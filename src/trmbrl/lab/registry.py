"""The experiment registry: a name -> (typed config, run function, plot and video hooks).

An experiment is registered once, by name, next to its run function::

    @register("demo_quadratic", DemoQuadraticConfig, description="...")
    def run(config: DemoQuadraticConfig, seed: int, rec: Recorder) -> dict | None: ...

The run function receives the resolved config, the seed (which must fully determine the
run) and a :class:`~trmbrl.lab.recorder.Recorder` for the run directory. It may
return a dict of summary numbers for the sweep table; by default the last trial's metrics
are used.

Built-in experiments live in the modules of this package other than the tooling ones
(``trmbrl.tasks.toy.experiments``, ``.mixing``, ...); :func:`load_all` imports them.
Other packages add theirs through the ``trmbrl.experiments`` entry-point group (each entry
point names a module that calls :func:`register` at import).
"""

from __future__ import annotations

import importlib
import importlib.metadata
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from trmbrl.errors import ConfigError
from trmbrl.lab.config import check_config_class, undocumented_fields, unknown_key_error

_TOY = "trmbrl.tasks.toy.experiments"
_MIXING = "trmbrl.tasks.mixing.experiments"
_SCOOPING = "trmbrl.tasks.scooping.experiments"
_GYM = "trmbrl.tasks.gymnasium"
_BIPED = "trmbrl.tasks.biped.experiments"
_ROBUST = "trmbrl.tasks.biped.robustness"
#: name -> (module that registers it, description): the built-in experiments.
EXPERIMENTS: dict[str, tuple[str, str]] = {
    "demo_quadratic": (
        "trmbrl.lab.demo_quadratic",
        "Tiny seeded learning task (point mass finds a quadratic's minimum); for tests.",
    ),
    "fig3_6": (_MIXING, "Mixing: tracking error and top stick forces vs ln α_s, ln α_t (Fig. 3.6)."),
    "fig3_7": (_MIXING, "Mixing: fixed vs linear changing vs ours, top-5 % force, K_s (Fig. 3.7)."),
    "fig3_8": (_MIXING, "Mixing: max stick force per location over the bowl (Fig. 3.8)."),
    "fig3_14": (
        _SCOOPING,
        "Scooping: top-view exploration around the reference, fixed vs linear changing vs ours (Fig. 3.14).",
    ),
    "fig3_15": (_SCOOPING, "Scooping: scattered particles after the 6th successful scoop (Fig. 3.15)."),
    "pendulum": (
        f"{_GYM}.pendulum.experiments",
        "Gymnasium Pendulum-v1 swing-up learnt from scratch; interactions to |θ| < 0.2 rad (issue 17).",
    ),
    "mountain_car": (
        f"{_GYM}.mountain_car.experiments",
        "Gymnasium MountainCarContinuous-v0, action repeat 5, from scratch; interactions to goal (issue 17).",
    ),
    "reacher": (
        f"{_GYM}.reacher.experiments",
        "Gymnasium Reacher-v5 learnt from scratch; episodes ending within 1 cm of the target (issue 17).",
    ),
    "fig4_7": (
        _BIPED,
        "Biped: energy 9-dim vs TDE2 13-dim vs standard 16-dim state, success vs sample time (Fig. 4.7).",
    ),
    "fig4_9": (_BIPED, "Biped: No pMPC vs standard pMPC (box) vs energy-aware space (Fig. 4.9)."),
    "table4_3": (_BIPED, "Biped: time per pMPC iteration for 9/13/16-dim states (Table 4.3)."),
    "fig4_12": (_ROBUST, "Biped: ours learning on unseen ground of 0-10 / 0-15 mm, 10 m walks (Fig. 4.12)."),
    "fig4_13": (_ROBUST, "Biped: ours at v_p 0.3, 0.7 m/s, alternating every 5 m; 30 m walks (Fig. 4.13)."),
    "cross": (_ROBUST, "Biped: fig4_13's frozen models learnt at one speed walk at the other (Fig. 4.13)."),
    "toy_tracking": (_TOY, "2-DoF MuJoCo arm learns to track a 0.1 m circle (LGM-FF + ahead pMPC, Alg. 1)."),
}
ENTRY_POINT_GROUP = "trmbrl.experiments"  # a public contract: kept across the move
LOAD_ERRORS: dict[str, str] = {}  # module -> "ExcType: message" of modules that failed to import


@dataclass(frozen=True)
class PlotSpec:
    """Which recorded columns ``trmbrl plot`` draws for an experiment.

    Attributes:
        metrics: Per-trial metrics drawn as mean ± 95 % CI across seeds against the trial;
            empty draws every numeric per-trial metric.
        time_column: Per-trial metric holding the cumulative collected sample time [s];
            when set, metrics are also drawn against it (thesis Figs. 4.7, 4.9).
        success_column: Per-trial boolean metric; drawn as success-rate bars of the last
            trial per setting (thesis Figs. 4.12, 4.13).
        heatmaps: Per-step columns ``(x, y, value)``, one triple per map; each is drawn as
            the maximum value per workspace cell over all runs of a setting (Fig. 3.8).
        headline: Metric shown in the summary table and the report's key numbers.
        analysis: ``analysis(groups) -> (markdown lines, json-able dict)`` over the
            setting -> run directories of a sweep; its section is added to report.md and
            its dict written to ``analysis.json`` (e.g. the thesis' claims, tested).
        labels: ``(metric, "human name [unit]")`` pairs for the curves' titles and axes;
            a metric without one is labelled by its column name.
        setting_names: ``setting key -> legend name`` (e.g. ``"space=fixed" -> "fixed"``);
            None keeps the sweep's keys.
    """

    metrics: tuple[str, ...] = ()
    time_column: str | None = None
    success_column: str | None = None
    heatmaps: tuple[tuple[str, str, str], ...] = ()
    headline: str | None = None
    analysis: Callable[[dict], tuple[list[str], dict]] | None = None
    labels: tuple[tuple[str, str], ...] = ()
    setting_names: Callable[[str], str] | None = None

    def label(self, metric: str) -> str:
        """The metric's human name with its unit, else the column name."""
        return dict(self.labels).get(metric, metric)

    def setting_name(self, setting: str) -> str:
        """The legend name of a sweep setting key."""
        return setting if self.setting_names is None else self.setting_names(setting)


@dataclass(frozen=True)
class Experiment:
    """A registered experiment.

    Attributes:
        name: Registry name, used on the command line.
        config_cls: Frozen dataclass of the run's settings (defaults = thesis settings).
        run: ``run(config, seed, rec) -> dict | None``.
        description: One line for ``trmbrl list`` and ``--help``.
        module: Module that registers the experiment (imported again in worker processes).
        env_id: Gymnasium id of the environment it runs on, if any.
        mujoco_model: ``mujoco_model(config, seed) -> mujoco.MjModel`` for ``trmbrl video``; the
            run must then save ``qpos`` (T, nq), optionally ``qvel`` (T, nv) and
            ``mocap_pos`` (T, nmocap, 3), and ``dt`` [s] in each trial's arrays. A
            ``mujoco_model`` that takes an ``arrays`` keyword gets the trial's arrays, so
            a scene that changes per trial (the biped's fresh terrain) is drawn as it was.
        plot: What ``trmbrl plot`` draws.
        wall_clock_keys: Glob patterns of recorded metrics/arrays that measure wall-clock
            time (e.g. ``plan_time*``): the only values a seed does not determine, so
            reproducibility fingerprints leave them out.
        default_grid: ``KEY=V1,V2`` items ``trmbrl sweep`` uses when no ``--grid`` is given
            (the settings of the reproduced figure).
        default_seeds: seeds per setting when ``--seeds`` is not given (None: the CLI's).
    """

    name: str
    config_cls: type
    run: Callable[..., dict | None]
    description: str
    module: str
    env_id: str | None = None
    mujoco_model: Callable[[Any], Any] | None = None
    plot: PlotSpec = field(default_factory=PlotSpec)
    wall_clock_keys: tuple[str, ...] = ()
    default_grid: tuple[str, ...] = ()
    default_seeds: int | None = None


_REGISTRY: dict[str, Experiment] = {}
_loaded = False


def register(
    name: str,
    config_cls: type,
    *,
    description: str | None = None,
    env_id: str | None = None,
    mujoco_model: Callable[[Any], Any] | None = None,
    plot: PlotSpec = PlotSpec(),
    wall_clock_keys: tuple[str, ...] = (),
    default_grid: tuple[str, ...] = (),
    default_seeds: int | None = None,
) -> Callable[[Callable], Callable]:
    """Decorator registering ``run(config, seed, rec)`` as experiment ``name``.

    Raises:
        ConfigError: ``config_cls`` is not a frozen dataclass, a field lacks a docstring,
            or another experiment already uses ``name``.
    """
    check_config_class(config_cls)
    if description is None:
        if name not in EXPERIMENTS:
            raise ConfigError(f"experiment {name!r} is not in registry.EXPERIMENTS; pass description=")
        description = EXPERIMENTS[name][1]
    missing = undocumented_fields(config_cls)
    if missing:
        raise ConfigError(f"{config_cls.__name__} fields without a docstring: {missing}")

    def decorator(run: Callable) -> Callable:
        previous = _REGISTRY.get(name)
        if previous is not None and previous.module != run.__module__:
            raise ConfigError(f"experiment {name!r} is already registered by {previous.module}")
        _REGISTRY[name] = Experiment(
            name=name,
            config_cls=config_cls,
            run=run,
            description=description,
            module=run.__module__,
            env_id=env_id,
            mujoco_model=mujoco_model,
            plot=plot,
            wall_clock_keys=tuple(wall_clock_keys),
            default_grid=tuple(default_grid),
            default_seeds=default_seeds,
        )
        return run

    return decorator


def experiment_modules() -> list[str]:
    """The built-in experiment modules (from :data:`EXPERIMENTS`)."""
    return sorted({module for module, _ in EXPERIMENTS.values()})


def _load(name: str, load: Callable[[], Any]) -> None:
    try:
        load()
    except Exception as exc:  # noqa: BLE001 (reported, see load_all)
        LOAD_ERRORS[name] = f"{type(exc).__name__}: {exc}"


def load_all() -> None:
    """Import the built-in experiment modules and the entry points (once per process).

    A module that fails to import does not hide the others: its error is kept in
    :data:`LOAD_ERRORS`, shown by ``trmbrl list`` and by :func:`get` for unknown names.
    """
    global _loaded
    if _loaded:
        return
    _loaded = True
    for module in experiment_modules():
        _load(module, lambda m=module: importlib.import_module(m))
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        _load(ep.value, ep.load)


def listing() -> dict[str, str]:
    """name -> description of the built-in experiments, without importing any of them."""
    return {name: desc for name, (_, desc) in sorted(EXPERIMENTS.items())}


def names() -> list[str]:
    """Return the sorted names of all registered experiments."""
    load_all()
    return sorted(_REGISTRY)


def get(name: str, module: str | None = None) -> Experiment:
    """Return experiment ``name``, importing ``module`` first if given (for worker processes).

    Raises:
        ConfigError: No experiment has that name; the message lists the registered ones.
    """
    if name not in _REGISTRY:
        module = module or EXPERIMENTS.get(name, (None, ""))[0]
        if module is not None:
            _load(module, lambda: importlib.import_module(module))
    if name not in _REGISTRY:
        load_all()
    if name not in _REGISTRY:
        err = unknown_key_error(name, _REGISTRY, "the experiment registry")
        if LOAD_ERRORS:
            failed = "; ".join(f"{m} ({e})" for m, e in sorted(LOAD_ERRORS.items()))
            err = ConfigError(f"{err} (modules that failed to import: {failed})")
        raise err
    return _REGISTRY[name]
