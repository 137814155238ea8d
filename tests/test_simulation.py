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


def _forced(arm, t, q, dq):
    """A torque law of time and state (written for the reference and the simulation alike), N m."""
    drive = np.stack(np.broadcast_arrays(3.0 * np.sin(5.0 * t), -2.0 * np.cos(3.0 * t)), axis=-1)
    return arm.gravity(q) * 0.5 + drive - 0.4 * dq


def test_a_law_of_time_and_state_against_scipy_solve_ivp():
    """``torque(t, q, dq)`` at every stage of both steppers: the motion is SciPy's DOP853 under the same law, and
    every recorded sample holds the law and the forward dynamics."""
    from scipy.integrate import solve_ivp

    arm = TwoR()
    q0, dq0 = np.array([0.3, -0.7]), np.array([0.5, 1.0])

    def rhs(t, y):
        q, dq = y[:2], y[2:]
        return np.concatenate([dq, arm.forward_dynamics(q, dq, _forced(arm, t, q, dq))])

    t_eval = np.linspace(0.0, 1.5, 16)
    ref = solve_ivp(rhs, (0.0, 1.5), np.concatenate([q0, dq0]), method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t_eval)
    assert ref.success
    calls = []

    def law(t, q, dq):
        calls.append(t)
        return _forced(arm, t, q, dq)

    for method, dt, kwargs, tol in (("dopri5", 0.1, {"rtol": 1e-11, "atol": 1e-12}, 1e-8), ("rk4", 1e-3, {}, 1e-7)):
        calls.clear()
        traj = simulate(arm, q0, dq0, 1.5, torque=law, dt=dt, method=method, **kwargs)
        every = int(round(0.1 / dt))
        assert_allclose(traj.t[::every], t_eval, atol=1e-15)
        assert_allclose(traj.q[::every], ref.y[:2].T, atol=tol)
        assert_allclose(traj.dq[::every], ref.y[2:].T, atol=10 * tol)
        # each sample's torque is the law at that sample, and its acceleration the forward dynamics there
        assert_allclose(traj.tau, _forced(arm, traj.t, traj.q, traj.dq), rtol=1e-13, atol=1e-13)
        assert_allclose(traj.ddq, arm.forward_dynamics(traj.q, traj.dq, traj.tau), rtol=1e-12, atol=1e-12)
        count = len(traj.t) - 1
        if method == "rk4":  # four stages per step, and the law once more at each sample
            assert traj.steps == count and len(calls) == 1 + 5 * count
        else:  # six new stages per step tried (the seventh starts the next one), and on this smooth motion fewer
            # steps rejected than accepted; at least one step per sample
            tried = (len(calls) - 1) / 6
            assert count <= traj.steps <= tried and traj.steps > tried / 2
        assert min(calls) == 0.0 and max(calls) == pytest.approx(1.5, abs=1e-12)


def test_a_tighter_tolerance_takes_more_steps_and_lands_closer():
    arm = TwoR()
    q0 = [0.3, 0.2]
    ref = simulate(arm, q0, None, 1.0, dt=0.5, rtol=1e-13, atol=1e-14)
    loose = simulate(arm, q0, None, 1.0, dt=0.5, rtol=1e-5, atol=1e-7)
    tight = simulate(arm, q0, None, 1.0, dt=0.5, rtol=1e-9, atol=1e-11)
    assert 2 < loose.steps < tight.steps < ref.steps
    err_loose, err_tight = (np.abs(x.q[-1] - ref.q[-1]).max() for x in (loose, tight))
    assert err_tight < 1e-7 < err_loose < 1e-2


def test_constant_and_law_torques_over_a_batch_equal_each_member_simulated_alone():
    arm = TwoR()
    q0 = np.array([[0.3, 0.4], [1.0, -0.5], [-0.2, 0.9]])
    dq0 = np.array([0.1, -0.2])  # one velocity for every member
    constant = np.array([20.0, -5.0])
    for torque in (constant, lambda t, q, dq: constant * np.cos(t)):  # a law that returns one torque for all
        batch = simulate(arm, q0, dq0, 0.5, torque=torque, dt=0.05)
        assert batch.q.shape == (11, 3, 2) and batch.tau.shape == (11, 3, 2)
        for i in range(3):
            alone = simulate(arm, q0[i], dq0, 0.5, torque=torque, dt=0.05)
            assert_allclose(batch.q[:, i], alone.q, rtol=1e-9, atol=1e-9)
            assert_allclose(batch.tau[:, i], alone.tau, rtol=1e-14)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"method": "euler"}, ValueError, r"^unknown method 'euler'; allowed: 'dopri5', 'rk4'$"),
        ({"dt": 0.3}, ValueError, r"^duration 1.0 s is not a whole number of output steps dt = 0.3 s$"),
        ({"dt": 0.0}, ValueError, r"^dt = 0.0 must be a finite number > 0$"),
        ({"rtol": -1e-9}, ValueError, r"^rtol = -1e-09 must be a finite number > 0$"),
        ({"atol": float("nan")}, ValueError, r"^atol = nan must be a finite number > 0$"),
        ({"duration": "1"}, TypeError, r"^duration must be a number, got str$"),
        (
            {"dq0": [0.0, 0.0, 0.0]},
            Exception,
            r"^dq0 must have shape \(\.\.\., 2\) with last axis 2, got shape \(3,\)$",
        ),
        ({"q0": [0.0]}, Exception, r"^q0 must have shape \(\.\.\., 2\) with last axis 2, got shape \(1,\)$"),
        ({"q0": np.zeros((3, 2)), "dq0": np.zeros((2, 2))}, Exception, r"q0 \(3, 2\), dq0 \(2, 2\)"),
        ({"torque": [1.0, 2.0, 3.0]}, Exception, r"^torque must have shape \(\.\.\., 2\) with last axis 2"),
        ({"torque": lambda t, q, dq: [1.0]}, Exception, r"^torque\(t, q, dq\) must have shape \(\.\.\., 2\)"),
        ({"torque": lambda t, q, dq: [1e300, 0.0], "method": "rk4"}, FloatingPointError, r"RK4 integration diverged"),
    ],
)
def test_simulation_arguments_are_named_with_their_allowed_values(kwargs, error, message):
    call = {"q0": [0.3, 0.2], "duration": 1.0, "dt": 0.1, **kwargs}
    with pytest.raises(error, match=message):
        simulate(TwoR(), call.pop("q0"), call.pop("dq0", None), call.pop("duration"), **call)


def test_an_open_loop_torque_schedule_against_scipy_and_as_a_batch():
    """simulate_open_loop against SciPy's DOP853 on a torque of time (an asymmetric one, the arm's own gravity
    torque at a moving point plus a chirp), fifth order in its step, its error estimate falling with the step; a
    batch of two torques is each simulated alone; a torque of the wrong shape is refused by name."""
    from scipy.integrate import solve_ivp

    from twor_sym.integrate import simulate_open_loop

    arm = TwoR(l1=1.0, l2=0.8, m1=16.92, m2=12.0, lc1=0.48, lc2=0.4, I1=1.37887, I2=0.7, g=9.81)
    q0, dq0 = np.array([0.3, -0.7]), np.array([0.5, 0.2])

    def torque(t, scale=1.0):
        t = np.asarray(t)
        path = np.stack([0.3 + 0.4 * t, -0.7 + 0.2 * np.sin(3 * t)], axis=-1)
        return scale * arm.gravity(path) + np.stack([20 * np.sin(7 * t**2), -5 * np.cos(4 * t)], axis=-1)

    def rhs(t, y):
        return np.concatenate([y[2:], arm.forward_dynamics(y[:2], y[2:], torque(t))])

    ref = solve_ivp(
        rhs, (0, 1.0), np.concatenate([q0, dq0]), method="DOP853", rtol=1e-13, atol=1e-13, dense_output=True
    )
    errors, estimates = [], []
    for steps in (12, 25, 50):
        run, estimate = simulate_open_loop(arm, q0, dq0, 1.0, torque, steps=steps)
        assert run.t.shape == (steps + 1,) and run.q.shape == (steps + 1, 2)
        assert_allclose(run.tau, torque(run.t), rtol=0, atol=1e-12)
        assert_allclose(run.ddq, arm.forward_dynamics(run.q, run.dq, run.tau), rtol=1e-12, atol=1e-9)
        errors.append(np.abs(run.q - ref.sol(run.t)[:2].T).max())
        estimates.append(estimate)
    assert errors[-1] < 1e-9 and estimates[-1] < 1e-6
    assert errors[0] / errors[1] > 20 and errors[1] / errors[2] > 20  # 2^5 = 32: fifth order
    assert estimates[0] > estimates[1] > estimates[2]
    both = np.stack([q0, q0[::-1]]), np.stack([dq0, -dq0])
    batch, _ = simulate_open_loop(arm, *both, 1.0, lambda t: np.stack([torque(t), torque(t, 0.5)], axis=1), steps=100)
    for b, scale in enumerate((1.0, 0.5)):
        alone, _ = simulate_open_loop(arm, both[0][b], both[1][b], 1.0, lambda t, s=scale: torque(t, s), steps=100)
        assert_allclose(batch.q[:, b], alone.q, rtol=0, atol=1e-13)
    with pytest.raises(ValueError, match=r"torque\(t\) must return finite torques of shape \(601, 2\)"):
        simulate_open_loop(arm, q0, dq0, 1.0, lambda t: np.zeros((len(t), 3)), steps=100)
    with pytest.raises(ValueError, match=r"steps must be an integer in \[1, 100000\]"):
        simulate_open_loop(arm, q0, dq0, 1.0, torque, steps=0)
