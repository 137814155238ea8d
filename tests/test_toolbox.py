"""The shipped PUMA 560 and Stanford arm against the Robotics Toolbox for Python's own models of them.

The Toolbox's ``Puma560`` and ``Stanford`` carry the same kinematic and dynamic tables (standard D-H); their
rotor inertia and friction, which the shipped descriptions do not model, are switched off for the comparison.
"""

import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from twor_sym import models

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import roboticstoolbox as rtb


def _toolbox(name):
    robot = {"puma560": rtb.models.DH.Puma560, "stanford": rtb.models.DH.Stanford}[name]()
    plain = robot.nofriction(coulomb=True, viscous=True)
    for link in plain.links:
        link.Jm = 0.0
    return plain


@pytest.mark.parametrize("name", ["puma560", "stanford"])
def test_matches_the_robotics_toolbox(name):
    """The dynamics, kinematics and the regressor (Y pi, Y_base pi_base) against the Toolbox's with Corke's
    parameters."""
    arm, robot = models.by_name(name), _toolbox(name)
    rng = np.random.default_rng(12)
    lo, hi = np.array(arm.joint_limits).T
    for _ in range(10):
        q = rng.uniform(lo, hi)
        dq, ddq = rng.uniform(-2, 2, (2, 6))
        tau = arm.inverse_dynamics(q, dq, ddq)
        assert_allclose(robot.rne(q, dq, ddq), tau, rtol=1e-10, atol=1e-10 * np.abs(tau).max())
        scale = 1e-10 * max(1.0, np.abs(tau).max())
        assert_allclose(arm.regressor(q, dq, ddq) @ arm.inertial_parameters(), tau, rtol=1e-10, atol=scale)
        assert_allclose(arm.base_regressor(q, dq, ddq) @ arm.base_parameters(), tau, rtol=1e-10, atol=scale)
        m = arm.mass_matrix(q)
        assert_allclose(robot.inertia(q), m, rtol=1e-10, atol=1e-12 * np.abs(m).max())
        assert_allclose(robot.gravload(q), arm.gravity(q), rtol=1e-10, atol=1e-10)
        assert_allclose(robot.fkine(q).A, arm.pose(q), atol=1e-12)
        assert_allclose(robot.jacob0(q), arm.jacobian(q), atol=1e-12)
