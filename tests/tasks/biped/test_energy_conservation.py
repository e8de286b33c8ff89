"""The series-elastic leg model is conservative: no friction, damping or contact, the
torso welded in the air, motors locked, a leg released from a displaced pose."""

import mujoco
import numpy as np
import pytest

from trmbrl.tasks.biped import kinematics as kin
from trmbrl.tasks.biped.model import LEGS, BipedModelConfig, build_mjcf

LOCK = ((1.2, -0.1), (1.3, 0.0))  # θ^act per leg [rad]
DEFLECT = ((0.3, -0.25), (0.1, 0.05))  # released spring deflections [rad]
DT = 2e-4


def _model(linkage):
    cfg = BipedModelConfig(
        fixed_torso=True,
        lock_motors=True,
        locked_act=LOCK,
        joint_damping=0.0,
        spring_damping=0.0,
        joint_friction=0.0,
        integrator="RK4",
        timestep=DT,
        linkage=linkage,
        eq_solref=(2.5 * DT, 1.0),
        eq_solimp=(0.9999, 0.9999, 0.001),
    )
    m = mujoco.MjModel.from_xml_string(build_mjcf(cfg))
    d = mujoco.MjData(m)
    adr = {m.joint(j).name: m.jnt_qposadr[j] for j in range(m.njnt)}
    for (a1, a2), (s1, s2), side in zip(LOCK, DEFLECT, LEGS):
        t1, t2 = a1 + s1, a2 + s2
        d.qpos[adr[f"spr1_{side}"]] = s1
        d.qpos[adr[f"knee_{side}"]] = kin.knee_angle(t1, t2)
        if linkage == "equality":
            d.qpos[adr[f"spr2_{side}"]] = s2
            d.qpos[adr[f"rod_{side}"]] = t1 - t2
    mujoco.mj_forward(m, d)
    return m, d, adr


def _spring_deflections(m, d, adr, linkage):
    out = []
    for (a1, a2), side in zip(LOCK, LEGS):
        s1 = d.qpos[adr[f"spr1_{side}"]]
        if linkage == "equality":
            s2 = d.qpos[adr[f"spr2_{side}"]]
        else:  # θ2 = θ1 + knee - θ_knee, minus the locked θ2^act
            s2 = a1 + s1 + d.qpos[adr[f"knee_{side}"]] - kin.THETA_KNEE - a2
        out += [s1, s2]
    return np.array(out)


def _mechanical_energy(m, d, adr, linkage):
    """Σ_bodies (½ m v_c² + ½ ωᵀIω + m g z_c) + ½ k Σ θ_spr², computed from body states."""
    g = -m.opt.gravity[2]
    e = 0.0
    vel = np.zeros(6)
    for b in range(1, m.nbody):
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, b, vel, 0)
        w, v0 = vel[:3], vel[3:]
        vc = v0 + np.cross(w, d.xipos[b] - d.xpos[b])
        rot = d.ximat[b].reshape(3, 3)
        inertia = rot @ np.diag(m.body_inertia[b]) @ rot.T
        e += 0.5 * m.body_mass[b] * vc @ vc + 0.5 * w @ inertia @ w + m.body_mass[b] * g * d.xipos[b, 2]
    s = _spring_deflections(m, d, adr, linkage)
    return e + 0.5 * 150.0 * s @ s


@pytest.mark.parametrize("linkage", ["tendon", "equality"])
def test_released_leg_conserves_energy(linkage):
    m, d, adr = _model(linkage)
    assert m.nu == 0 and m.nv == (4 if linkage == "tendon" else 8)
    e0 = _mechanical_energy(m, d, adr, linkage)
    spring0 = 0.5 * 150.0 * np.sum(np.square(DEFLECT))
    es, spring_min = [], np.inf
    for k in range(int(2.0 / DT)):
        mujoco.mj_step(m, d)
        if k % 25 == 0:
            mujoco.mj_forward(m, d)  # velocities/positions of the same instant
            es.append(_mechanical_energy(m, d, adr, linkage))
            s = _spring_deflections(m, d, adr, linkage)
            spring_min = min(spring_min, 0.5 * 150.0 * s @ s)
    drift = np.max(np.abs(np.array(es) - e0))
    # the leg really swings: its springs hand most of their energy to motion and back
    assert spring_min < 0.5 * spring0
    assert drift <= 0.01 * abs(e0)
    # stricter: within 1 % of the energy put in by displacing the springs
    assert drift <= 0.01 * spring0


def test_energy_matches_mujoco_bookkeeping():
    """Our body-by-body energy agrees with MuJoCo's own (mjENBL_ENERGY) at rest and moving."""
    m, d, adr = _model("tendon")
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    for _ in range(300):
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    assert d.energy[1] > 0.1  # moving
    ours = _mechanical_energy(m, d, adr, "tendon")
    np.testing.assert_allclose(ours, d.energy.sum(), rtol=1e-9, atol=1e-9)
