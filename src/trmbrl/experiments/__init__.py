"""Experiment tooling: registered experiments, run directories, resumable sweeps, figures.

Modules (one concept each; nothing is imported here, so ``import trmbrl.experiments.video``
stays light):

- :mod:`~trmbrl.experiments.registry`: ``@register(name, Config, ...)`` and ``get(name)``.
- :mod:`~trmbrl.experiments.config`: strict JSON round trips and dotted overrides of typed,
  frozen configs (unknown keys are errors that list the valid keys).
- :mod:`~trmbrl.experiments.recorder`: :class:`Recorder`, what a run writes through
  (``log_trial``, ``save_model``, and ``callback`` for learning loops).
- :mod:`~trmbrl.experiments.results`: the run-directory layout, atomic writes, readers.
- :mod:`~trmbrl.experiments.runner`: execute one run (config.json, meta.json, failures).
- :mod:`~trmbrl.experiments.sweep`: seed x grid sweeps that resume where they stopped.
- :mod:`~trmbrl.experiments.executors`: in-process, local process pool, Ray.
- :mod:`~trmbrl.experiments.progress`: rich progress bars and summary tables.
- :mod:`~trmbrl.experiments.stats`, :mod:`~trmbrl.experiments.plots`,
  :mod:`~trmbrl.experiments.report`: mean ± 95 % CI, success bars, heatmaps, report.md.
- :mod:`~trmbrl.experiments.video`: headless MP4s of MuJoCo state sequences.
- :mod:`~trmbrl.experiments.commands`: what each ``trmbrl`` subcommand does.
- Experiments: :mod:`~trmbrl.experiments.toy_tracking` (thesis §3.3, the toy arm) and
  :mod:`~trmbrl.experiments.demo_quadratic` (a millisecond stand-in for tests).
"""
