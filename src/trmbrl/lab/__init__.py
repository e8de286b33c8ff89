"""Experiment tooling: registered experiments, run directories, resumable sweeps, figures.

Modules (one concept each; nothing is imported here, so ``import trmbrl.lab.video``
stays light):

- :mod:`~trmbrl.lab.registry`: ``@register(name, Config, ...)`` and ``get(name)``.
- :mod:`~trmbrl.lab.config`: strict JSON round trips and dotted overrides of typed,
  frozen configs (unknown keys are errors that list the valid keys).
- :mod:`~trmbrl.lab.recorder`: :class:`Recorder`, what a run writes through
  (``log_trial``, ``save_model``, and ``callback`` for learning loops).
- :mod:`~trmbrl.lab.results`: the run-directory layout, atomic writes, readers.
- :mod:`~trmbrl.lab.runner`: execute one run (config.json, meta.json, failures).
- :mod:`~trmbrl.lab.sweep`: seed x grid sweeps that resume where they stopped.
- :mod:`~trmbrl.lab.executors`: in-process, local process pool, Ray.
- :mod:`~trmbrl.lab.progress`: rich progress bars and summary tables.
- :mod:`~trmbrl.lab.stats`, :mod:`~trmbrl.lab.plots`,
  :mod:`~trmbrl.lab.report`: mean ± 95 % CI, success bars, heatmaps, report.md.
- :mod:`~trmbrl.lab.video`: headless MP4s of MuJoCo state sequences.
- :mod:`~trmbrl.lab.commands`: what each ``trmbrl`` subcommand does.
- Experiments: :mod:`~trmbrl.tasks.toy.experiments` (thesis §3.3, the toy arm) and
  :mod:`~trmbrl.lab.demo_quadratic` (a millisecond stand-in for tests).
"""
