"""The shared shape of a task's claims check: a ``report.md`` hook and a command line.

A task's claims module defines ``check(run_dirs) -> (result, markdown_lines)``; these two
helpers turn it into the ``PlotSpec.analysis`` hook of ``trmbrl plot`` and into
``python -m trmbrl.tasks.<task>.claims DIR [DIR ...] --out OUT``, which merges the runs
under the given sweep or run directories and writes ``claims.md`` and ``claims.json``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from trmbrl.lab import results as R

Check = Callable[[list[Path]], tuple[dict, list[str]]]


def report_section(check: Check, groups: dict[str, list[Path]]) -> tuple[list[str], dict]:
    """``PlotSpec.analysis`` hook: ``check`` on every run of a sweep's settings."""
    result, lines = check([p for runs in groups.values() for p in runs])
    return lines, result


def main(check: Check, task: str, argv=None) -> Path:
    """Run ``check`` on the runs below the directories on the command line."""
    ap = argparse.ArgumentParser(description=f"Check the thesis' {task} claims on sweeps.")
    ap.add_argument("dirs", nargs="+", type=Path, help="sweep or run directories")
    ap.add_argument("--out", type=Path, default=Path("claims"), help="output directory")
    args = ap.parse_args(argv)
    result, lines = check([r for d in args.dirs for r in R.find_runs(d)])
    return R.write_result(args.out, "claims", result, lines)


__all__ = ["Check", "main", "report_section"]
