"""The generated dynamics against independent references: a Newton-Euler recursion and Pinocchio."""

import numpy as np
import pytest
from conftest import random_parameters
from numpy.testing import assert_allclose
from reference import newton_euler_planar, paper_torques, pinocchio_planar_model

from twor_sym import TwoR

pytestmark = pytest.mark.usefixtures("runtime_path")  # every test on the compiled and the NumPy path

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip package 'pin') is a test dependency")


def _random_state(rng, n=2):
    return rng.uniform(-np.pi, np.pi, n), rng.uniform(-4, 4, n), rng.uniform(-20, 20, n)


def test_inverse_dynamics_matches_newton_euler_recursion(rng):
    for _ in range(200):
        p = random_parameters(rng)
        arm = TwoR(**p)
        q, dq, ddq = _random_state(rng)
        ne = newton_euler_planar(
            [p["l1"], p["l2"]], [p["m1"], p["m2"]], [p["lc1"], p["lc2"]], [p["I1"], p["I2"]], p["g"], q, dq, ddq
        )
        tau = arm.inverse_dynamics(q, dq, ddq)
        assert_allclose(tau, ne, rtol=1e-12, atol=1e-12 * np.abs(ne).max())


def test_paper_arm_matches_paper_equations_28_29(paper_arm, rng):
    q, dq, ddq = rng.uniform(-3, 3, (3, 500, 2))
    tau = paper_arm.inverse_dynamics(q, dq, ddq)
    ref = np.stack([paper_torques(1.0, 1.0, 16.92, 16.92, 9.81, a, b, c) for a, b, c in zip(q, dq, ddq)])
    assert_allclose(tau, ref, rtol=1e-12, atol=1e-10)


def _random_arm_and_pinocchio(rng):
    """A random 2-R, and the same arm built directly as a Pinocchio model (no URDF), with its data."""
    p = random_parameters(rng)
    model = pinocchio_planar_model(
        [p["l1"], p["l2"]], [p["m1"], p["m2"]], [p["lc1"], p["lc2"]], [p["I1"], p["I2"]], p["g"]
    )
    return TwoR(**p), model, model.createData()


def test_pinocchio_rnea_crba_aba_agree_with_random_parameters(rng):
    for _ in range(100):
        arm, model, data = _random_arm_and_pinocchio(rng)
        q, dq, ddq = _random_state(rng)
        tau_pin = pin.rnea(model, data, q, dq, ddq).copy()
        scale = np.abs(tau_pin).max()
        assert_allclose(arm.inverse_dynamics(q, dq, ddq), tau_pin, rtol=1e-10, atol=1e-10 * scale)
        m_pin = pin.crba(model, data, q).copy()
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T  # crba fills the upper triangle
        assert_allclose(arm.mass_matrix(q), m_pin, rtol=1e-10, atol=1e-10 * np.abs(m_pin).max())
        tau = rng.uniform(-50, 50, 2)
        ddq_pin = pin.aba(model, data, q, dq, tau).copy()
        assert_allclose(arm.forward_dynamics(q, dq, tau), ddq_pin, rtol=1e-10, atol=1e-10 * np.abs(ddq_pin).max())
        nle = pin.nonLinearEffects(model, data, q, dq).copy()
        ours = arm.coriolis(q, dq) @ dq + arm.gravity(q)
        assert_allclose(ours, nle, rtol=1e-10, atol=1e-10 * np.abs(nle).max())


def test_pinocchio_kinematics_agree(rng):
    for _ in range(50):
        arm, model, data = _random_arm_and_pinocchio(rng)
        q = rng.uniform(-np.pi, np.pi, 2)
        pin.forwardKinematics(model, data, q)
        # the end effector is l2 along joint 2's x axis
        ee = data.oMi[2].act(np.array([arm.l2, 0.0, 0.0]))
        assert_allclose(arm.fk(q), ee[:2], rtol=1e-12, atol=1e-12)
        pin.computeJointJacobians(model, data, q)
        frame = model.addFrame(
            pin.Frame("ee", 2, 0, pin.SE3(np.eye(3), np.array([arm.l2, 0, 0])), pin.FrameType.OP_FRAME)
        )
        data = model.createData()
        jac = pin.computeFrameJacobian(model, data, q, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        assert_allclose(arm.jacobian(q), jac[:2, :], rtol=1e-12, atol=1e-12)
        rot = data.oMf[frame].rotation
        phi = arm.end_effector_angle(q)
        assert_allclose([np.cos(phi), np.sin(phi)], [rot[0, 0], rot[1, 0]], atol=1e-12)
