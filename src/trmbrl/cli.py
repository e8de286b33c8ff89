"""The ``trmbrl`` command line (parsing and dispatch: :mod:`trmbrl.lab.parser`).

::

    trmbrl list [--verbose]
    trmbrl run EXPERIMENT [--seed S] [--out DIR] [--FIELD VALUE ...]
    trmbrl sweep EXPERIMENT --seeds N [--grid KEY=V1,V2 ...] [--workers K]
                 [--executor local|ray] [--address HOST:PORT] [--out DIR] [--FIELD VALUE ...]
    trmbrl plot RUN_OR_SWEEP_DIR [--out DIR]
    trmbrl video RUN_DIR [--trial K]
    trmbrl bench [--pattern GLOB] [--json]

Every experiment's config fields become ``--field`` options of ``run`` and ``sweep`` (their
docstrings are the help text, their defaults the thesis settings). An unknown or
misspelled option is an error that suggests the closest option and lists all valid ones.
Exit codes: 0 success, 1 a sweep finished with failed runs, 2 a usage or run error.
"""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``trmbrl`` console script; returns the exit code.

    ``trmbrl list`` imports neither tyro, JAX, MuJoCo nor any experiment: it reads the
    registry's explicit list.
    """
    from trmbrl.errors import TrmbrlError

    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv[:1] == ["list"] and set(argv[1:]) <= {"--verbose", "--no-verbose"}:
            from trmbrl.lab.listing import list_experiments

            list_experiments(argv[1:] == ["--verbose"])
            return 0
        from trmbrl.lab.parser import run

        return run(argv)
    except TrmbrlError as exc:
        print(f"trmbrl: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
