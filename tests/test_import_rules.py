"""The package's import rules (pyproject ``[tool.importlinter]``) hold, and the checker bites.

import-linter (on grimp's import graph) checks declarative contracts: the layers
entry points > tasks > lab > learning > planning | states > models, the biped task's
independence from the arm tasks, envs without objectives, and states without a simulator.
"""

import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
LINT = [
    sys.executable,
    "-c",
    "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())",
]


def _lint(cwd, *args, env=None):
    return subprocess.run([*LINT, *args], cwd=cwd, capture_output=True, text=True, env=env, timeout=300)


def test_the_package_keeps_its_import_rules():
    out = _lint(ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "0 broken" in out.stdout and "4 kept" in out.stdout


def test_an_upward_import_is_reported(tmp_path):
    pkg = tmp_path / "layered"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "engine.py").write_text("import layered.lab  # upward: the engine imports the lab\n")
    (pkg / "lab.py").write_text("import layered.engine\n")
    cfg = tmp_path / "contracts.ini"
    cfg.write_text(
        "[importlinter]\nroot_package = layered\n\n[importlinter:contract:1]\n"
        "name = layers\ntype = layers\nlayers =\n    layered.lab\n    layered.engine\n"
    )
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    out = _lint(tmp_path, "--config", str(cfg), env=env)
    assert out.returncode != 0 and "layered.engine -> layered.lab" in out.stdout, out.stdout
