"""The explicit experiment registry: each listed module registers exactly its names, and
``trmbrl list`` reads the list without importing any experiment, JAX, MuJoCo or tyro."""

import importlib
import subprocess
import sys

from trmbrl.lab import registry


def test_each_listed_module_registers_exactly_the_listed_experiments():
    for module in registry.experiment_modules():
        importlib.import_module(module)
    registered = {
        n: e.module for n, e in registry._REGISTRY.items() if e.module in registry.experiment_modules()
    }
    assert registered == {n: m for n, (m, _) in registry.EXPERIMENTS.items()}
    for name, (_, description) in registry.EXPERIMENTS.items():
        assert registry.get(name).description == description


def test_list_imports_no_experiment_and_no_heavy_package():
    code = (
        "import sys; from trmbrl.cli import main; main(['list']); "
        "heavy = [m for m in sys.modules if m.split('.')[0] in ('jax', 'mujoco', 'tyro') "
        "or m.endswith('.experiments') or m == 'trmbrl.lab.demo_quadratic']; "
        "assert not heavy, heavy"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    for name in registry.EXPERIMENTS:
        assert name in out.stdout
