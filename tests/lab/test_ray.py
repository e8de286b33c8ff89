"""Ray executor: a 2-seed sweep on a local Ray instance equals the local pool's, bit for bit."""

from __future__ import annotations

import pytest

from trmbrl.lab import registry
from trmbrl.lab import results as R
from trmbrl.lab import sweep as S
from trmbrl.lab.demo_quadratic import DemoQuadraticConfig
from trmbrl.lab.executors import LocalExecutor

ray = pytest.importorskip("ray", reason="Ray is optional: pip install 'trmbrl[ray]' to run this test")

EXP = registry.get("demo_quadratic")
CFG = DemoQuadraticConfig(trials=3, max_steps=10)


def test_ray_and_local_pool_give_identical_results(tmp_path):
    from trmbrl.lab.executors import RayExecutor

    ray_exec = RayExecutor(workers=2)
    events = []
    try:
        on_ray = S.run_sweep(
            EXP, CFG, seeds=[0, 1], sweep_dir=tmp_path / "ray", executor=ray_exec, emit=events.append
        )
    finally:
        ray_exec.close()
    pool = LocalExecutor(2)
    try:
        on_pool = S.run_sweep(EXP, CFG, seeds=[0, 1], sweep_dir=tmp_path / "pool", executor=pool)
    finally:
        pool.close()
    assert [r.status for r in on_ray.results + on_pool.results] == ["done"] * 4
    for seed in (0, 1):
        run = f"runs/base/seed_{seed:03d}"
        assert R.fingerprint(tmp_path / "ray" / run) == R.fingerprint(tmp_path / "pool" / run)
    assert sorted(e[0] for e in events).count("trial") == 6  # progress came back through Ray
    assert R.read_json(tmp_path / "ray" / R.SWEEP)["invocations"][0]["executor"] == "ray"
