"""Physical identities as property tests over random states and parameters (hypothesis, derandomised)."""

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from twor_sym import TwoR, casadi_function

pytestmark = pytest.mark.usefixtures("runtime_path")  # every test on the compiled and the NumPy path

SETTINGS = settings(derandomize=True, max_examples=150, deadline=None)

finite = {"allow_nan": False, "allow_infinity": False}
angle = st.floats(-np.pi, np.pi, **finite)
rate = st.floats(-5.0, 5.0, **finite)
accel = st.floats(-30.0, 30.0, **finite)


@st.composite
def arms(draw):
    l1 = draw(st.floats(0.2, 2.0))
    l2 = draw(st.floats(0.2, 2.0))
    return TwoR(
        l1=l1,
        l2=l2,
        m1=draw(st.floats(0.5, 20.0)),
        m2=draw(st.floats(0.5, 20.0)),
        lc1=draw(st.floats(0.05, 1.0)) * l1,
        lc2=draw(st.floats(0.05, 1.0)) * l2,
        I1=draw(st.floats(0.0, 2.0)),
        I2=draw(st.floats(0.0, 2.0)),
        g=draw(st.floats(0.0, 12.0)),
    )


pairs = st.tuples(angle, angle).map(np.array)
rates = st.tuples(rate, rate).map(np.array)
accels = st.tuples(accel, accel).map(np.array)


@SETTINGS
@given(arm=arms(), frac=st.floats(0.001, 0.999), heading=angle)
def test_fk_of_ik_is_identity_for_both_elbows(arm, frac, heading):
    lo, hi = arm.reach
    r = lo + frac * (hi - lo)
    p = np.array([r * np.cos(heading), r * np.sin(heading)])
    for elbow in ("up", "down"):
        q = arm.ik(p, elbow)
        assert_allclose(arm.fk(q), p, rtol=0, atol=1e-11 * hi)
        assert (q[1] <= 0) if elbow == "up" else (q[1] >= 0)


@SETTINGS
@given(arm=arms(), theta1=angle, bend=st.floats(0.01, np.pi - 0.01))
def test_ik_of_fk_recovers_q_on_matching_branch(arm, theta1, bend):
    for elbow, theta2 in (("down", bend), ("up", -bend)):
        q = np.array([theta1, theta2])
        back = arm.ik(arm.fk(q), elbow)
        wrapped = np.angle(np.exp(1j * (back - q)))
        assert_allclose(wrapped, 0.0, atol=1e-8)


@SETTINGS
@given(arm=arms(), q=pairs)
def test_mass_matrix_symmetric_positive_definite(arm, q):
    m = arm.mass_matrix(q)
    assert_allclose(m, m.T, rtol=0, atol=0)
    assert np.linalg.eigvalsh(m).min() > 0


def _mdot(arm, q, dq):
    """dM/dt = (dM/dq) dq by CasADi's automatic differentiation of the generated M."""
    qs = ca.SX.sym("q", 2)
    m = casadi_function("mass_matrix")(qs, arm.params)
    mdot = ca.jtimes(ca.vec(m), qs, ca.DM(dq))
    return np.asarray(ca.Function("md", [qs], [mdot])(q)).reshape(2, 2, order="F")


@SETTINGS
@given(arm=arms(), q=pairs, dq=rates)
def test_mdot_minus_2c_is_skew_symmetric(arm, q, dq):
    n = _mdot(arm, q, dq) - 2 * arm.coriolis(q, dq)
    scale = max(np.abs(n).max(), 1.0)
    assert_allclose(n + n.T, 0.0, atol=1e-12 * scale)


@SETTINGS
@given(arm=arms(), q=pairs, dq=rates, ddq=accels)
def test_forward_of_inverse_dynamics_is_identity(arm, q, dq, ddq):
    tau = arm.inverse_dynamics(q, dq, ddq)
    assert_allclose(arm.forward_dynamics(q, dq, tau), ddq, rtol=1e-9, atol=1e-9)
    m, c, g = arm.mass_matrix(q), arm.coriolis(q, dq), arm.gravity(q)
    assert_allclose(tau, m @ ddq + c @ dq + g, rtol=1e-12, atol=1e-12 * max(np.abs(tau).max(), 1.0))


@SETTINGS
@given(arm=arms(), a=st.tuples(angle, angle, rate, rate, st.floats(0.5, 3.0)))
def test_power_balance_along_a_trajectory(arm, a):
    """d(K + V)/dt = tau . dq along q(t) = q0 + w t + 0.3 sin(k t), energy rate by CasADi's AD."""
    q0, w, k = np.array(a[:2]), np.array(a[2:4]), a[4]
    t = np.linspace(0.0, 2.0, 21)[:, None]
    q = q0 + w * t + 0.3 * np.sin(k * t)
    dq = w + 0.3 * k * np.cos(k * t)
    ddq = -0.3 * k**2 * np.sin(k * t) * np.ones(2)
    tau = arm.inverse_dynamics(q, dq, ddq)
    qs, dqs = ca.SX.sym("q", 2), ca.SX.sym("dq", 2)
    energy = casadi_function("kinetic_energy")(qs, dqs, arm.params) + casadi_function("potential_energy")(
        qs, arm.params
    )
    grad = ca.Function("grad", [qs, dqs], [ca.gradient(energy, ca.vertcat(qs, dqs))])
    for i in range(len(t)):
        gvec = np.asarray(grad(q[i], dq[i])).ravel()
        rate_ad = gvec[:2] @ dq[i] + gvec[2:] @ ddq[i]
        power = tau[i] @ dq[i]
        assert_allclose(rate_ad, power, rtol=1e-10, atol=1e-10 * max(abs(power), 1.0))
