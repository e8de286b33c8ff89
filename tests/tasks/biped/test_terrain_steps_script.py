"""scripts/biped_terrain_steps.py: the step height under each touchdown, read on the trial's ground."""

import numpy as np
import pytest

from support import SCRIPTS, load_module
from trmbrl.tasks.biped import terrain as ter
from trmbrl.tasks.biped.env import SpringBipedEnv
from trmbrl.tasks.biped.phases import DS, SS

TERRAIN = {"kind": "uneven", "max_height": 0.015}
SEED = 7


@pytest.fixture(scope="module")
def script():
    return load_module(SCRIPTS / "biped_terrain_steps.py")


def test_touchdowns_are_the_first_ds_step_after_each_ss(script):
    phase = np.array([DS, DS, SS, SS, DS, DS, SS, DS])
    assert script.touchdowns(phase).tolist() == [4, 7]


@pytest.mark.parametrize("root_x", [2.0, 3.37, 6.81])
def test_the_step_height_is_the_landing_foots_ground_minus_the_support_foots(script, root_x):
    env = SpringBipedEnv(terrain=TERRAIN)
    _, info = env.reset(options={"terrain_seed": SEED})
    feet_x = info["foot_pos"][:, 0] - info["com_pos"][0]  # the reset pose's feet, hip at 0
    qpos = info["qpos"].copy()
    qpos[env.unwrapped._qadr["root_x"]] += root_x - info["com_pos"][0]
    phase = np.array([DS, SS, SS, DS])
    clearance = np.zeros((4, 2))
    clearance[1:3, 1] = 0.05  # foot 1 swings, foot 0 supports
    arrays = {
        "info.terrain_seed": np.full(4, SEED),
        "info.phase": phase,
        "qpos": np.tile(qpos, (4, 1)),
        "info.foot_clearance": clearance,
    }
    # independent of the replay: the terrain module's heights under the shifted feet
    cfg = ter.TerrainConfig(**TERRAIN)
    ground = ter.ground_height(cfg, ter.heights(cfg, SEED), root_x + feet_x)
    dh, idx = script.step_heights(env, arrays)
    assert idx.tolist() == [3]
    np.testing.assert_allclose(dh, [ground[1] - ground[0]], atol=1e-9)
    assert ground[1] != ground[0]  # the feet stand on different heights: the sign is tested
    clearance[:, [0, 1]] = clearance[:, [1, 0]]  # now foot 0 lands: the sign flips
    np.testing.assert_allclose(script.step_heights(env, arrays)[0], [ground[0] - ground[1]], atol=1e-9)


def test_the_ds_end_error_is_read_at_the_last_step_of_the_ds_after_each_touchdown(script):
    phase = np.array([SS, DS, DS, DS, SS, DS, DS])
    energy = np.zeros((7, 4))
    energy[:, 0] = [0, 0, 0, 9.5, 0, 0, 0]
    arrays = {"info.phase": phase, "info.energy": energy}
    errors = script.ds_end_errors(arrays, np.array([1, 5]), e_star=10.0)
    assert errors[0] == pytest.approx(0.5)
    assert np.isnan(errors[1])  # the trial ended inside that DS
