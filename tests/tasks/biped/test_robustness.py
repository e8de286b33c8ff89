"""Figs. 4.12-4.13: unseen terrain per trial, the speed schedule, E* per reading, cross walks."""

from __future__ import annotations

import dataclasses
import json

import gymnasium as gym
import jax.numpy as jnp
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from trmbrl.errors import ConfigError
from trmbrl.learning import learn
from trmbrl.tasks.biped import gait as gt
from trmbrl.tasks.biped import oracle as orc
from trmbrl.tasks.biped.env import SpringBipedEnv
from trmbrl.tasks.biped.experiments import BipedRunConfig
from trmbrl.tasks.biped.phases import DS, SS
from trmbrl.tasks.biped.robustness import CrossConfig, SpeedRunConfig, TerrainRunConfig
from trmbrl.tasks.biped.speeds import SpeedSchedule, SpeedScheduleWrapper
from trmbrl.tasks.biped.states import EnergyState
from trmbrl.tasks.biped.task import BIPED_LOOP, make_biped, make_loss, make_space

P = gt.GaitParams()


def _e_star(v):  # Eq. 4.28, written out: m|g|L_stan + ½ m v_p²
    return P.mass * P.gravity * P.l_stance + 0.5 * P.mass * v * v


def test_speeds_parse_and_set_e_star_by_eq_4_28():
    assert SpeedSchedule.parse("0.7").speeds == (0.7,) and not SpeedSchedule.parse("0.7").alternates
    alt = SpeedSchedule.parse("alternating")
    assert alt.speeds == (0.3, 0.7) and alt.alternates
    assert [alt.speed(k) for k in range(4)] == [0.3, 0.7, 0.3, 0.7]
    for v in (0.3, 0.4, 0.7):
        assert gt.target_energy(alt.gait(v)) == pytest.approx(_e_star(v), rel=1e-12)
    with pytest.raises(ConfigError, match="'fast'"):
        SpeedSchedule.parse("fast")
    with pytest.raises(ConfigError, match="-0.3"):
        SpeedSchedule((-0.3,))
    with pytest.raises(ConfigError, match="'slow'"):
        BipedRunConfig(speed="slow")


class _Scripted(gym.Env):
    """Replays (phase, distance) readings."""

    observation_space = gym.spaces.Box(-1, 1, (1,))
    action_space = gym.spaces.Box(-1, 1, (1,))

    def __init__(self, readings):
        self.readings, self.k = readings, 0

    def reset(self, *, seed=None, options=None):
        self.k = 0
        phase, d = self.readings[0]
        return np.zeros(1), {"phase": phase, "distance": d}

    def step(self, action):
        self.k += 1
        phase, d = self.readings[self.k]
        info = {"phase": phase, "distance": d}
        if self.k == 3:
            info["previous_roles"] = {"phase": phase, "distance": d}
        return np.zeros(1), 0.0, False, False, info


def test_the_target_switches_at_the_first_ds_that_begins_past_each_mark():
    readings = [
        (DS, 0.0),
        (SS, 1.0),
        (SS, 5.2),  # past 5 m in SS: no switch yet
        (DS, 5.4),  # the first DS past 5 m: 0.7
        (DS, 10.1),  # past 10 m within that DS: no switch
        (SS, 10.3),
        (DS, 10.6),  # the next DS: back to 0.3
        (SS, 16.0),
        (DS, 21.0),  # two marks at once (15, 20): segment 4 -> 0.3
    ]
    env = SpeedScheduleWrapper(_Scripted(readings), SpeedSchedule.parse("alternating"))
    _, info = env.reset()
    got = [info["v_peak"]]
    for k in range(1, len(readings)):
        _, _, _, _, info = env.step(np.zeros(1))
        got.append(info["v_peak"])
        if k == 3:
            assert info["previous_roles"]["v_peak"] == 0.7
        assert info["target_energy"] == pytest.approx(_e_star(info["v_peak"]), rel=1e-12)
    assert got == [0.3, 0.3, 0.3, 0.7, 0.7, 0.7, 0.3, 0.3, 0.3]
    assert info["speed_segment"] == 4
    assert env.reset()[1]["v_peak"] == 0.3  # a new trial starts at the first speed


@pytest.fixture(scope="module")
def info():
    env = SpringBipedEnv()
    log, _ = orc.run_episode(env, policy=orc.theoretical_policy, seed=0, max_steps=10)
    return log[3].info


def test_the_ds_phase_reads_e_star_and_u_star_from_each_reading(info):
    task = make_biped(speeds=SpeedSchedule.parse("alternating"), loop=BIPED_LOOP)
    ds = task.phases["DS"]
    x = EnergyState()(None, info)
    s = jnp.asarray(np.concatenate([x, np.full_like(x, 1e-3)]))
    for v in (0.3, 0.7):
        reading = {**info, "v_peak": v, "target_energy": _e_star(v)}
        gait = gt.GaitParams(v_peak=v)
        loss = ds.loss_for(None, reading)
        want = make_loss(DS, "energy", gait)(s, None, 0)
        assert float(loss(s, None, 0)) == pytest.approx(float(want), rel=1e-9)
        b = ds.space_for(None, reading, ds.space).bounds(s)
        u_star, _ = gt.ds_kick_velocity(info["energy"], info["phi_sup"], gait)  # Eq. 4.33-4.34
        centre = np.clip(float(u_star), -6, 6)
        assert float(b.lo[0]) == pytest.approx(max(centre - 1.2, -6), abs=1e-4)
        assert float(b.hi[0]) == pytest.approx(min(centre + 1.2, 6), abs=1e-4)
    assert task.phases["SS"].loss_of is None and task.phases["SS"].space_of is None
    # a fixed speed is a gait of its own: no per-reading hooks
    fixed = make_biped(speeds=SpeedSchedule.parse("0.7")).phases["DS"]
    assert fixed.loss_of is None and fixed.space_of is None
    assert fixed.loss.view.gait.v_peak == 0.7
    # the default task is unchanged: E* of the §4.3.3 gait, no hooks
    default = make_biped().phases["DS"]
    assert default.loss == make_loss(DS, "energy") and default.loss.e_star is None
    assert make_space(SS, "energy", "energy", gait=gt.GaitParams(v_peak=0.7)).theoretical.gait.v_peak == 0.7


def test_run_configs_set_the_goal_and_the_ground():
    assert BipedRunConfig().env_options() == {}  # Figs. 4.7/4.9: the env as before
    terrain = SpringBipedEnv(**TerrainRunConfig().env_options())
    assert terrain.config.goal_distance == 10.0 and terrain.config.terrain.max_height == 0.010
    seeds = {terrain.reset(seed=s)[1]["terrain_seed"] for s in range(3)}
    assert len(seeds) == 3
    speed = SpeedRunConfig()
    env = SpringBipedEnv(**speed.env_options())
    assert env.config.goal_distance == 30.0 and env.config.terrain.length > 30.0
    assert env.config.terrain.kind == "flat" and speed.loop.max_steps == 4800
    assert CrossConfig(learnt_at="0.3").walk_at == "0.7" and CrossConfig(learnt_at="0.7").walk_at == "0.3"
    with pytest.raises(ConfigError, match="-1.0"):
        BipedRunConfig(terrain_max_height=-1.0)


def test_every_exploration_trial_walks_on_new_ground():
    loop = dataclasses.replace(BIPED_LOOP, trials=2, max_steps=30, exploration_trials=2)
    task = make_biped(env_options=TerrainRunConfig(terrain_max_height=0.015).env_options(), loop=loop)
    trials = learn(task, loop).trials
    seeds = [np.asarray(t.extras["terrain_seed"]) for t in trials]
    assert all(np.all(s == s[0]) for s in seeds) and seeds[0][0] != seeds[1][0]
    clearance = np.asarray(trials[0].extras["foot_clearance"])
    assert clearance.shape == (trials[0].steps, 2) and np.all(clearance > -0.01)


def test_cross_reads_the_source_runs_config_and_refuses_a_wrong_one(tmp_path):
    from trmbrl.tasks.biped.robustness import learnt_run

    run = tmp_path / "runs" / "speed=0.7" / "seed_001"
    run.mkdir(parents=True)
    cfg = dataclasses.asdict(SpeedRunConfig(speed="0.7", state="tde2", iterations=7))
    (run / "config.json").write_text(json.dumps({"config": cfg, "seed": 1}))
    path, learnt = learnt_run(CrossConfig(source=str(tmp_path), learnt_at="0.7"), 1)
    assert path == run and learnt == SpeedRunConfig(speed="0.7", state="tde2", iterations=7)
    with pytest.raises(ConfigError, match="seed_002"):
        learnt_run(CrossConfig(source=str(tmp_path), learnt_at="0.7"), 2)
    cfg["speed"] = "0.3"  # a run filed under the wrong speed
    (run / "config.json").write_text(json.dumps({"config": cfg, "seed": 1}))
    with pytest.raises(ConfigError, match="'0.3', not '0.7'"):
        learnt_run(CrossConfig(source=str(tmp_path), learnt_at="0.7"), 1)


@pytest.mark.slow  # compiles the biped planner on LGM-FF models: ~50 s idle, ~110 s loaded
def test_cross_walks_frozen_models_at_the_other_speed(tmp_path):
    """A fig4_13 source run (its config and per-phase models) walked at the other speed."""
    from trmbrl.lab.recorder import NullRecorder
    from trmbrl.models import LGMFF
    from trmbrl.models.hyperfit import FitOptions
    from trmbrl.tasks.biped.robustness import run_cross

    loop = dataclasses.replace(BIPED_LOOP, trials=1, max_steps=40)
    res = learn(make_biped(speeds=SpeedSchedule.parse("0.7"), loop=loop), loop)
    run = tmp_path / "src" / "runs" / "speed=0.7" / "seed_002"
    (run / "models").mkdir(parents=True)
    cheap = FitOptions(restarts=1, candidates=1, max_steps=3, escape=False)
    for label, data in res.datasets.items():
        LGMFF.fit(data.inputs, data.targets, num_frequencies=8, options=cheap).save(
            run / "models" / f"trial_004_{label}.npz"
        )
    short = dataclasses.replace(SpeedRunConfig().loop, max_steps=25)
    cfg = dataclasses.asdict(SpeedRunConfig(speed="0.7", loop=short))
    (run / "config.json").write_text(json.dumps({"config": cfg, "seed": 2}))
    rows = [{"trial": k, "sample_time_start": 10.0 * k, "distance": 1.0, "success": False} for k in range(6)]
    pq.write_table(pa.Table.from_pylist(rows), run / "trials.parquet")
    rec = NullRecorder()
    out = run_cross(CrossConfig(source=str(tmp_path / "src"), learnt_at="0.7", walks=2), 2, rec)
    assert out["walks"] == 2 and out["models_after_trial"] == 4
    assert [t["steps"] <= 25 for t in rec.trials] == [True, True]
    assert not any(t["exploration"] for t in rec.trials)  # planned with the frozen models
    # every walk's models were trained on the samples before trial 4 (40 s), and none adds any
    assert [t["sample_time_start"] for t in rec.trials] == [40.0, 40.0]
    with pytest.raises(ConfigError, match="speed=0.3"):
        run_cross(CrossConfig(source=str(tmp_path / "src"), learnt_at="0.3"), 2, rec)


def test_robustness_claims_use_t90_of_flat_ground_and_never_pool_conditions(tmp_path):
    """t₉₀ is where flat ground reaches 90 %; each condition is its own method; the Fig. 4.9
    claims see only the flat 20 m runs; the verdict follows the Wilson interval."""
    from support import TESTS, load_module
    from trmbrl.tasks.biped import claims as C
    from trmbrl.tasks.biped import figures

    tc = load_module(TESTS / "tasks" / "biped" / "test_claims.py")
    dirs = []
    for seed in range(3):
        # flat: after 30 s 9 / 11 succeed, after 60 s 9 / 10 -> t₉₀ = 60 s
        dirs.append(tc._run(tmp_path, "flat", seed, [0, 0, 0] + [1] * 9))
        dirs.append(tc._run(tmp_path, "box", seed, [0] * 12, space="box"))
        # 10 mm: the trials after 60 s succeed but one -> 29 / 30
        ok = [0, 0] + [1] * 10
        ok[5] = int(seed != 0)
        dirs.append(tc._run(tmp_path, "t10", seed, ok, terrain_max_height=0.01, goal_distance=10.0))
        alt = [1, 1] + [0] * 10
        dirs.append(tc._run(tmp_path, "alt", seed, alt, speed="alternating", goal_distance=30.0))
        dirs.append(tc._run(tmp_path, "cross", seed, [1, 1, 1, 1, 0], learnt_at="0.3"))
    result = C.analyse(C.collect(dirs))
    rob = result["robustness"]
    assert rob["after_s"] == 60.0 and "after 60 s" in rob["after_how"]
    t10 = rob["methods"]["ours (terrain 0-10 mm, 10 m)"]
    assert (t10["k"], t10["n"], t10["thesis_rate"]) == (29, 30, 0.95)
    lo = C.wilson_interval(29, 30)[0]
    assert t10["verdict"] == ("shown" if lo > 0.95 else "consistent, not shown")
    alt = rob["methods"]["ours (alternating v_p, 30 m)"]
    assert (alt["k"], alt["n"], alt["verdict"]) == (0, 30, "does not hold")
    cross = rob["methods"]["ours (learnt at 0.3 m/s, walks at 0.7 m/s, 30 m)"]
    assert (cross["k"], cross["n"], cross["thesis_rate"]) == (12, 15, 0.75)  # every walk counts
    # Fig. 4.9's claims compare flat runs only: 3 seed pairs of ours vs the box
    (box,) = result["claims"]["holds=fixed, start=rest"]["box_slower"][:1]
    assert box["seeds"] == [0, 1, 2] and box["a"] == [1.0, 1.0, 1.0]
    shown = figures.split_figures(result["methods"])
    assert sorted(shown) == ["Fig. 4.12", "Fig. 4.13", "Fig. 4.9"]
    assert sorted(shown["Fig. 4.9"]) == ["ours", "standard pMPC"]
    text = "\n".join(C.markdown(result))
    assert "Fig. 4.12, ours (terrain 0-10 mm, 10 m)** (thesis > 95%)" in text
    names = [p.name for p in figures.draw(result, tmp_path / "fig")]
    assert "fig4_12_success_bars_holds-fixed_start-rest.png" in names
    # without flat runs t₉₀ falls back to 120 s, and says so
    alone = C.analyse(C.collect([d for d in dirs if "t10" in str(d)]))["robustness"]
    assert alone["after_s"] == 120.0 and "no flat-ground runs" in alone["after_how"]


def test_videos_draw_each_trial_on_its_own_ground():
    from trmbrl.tasks.biped import terrain as ter
    from trmbrl.tasks.biped.experiments import mujoco_model

    config = TerrainRunConfig(terrain_max_height=0.015)
    cfg = SpringBipedEnv(**config.env_options()).config.terrain
    for seed in (11, 12):
        model = mujoco_model(config, 0, arrays={"info.terrain_seed": np.full(5, seed)})
        np.testing.assert_array_equal(model.hfield_data, ter.hfield_data(cfg, seed))
    assert mujoco_model(BipedRunConfig(), 0).nhfield == 0  # flat ground: a plane


def _speed_arrays():
    """Two strides: SS apexes (highest hip) at 0.31 m/s under v_p 0.3 and 0.74 under 0.7."""
    phase = np.array([DS] * 3 + [SS] * 5 + [DS] * 3 + [SS] * 5)
    z = np.array([0.5] * 3 + [0.6, 0.62, 0.65, 0.61, 0.6] + [0.5] * 3 + [0.6, 0.66, 0.62, 0.61, 0.6])
    vx = np.full(16, 0.5)
    vx[5], vx[12] = 0.31, 0.74
    qpos = np.zeros((16, 11))
    qpos[:, 1] = z
    return {
        "info.distance": np.linspace(4.0, 6.0, 16),
        "info.com_vel": np.stack([vx, np.zeros(16)], axis=1),
        "info.phase": phase,
        "info.v_peak": np.array([0.3] * 11 + [0.7] * 5),
        "qpos": qpos,
    }


def test_the_speed_plot_reads_the_apex_of_every_single_support(tmp_path):
    from trmbrl.tasks.biped import speed_figure as sf

    arrays = _speed_arrays()
    np.testing.assert_array_equal(sf.apex_index(arrays["qpos"][:, 1], arrays["info.phase"]), [5, 12])
    got = sf.tracking(arrays)
    assert got["0.3"]["apexes"] == 1 and got["0.3"]["apex_speed_mean"] == pytest.approx(0.31)
    assert got["0.7"]["apex_speed_rmse"] == pytest.approx(0.04)
    path = sf.speed_profile(arrays, tmp_path / "speed.png", "synthetic")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_alternating_run_logs_what_the_speed_plot_reads():
    loop = dataclasses.replace(BIPED_LOOP, trials=1, max_steps=30)
    log = learn(make_biped(speeds=SpeedSchedule.parse("alternating"), loop=loop), loop).trials[0]
    arrays = {**log.as_dict(), "qpos": np.asarray(log.extras["qpos"])}
    assert set(np.asarray(arrays["info.v_peak"]).tolist()) == {0.3}  # 30 steps stay before 5 m
    np.testing.assert_allclose(arrays["info.target_energy"], _e_star(0.3))
    from trmbrl.tasks.biped import speed_figure as sf

    assert sf.tracking(arrays).keys() <= {"0.3"}


def test_terrain_lines_give_flat_ground_at_the_same_goal(tmp_path):
    """A flat 20 m trial that fell at 12 m walked the 10 m of a terrain trial: it counts
    at the 10 m goal, not at 20 m; trials before t₉₀ (here the 120 s fallback) do not."""
    from support import TESTS, load_module
    from trmbrl.tasks.biped import claims as C
    from trmbrl.tasks.biped import robustness_claims as RC

    tc = load_module(TESTS / "tasks" / "biped" / "test_claims.py")
    flat = tc._run(tmp_path, "flat", 0, [0] * 8)  # never 90 %: t₉₀ = 120 s; trials at 0-210 s
    table = pq.read_table(flat / "trials.parquet").to_pylist()
    # before 120 s: 20 m walks (not counted); after: 12, 9.9, 10.0 and 20 m
    for row, d in zip(table, [20.0, 20.0, 20.0, 20.0, 12.0, 9.9, 10.0, 20.0]):
        row.update(distance=d, success=d >= 20.0)
    pq.write_table(pa.Table.from_pylist(table), flat / "trials.parquet")
    t10 = tc._run(tmp_path, "t10", 0, [0] * 8, terrain_max_height=0.01, goal_distance=10.0)
    groups = C.collect([flat, t10])
    rob = RC.claims(groups)
    assert rob["after_s"] == 120.0
    ref = rob["methods"]["ours (terrain 0-10 mm, 10 m)"]["flat_same_goal"]
    assert (ref["k"], ref["n"]) == (3, 4)  # 12, 10.0 and 20 m; not 9.9
    assert RC.flat_at_goal(groups, 20.0, 120.0)["k"] == 1
    assert RC.flat_at_goal(groups, 30.0, 120.0) is None  # flat walks stop at 20 m
    assert RC.flat_at_goal(groups, 10.0, 120.0, space="none") is None  # no flat No pMPC run given
    none = tc._run(tmp_path, "flat_none", 0, [0] * 8, space="none")
    table[4]["distance"] = 3.0  # the No pMPC run: 10.0 and 20 m walk 10 m, 3 and 9.9 m do not
    pq.write_table(pa.Table.from_pylist(table), none / "trials.parquet")
    ref = RC.flat_at_goal(C.collect([flat, t10, none]), 10.0, 120.0, space="none")
    assert (ref["k"], ref["n"]) == (2, 4)
    assert "Flat ground at the same goal: 3/4 = 75.0%" in "\n".join(RC.markdown(rob))


def test_terrain_lines_give_no_pmpc_on_the_same_ground_only(tmp_path):
    """No pMPC on 0-10 mm ground is the 10 mm line's baseline, never the 15 mm line's."""
    from support import TESTS, load_module
    from trmbrl.tasks.biped import claims as C
    from trmbrl.tasks.biped import robustness_claims as RC

    tc = load_module(TESTS / "tasks" / "biped" / "test_claims.py")
    kw = dict(goal_distance=10.0)
    dirs = [
        tc._run(tmp_path, "t10", 0, [0] * 8, terrain_max_height=0.01, **kw),
        tc._run(tmp_path, "t15", 0, [0] * 8, terrain_max_height=0.015, **kw),
        # trials at 120, 150, 180, 210 s: 3 of 4 succeed
        tc._run(tmp_path, "none10", 0, [1] * 4 + [1, 0, 1, 1], space="none", terrain_max_height=0.01, **kw),
    ]
    rob = RC.claims(C.collect(dirs))
    t10, t15 = rob["methods"]["ours (terrain 0-10 mm, 10 m)"], rob["methods"]["ours (terrain 0-15 mm, 10 m)"]
    assert (t10["none_same_condition"]["k"], t10["none_same_condition"]["n"]) == (3, 4)
    assert t15["none_same_condition"] is None
    assert "No pMPC (terrain 0-10 mm, 10 m)" not in rob["methods"]  # a baseline, not a claim
    assert "No pMPC on the same ground: 3/4 = 75.0%" in "\n".join(RC.markdown(rob))
    pairs = t10["ours_vs_none"]  # seed 0: ours 0 / 4 after 120 s, No pMPC 3 / 4
    assert pairs["seeds"] == [0] and pairs["mean_diff"] == pytest.approx(-0.75)


def test_speed_and_cross_lines_give_no_pmpc_at_their_own_walking_speed(tmp_path):
    """No pMPC at v_p 0.7 is the 0.7 line's baseline and that of the models learnt at 0.3
    that walk at 0.7; never the 0.3 line's."""
    from support import TESTS, load_module
    from trmbrl.tasks.biped import claims as C
    from trmbrl.tasks.biped import robustness_claims as RC

    tc = load_module(TESTS / "tasks" / "biped" / "test_claims.py")
    kw = dict(goal_distance=30.0)
    dirs = [
        tc._run(tmp_path, "v3", 0, [0] * 4 + [1, 0, 0, 0], speed="0.3", **kw),
        tc._run(tmp_path, "v7", 0, [0] * 8, speed="0.7", **kw),
        # trials at 120, 150, 180, 210 s: 1 of 4 succeed
        tc._run(tmp_path, "none7", 0, [1] * 4 + [0, 0, 1, 0], space="none", speed="0.7", **kw),
        tc._run(tmp_path, "cross", 0, [0, 0, 0, 0, 0], learnt_at="0.3"),
    ]
    rob = RC.claims(C.collect(dirs))["methods"]
    v3, v7 = rob["ours (v_p 0.3 m/s, 30 m)"], rob["ours (v_p 0.7 m/s, 30 m)"]
    cross = rob["ours (learnt at 0.3 m/s, walks at 0.7 m/s, 30 m)"]
    assert v3["none_same_condition"] is None and "ours_vs_none" not in v3
    assert (v7["none_same_condition"]["k"], v7["none_same_condition"]["n"]) == (1, 4)
    assert v7["ours_vs_none"]["mean_diff"] == pytest.approx(-0.25)  # ours 0 / 4 after 120 s
    assert cross["none_same_condition"] == v7["none_same_condition"]
    assert "ours_vs_none" not in cross  # frozen walks are not paired with learning trials
    text = "\n".join(RC.markdown({"after_s": 120.0, "after_how": "", "methods": rob}))
    assert "No pMPC at the same v_p: 1/4 = 25.0%" in text
    assert "No pMPC at the walking speed, after 120 s: 1/4 = 25.0%" in text


def test_condition_figures_pair_no_pmpc_with_ours_in_one_hue():
    """Fig. 4.13 once coloured its 8 methods by name order: No pMPC at 0.3 m/s sat four bars
    away from ours at 0.3 m/s, in an unrelated colour."""
    from trmbrl.tasks.biped import figures

    def m(space, speed):
        return {"space": space, "speed": speed, "terrain": 0.0}

    methods = {
        "ours 0.3": m("energy", "0.3"),
        "ours 0.7": m("energy", "0.7"),
        "none 0.7": m("none", "0.7"),
        "cross": m("energy", "0.3->0.7"),
        "none 0.3": m("none", "0.3"),
    }
    order = sorted(
        methods, key=lambda k: (figures._condition(methods[k]), figures._thesis_order(methods[k]), k)
    )
    assert order == ["none 0.3", "ours 0.3", "none 0.7", "ours 0.7", "cross"]
    styles = figures._styles(methods, order)
    hue = {k: tuple(np.asarray(s["line"]["color"])) for k, s in styles.items()}
    assert hue["none 0.3"] == hue["ours 0.3"] != hue["ours 0.7"] == hue["none 0.7"] != hue["cross"]
    assert styles["none 0.3"]["bar"]["hatch"] and "hatch" not in styles["ours 0.3"]["bar"]
    flat = {"ours": m("energy", "0.4"), "No pMPC": m("none", "0.4")}
    assert figures._styles(flat, list(flat)) == {k: {"bar": {}, "line": {}} for k in flat}  # Fig. 4.9's cycle
