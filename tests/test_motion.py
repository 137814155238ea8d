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


def test_bad_coefficients():
    with pytest.raises(ValueError, match=r"coeffs must have shape \(2, K\)"):
        JointPolynomials(np.zeros((3, 2)), 1.0)
    with pytest.raises(ValueError, match="duration = -1.0 must be a finite number > 0"):
        JointPolynomials(np.zeros((2, 2)), -1.0)
