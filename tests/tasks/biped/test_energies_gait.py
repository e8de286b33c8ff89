"""Energies (Eq. 4.4-4.6, 4.27), E* (Eq. 4.28), theoretical velocities and requirements."""

import math

import numpy as np
import pytest

from trmbrl.tasks.biped import energies, gait
from trmbrl.tasks.biped import kinematics as kin


def test_target_energy_is_thesis_value():
    p = gait.GaitParams()
    assert gait.target_energy(p) == pytest.approx(54.426, abs=5e-4)
    # independent: m g (0.5 cos 14°) + ½ m 0.4²
    assert gait.target_energy(p) == pytest.approx(
        11.25 * 9.807 * 0.5 * math.cos(math.radians(14)) + 0.5 * 11.25 * 0.16, rel=1e-12
    )
    assert p.l_stance == pytest.approx(0.5 * math.cos(math.radians(14)))
    assert p.l_lift == pytest.approx(0.5 * math.cos(math.radians(37)))
    eg, ek = gait.reference_energies(p)
    assert eg + ek == pytest.approx(gait.target_energy(p))


def test_elastic_energy_is_half_k_theta_squared():
    rng = np.random.default_rng(0)
    s = rng.normal(scale=0.2, size=(5, 4))
    expected = [sum(0.5 * 150.0 * x * x for x in row) for row in s]
    np.testing.assert_allclose(energies.elastic(s), expected, rtol=1e-12)


def test_radial_tangential_velocity_geometry():
    foot = np.array([0.0, 0.0])
    # hip straight above the foot: radial = vertical, tangential = forward
    pr, pt = energies.radial_tangential(np.array([0.0, 0.5]), np.array([0.3, -0.1]), foot)
    assert (pr, pt) == pytest.approx((-0.1, 0.3))
    # leg at 30° forward: velocity along the leg is purely radial
    hip = 0.5 * np.array([math.sin(0.5), math.cos(0.5)])
    pr, pt = energies.radial_tangential(hip, 2.0 * hip, foot)
    assert pr == pytest.approx(1.0) and pt == pytest.approx(0.0, abs=1e-12)
    # speed is preserved
    v = np.array([0.4, 0.7])
    pr, pt = energies.radial_tangential(hip, v, foot)
    assert math.hypot(pr, pt) == pytest.approx(np.linalg.norm(v))


def test_energy_vector_entries_and_direction():
    s = np.array([0.1, -0.2, 0.05, 0.0])
    e = energies.energy_vector(0.47, 0.2, -0.5, s)
    assert e.shape == (4,)
    np.testing.assert_allclose(
        e, [11.25 * 9.807 * 0.47, 0.5 * 11.25 * 0.04, -0.5 * 11.25 * 0.25, 75.0 * (0.01 + 0.04 + 0.0025)]
    )
    assert energies.energy_vector(0.47, 0.2, 0.5, s)[2] > 0  # forward is positive


def test_ds_kick_velocity_eq_4_33_4_34():
    p = gait.GaitParams()
    phi = math.radians(20)
    e = np.array([50.0, 0.3, 1.2, 2.0])
    phi_dot, l_dot = gait.ds_kick_velocity(e, phi, p)
    e_r = gait.target_energy(p) - 50.0 - 1.2
    assert l_dot == pytest.approx(math.sqrt(2 * e_r / 11.25))
    # the leg extends at L̇*: check against a finite difference of L(φ)
    h = 1e-7
    dl = (kin.leg_length(phi + h * phi_dot) - kin.leg_length(phi)) / h
    assert dl == pytest.approx(l_dot, rel=1e-5)
    assert phi_dot < 0
    # no energy needed -> no kick
    phi_dot, l_dot = gait.ds_kick_velocity(np.array([60.0, 0, 0, 0]), phi, p)
    assert phi_dot == 0 and l_dot == 0
    # the diagnostic reading counts the springs' energy as provided; E_R stays out
    _, l_dot = gait.ds_kick_velocity(e, phi, p, with_springs=True)
    assert l_dot == pytest.approx(math.sqrt(2 * (e_r - 2.0) / 11.25))
    _, l_dot = gait.ds_kick_velocity(np.array([51.0, 0.0, 0.5, 3.0]), phi, p, with_springs=True)
    assert l_dot == 0  # 54.5 J > E* = 54.43 J: nothing to kick for


def test_ss_velocities_eq_4_35_4_36():
    p = gait.GaitParams()
    a, b = gait.ss_velocities(0.5, 0.2, 0.4, 0.25, p)
    assert (a, b) == pytest.approx((40 * 0.1, 40 * -0.05))


def test_swing_reference_meets_ds_requirement_at_settle():
    p = gait.GaitParams()
    start = 0.5 * p.theta_stride
    end = -0.5 * p.theta_stride
    length, phi, psi_w = gait.swing_reference(np.array([start, end]), p)
    # starts behind the support leg at stance length, ends θ_stride in front at L_stan
    assert psi_w[0] - start == pytest.approx(-p.theta_stride, abs=0.02)
    res_angle, res_len = gait.ds_requirement(psi_w[1], end, phi[1], p)
    assert abs(res_angle) < 1e-3 and abs(res_len) < 1e-3
    # mid-swing the leg is lifted close to L_lift
    length_mid, _, _ = gait.swing_reference(np.array(0.0), p)
    assert length_mid < p.l_stance - 0.8 * (p.l_stance - p.l_lift)
    np.testing.assert_allclose(kin.leg_length(phi), length, atol=1e-12)


def test_ss_requirement_residuals():
    p = gait.GaitParams()
    r_len, r_pitch = gait.ss_requirement(p.phi_stance, math.radians(-5), p)
    assert r_len == pytest.approx(0, abs=1e-12) and r_pitch == pytest.approx(0, abs=1e-12)
    r_len, r_pitch = gait.ss_requirement(math.radians(20), 0.0, p)
    assert r_len < 0 and r_pitch == pytest.approx(math.radians(5))
