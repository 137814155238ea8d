"""The shipped PUMA 560 and Stanford arm against the Robotics Toolbox for Python's own models of them.

The Toolbox's ``Puma560`` and ``Stanford`` carry the same kinematic and dynamic tables (standard D-H); their
rotor inertia and friction, which the shipped descriptions do not model, are switched off for the comparison.
"""

import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from twor_sym import models

pytestmark = pytest.mark.usefixtures("runtime_path")  # every test on the compiled and the NumPy path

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


def test_the_puma_in_modified_dh_gives_corkes_torques(tmp_path):
    """Corke's PUMA 560 written in modified D-H (frame i on joint i: M_i = S_{i-1} Rz(theta_i) Tz(d_i), so a row
    takes (a, alpha) of the standard row before it; each link's centre of mass and inertia moved from S_i into
    M_i = S_i (Tx(a_i) Rx(alpha_i))^-1): its regressor times its parameters gives the Toolbox's torques, and it
    has the 52 base parameters of 78 (36 of 60) of the standard table."""
    import sympy as sp

    from derive import newton_euler as ne
    from derive import regressor as reg
    from derive.description import load_description
    from derive.program import prune

    robot = _toolbox("puma560")
    lines = ['name = "puma_mdh"', 'convention = "modified"', 'inertia_check = "psd"', "gravity = [0.0, 0.0, -9.81]"]
    previous = (0.0, 0.0)
    for link in robot.links:
        ca, sa = np.cos(link.alpha), np.sin(link.alpha)
        rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
        com = rx @ np.asarray(link.r) + [link.a, 0.0, 0.0]
        inertia = rx @ np.asarray(link.I) @ rx.T
        com, inertia = (np.where(np.abs(v) < 1e-15, 0.0, v) for v in (com, inertia))  # cos(90 deg) in floats
        lines += [
            "[[joint]]",
            f"a = {previous[0]!r}",
            f"alpha = {previous[1]!r}",
            f"d = {link.d!r}",
            f"mass = {float(link.m)!r}",
            f"com = [{', '.join(repr(float(c)) for c in com)}]",
            "inertia = { "
            + ", ".join(
                f"{k} = {float(inertia[i, j])!r}" for k, (i, j) in zip(("xx", "yy", "zz"), ((0, 0), (1, 1), (2, 2)))
            )
            + " }",
        ]
        previous = (float(link.a), float(link.alpha))
    path = tmp_path / "puma_mdh.toml"
    path.write_text("\n".join(lines) + "\n")
    arm = load_description(path)
    ne.clear_caches()
    reg.clear_caches()
    y = reg.regressor(arm)
    pi = np.array([float(e) for e in reg.standard_parameters(arm)])
    outputs = list(y)
    steps = prune(ne.recursion(arm).program.assignments, outputs)
    rng = np.random.default_rng(23)
    for _ in range(4):
        q, dq, ddq = rng.uniform(-1.5, 1.5, (3, 6))
        values = {s: float(v) for s, v in zip((*arm.q, *arm.dq, *arm.ddq), (*q, *dq, *ddq))}
        for lhs, rhs in steps:
            values[lhs] = float(sp.sympify(rhs).xreplace(values))
        ours = np.array([float(sp.sympify(e).xreplace(values)) for e in outputs]).reshape(6, 78) @ pi
        tau = robot.rne(q, dq, ddq)
        assert_allclose(ours, tau, rtol=1e-10, atol=1e-10 * np.abs(tau).max())
    base = reg.base_parameters(arm)
    assert len(base.columns) == 52 and sum(1 for c in base.columns if c % 13 < 10) == 36
