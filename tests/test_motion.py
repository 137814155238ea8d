"""Joint polynomials: derivatives against finite differences, the paper's end points, quintic boundary values."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from twor_sym.motion import JointPolynomials, paper_trajectory, quintic_rest_to_rest

pytestmark = pytest.mark.usefixtures("runtime_path")  # every test on the compiled and the NumPy path


@pytest.mark.parametrize("study", ["section_5_1", "appendix"])
@pytest.mark.parametrize("posture", ["elbow_up", "elbow_down"])
def test_derivatives_match_central_differences(study, posture):
    traj = paper_trajectory(study, posture)
    t = np.linspace(0.05, 0.95, 19)
    h = 1e-5
    q, dq, ddq = traj.evaluate(t)
    qp, _, _ = traj.evaluate(t + h)
    qm, _, _ = traj.evaluate(t - h)
    assert_allclose(dq, (qp - qm) / (2 * h), rtol=1e-7, atol=1e-8)
    assert_allclose(ddq, (qp - 2 * q + qm) / h**2, rtol=1e-4, atol=1e-4)


def test_paper_section_5_1_written_out_by_hand():
    """theta1 = 10t^4 + 10t^3 + 10t^2 deg (elbow down): at t = 0.5 s, 4.375 deg, 20 deg/s, 75 deg/s^2 (hand-derived)."""
    q, dq, ddq = paper_trajectory("section_5_1", "elbow_down").evaluate(np.array([0.5]))
    assert_allclose(np.degrees(q[0, 0]), 10 * 0.5**4 + 10 * 0.5**3 + 10 * 0.5**2, rtol=1e-14)
    assert_allclose(np.degrees(dq[0, 0]), 40 * 0.5**3 + 30 * 0.5**2 + 20 * 0.5, rtol=1e-14)
    assert_allclose(np.degrees(ddq[0, 0]), 120 * 0.5**2 + 60 * 0.5 + 20, rtol=1e-14)


@pytest.mark.parametrize("study", ["section_5_1", "appendix"])
def test_paper_trajectories_reach_the_papers_end_angles(study):
    for posture, end in (("elbow_up", [90, -60]), ("elbow_down", [30, 60])):
        q, _, _ = paper_trajectory(study, posture).evaluate(np.array([0.0, 1.0]))
        assert_allclose(np.degrees(q), [[0, 0], end], atol=1e-12)


def test_quintic_is_rest_to_rest():
    traj = quintic_rest_to_rest([0.1, -0.2], [1.0, 0.5], 2.0)
    q, dq, ddq = traj.evaluate(np.array([0.0, 2.0]))
    assert_allclose(q, [[0.1, -0.2], [1.0, 0.5]], atol=1e-14)
    assert_allclose(dq, 0, atol=1e-13)
    assert_allclose(ddq, 0, atol=1e-12)


def test_quintic_of_any_arm_is_rest_to_rest_and_minimum_jerk():
    """Six joints (the PUMA 560's), checked against the closed form s^3 (10 - 15 s + 6 s^2) written out here."""
    q0, q1 = np.array([0.1, -0.2, 0.3, 0.0, 1.0, -1.5]), np.array([1.0, 0.5, -0.4, 2.0, 0.0, 0.25])
    traj = quintic_rest_to_rest(q0, q1, 0.8)
    assert traj.n == 6
    t = np.linspace(0.0, 0.8, 9)
    q, dq, ddq = traj.evaluate(t)
    s = (t / 0.8)[:, None]
    assert_allclose(q, q0 + (q1 - q0) * (10 * s**3 - 15 * s**4 + 6 * s**5), atol=1e-14)
    assert_allclose(dq, (q1 - q0) * (30 * s**2 - 60 * s**3 + 30 * s**4) / 0.8, atol=1e-12)
    assert_allclose(ddq, (q1 - q0) * (60 * s - 180 * s**2 + 120 * s**3) / 0.8**2, atol=1e-11)
    assert_allclose(dq[[0, -1]], 0, atol=1e-13)
    assert_allclose(ddq[[0, -1]], 0, atol=1e-11)
    one = quintic_rest_to_rest([0.0], [1.0], 1.0).evaluate(np.array([0.5]))[0]
    assert one.shape == (1, 1) and one[0, 0] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="two vectors of the same length"):
        quintic_rest_to_rest([0.0, 1.0], [1.0, 0.0, 2.0], 1.0)
    with pytest.raises(ValueError, match="two vectors of the same length"):
        quintic_rest_to_rest([[0.0, 1.0]], [[1.0, 0.0]], 1.0)


def test_bad_coefficients():
    with pytest.raises(ValueError, match=r"coeffs must have shape \(n, K\)"):
        JointPolynomials(np.zeros((0, 2)), 1.0)
    with pytest.raises(ValueError, match=r"coeffs must have shape \(n, K\)"):
        JointPolynomials(np.zeros(3), 1.0)
    assert JointPolynomials(np.zeros((3, 2)), 1.0).evaluate(np.array([0.0, 1.0]))[0].shape == (2, 3)
    with pytest.raises(ValueError, match="duration = -1.0 must be a finite number > 0"):
        JointPolynomials(np.zeros((2, 2)), -1.0)


def test_the_paper_study_refuses_a_trajectory_for_another_arm():
    from twor_sym import TwoR
    from twor_sym.paper.study import run_posture

    with pytest.raises(ValueError, match="moves 3 joints; the paper's arm has 2"):
        run_posture(TwoR(), "elbow_up", quintic_rest_to_rest([0, 0, 0], [1, 1, 1], 1.0), 1e-3)
