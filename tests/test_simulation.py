"""Simulation: energy is conserved with no torque, and the integrators agree."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from twor_sym import TwoR, simulate

pytestmark = pytest.mark.usefixtures("runtime_path")  # every test on the compiled and the NumPy path


def test_free_fall_from_rest_conserves_energy_for_10_s(paper_arm):
    traj = simulate(paper_arm, [0.0, 0.0], [0.0, 0.0], 10.0, dt=0.01)
    v = paper_arm.potential_energy(traj.q)
    energy = paper_arm.kinetic_energy(traj.q, traj.dq) + v
    drift = np.abs(energy - energy[0]).max()
    assert drift < 1e-8 * np.abs(v).max()
    assert np.abs(v).max() > 100.0  # it really moved: the arm falls about 2 m


def test_rk4_converges_to_dopri5_with_fourth_order():
    """Halving the RK4 step divides its error by about 2^4 (observed order between 3.5 and 4.7)."""
    arm = TwoR(lc1=0.5, lc2=0.5, I1=0.1, I2=0.1)
    q0, dq0 = [-1.2, 0.5], [0.5, -0.5]
    ref = simulate(arm, q0, dq0, 2.0, dt=0.01, rtol=1e-13, atol=1e-14)
    errs = []
    for dt in (0.01, 0.005):
        rk = simulate(arm, q0, dq0, 2.0, dt=dt, method="rk4")
        errs.append(np.abs(rk.q[-1] - ref.q[-1]).max())
    assert 3.5 < np.log2(errs[0] / errs[1]) < 4.7


def test_torque_law_and_batch():
    arm = TwoR()
    # holding torque = gravity: the arm stays where it is
    hold = lambda t, q, dq: arm.gravity(q)  # noqa: E731
    traj = simulate(arm, [[0.3, 0.4], [1.0, -0.5]], [0.0, 0.0], 1.0, torque=hold, dt=0.1)
    assert traj.q.shape == (11, 2, 2)
    assert_allclose(traj.q[-1], traj.q[0], atol=1e-9)
    assert_allclose(traj.tau[0], arm.gravity(traj.q[0]), rtol=1e-14)


def test_integrators_agree_with_scipy_solve_ivp():
    """Both hand-written steppers against SciPy's DOP853 at tight tolerance, on the 2-R and the PUMA 560."""
    from scipy.integrate import solve_ivp

    from twor_sym import models

    for arm, q0 in ((TwoR(), np.array([0.3, 0.2])), (models.puma560(), np.array([0.1, 0.4, -0.2, 0.3, 0.5, 0.0]))):
        n = arm.n

        def rhs(t, y, arm=arm, n=n):
            return np.concatenate([y[n:], arm.forward_dynamics(y[:n], y[n:], np.zeros(n))])

        ref = solve_ivp(
            rhs,
            (0.0, 1.0),
            np.concatenate([q0, np.zeros(n)]),
            method="DOP853",
            rtol=1e-12,
            atol=1e-12,
            t_eval=np.linspace(0.0, 1.0, 11),
        )
        assert ref.success
        dopri = simulate(arm, q0, None, 1.0, dt=0.1, rtol=1e-11, atol=1e-12)
        assert_allclose(dopri.q, ref.y[:n].T, atol=1e-8)
        rk4 = simulate(arm, q0, None, 1.0, dt=0.001, method="rk4")
        assert_allclose(rk4.q[::100], ref.y[:n].T, atol=1e-6)
