"""The regressor and the base parameters, against the inverse dynamics, Pinocchio and the numeric rank."""

import warnings

import numpy as np
import pytest
from conftest import numpy_only
from numpy.testing import assert_allclose

from derive.regressor import base_parameters
from twor_sym import models, verify

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip package 'pin') is a test dependency")

ALL = ("twor", "threer", "puma560", "stanford", "panda")
# Base parameters of the thirteen per link (ten inertial, rotor inertia, viscous and Coulomb friction): the 2-R in
# its vertical plane 11 of 26, the PUMA 560 52 of 78 (the figures); the Stanford arm 49 of 78, the Panda
# 62 of 91. Without the drives (INERTIAL_COUNTS): 6 of 20, 36 of 60 (the issue's), 33 of 60, and for the Panda 43
# of 70 as the literature reports it.
BASE_COUNTS = {"twor": 11, "threer": 17, "puma560": 52, "stanford": 49, "panda": 62}
INERTIAL_COUNTS = {"twor": 6, "threer": 9, "puma560": 36, "stanford": 33, "panda": 43}
INERTIAL = [13 * i + k for i in range(7) for k in range(10)]


def _arm(name, path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        arm = models.by_name(name)
    return arm if path == "compiled" else numpy_only(arm)


@pytest.fixture(params=[(n, p) for n in ALL for p in ("compiled", "numpy")], ids=lambda p: "-".join(p))
def arm(request):
    return _arm(*request.param)


def test_regressor_times_parameters_is_the_inverse_dynamics(arm):
    q, dq, ddq, _ = verify.random_states(arm, 50, seed=3)
    tau = arm.inverse_dynamics(q, dq, ddq)
    y = arm.regressor(q, dq, ddq)
    assert y.shape == (50, arm.n, 13 * arm.n)
    assert_allclose(np.einsum("...ij,j->...i", y, arm.inertial_parameters()), tau, rtol=1e-10, atol=1e-10)
    yb = arm.base_regressor(q, dq, ddq)
    assert yb.shape == (50, arm.n, BASE_COUNTS[arm.name])
    assert_allclose(yb @ arm.base_parameters(), tau, rtol=1e-10, atol=1e-10)
    # Y = Y_base K: the grouping is exact, not only on this arm's parameters
    assert_allclose(yb @ arm.base_grouping(), y, rtol=1e-10, atol=1e-10)


def _pin_from_ours(rotation, offset):
    """The 10 x 10 map from our link parameters (about the D-H frame B) to Pinocchio's (about the joint frame
    A, ``x_A = R x_B + p``), by the parallel-axis and rotation rules written out here."""

    def skew(v):
        return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])

    out = np.zeros((10, 10))
    for k in range(10):
        e = np.zeros(10)
        e[k] = 1.0
        jb = np.array([[e[0], e[1], e[2]], [e[1], e[3], e[4]], [e[2], e[4], e[5]]])
        hb, m = e[6:9], e[9]
        rh = rotation @ hb
        sp_, sh = skew(offset), skew(rh)
        ja = rotation @ jb @ rotation.T - sp_ @ sh - sh @ sp_ - m * sp_ @ sp_
        ha = rh + m * offset
        out[:, k] = [m, *ha, ja[0, 0], ja[0, 1], ja[1, 1], ja[0, 2], ja[1, 2], ja[2, 2]]
    return out


@pytest.mark.parametrize("name", ALL)
def test_regressor_matches_pinocchios_after_the_change_of_frame(name):
    """Y = Y_pin T: Pinocchio's computeJointTorqueRegressor on the exported URDF, its parameters about each
    joint frame mapped from ours about each D-H frame; and Y_pin pi_pin = tau (Pinocchio's rnea), 1e-10."""
    arm = _arm(name, "compiled")
    model = verify.pinocchio_model(arm)
    data = model.createData()
    assert model.nv == arm.n and model.njoints == arm.n + 1
    q, dq, ddq, _ = verify.random_states(arm, 10, seed=8)
    maps = None
    for k in range(len(q)):
        pin.forwardKinematics(model, data, q[k])
        poses = arm.link_poses(q[k])
        blocks = []
        for i in range(arm.n):
            placement = data.oMi[i + 1].homogeneous
            x = np.linalg.solve(placement, poses[i])  # D-H frame i in joint frame i: fixed
            blocks.append(x)
        if maps is None:
            maps = blocks
        for a, b in zip(blocks, maps):
            assert_allclose(a, b, atol=1e-12)
        t = np.zeros((10 * arm.n, 10 * arm.n))
        for i, x in enumerate(blocks):
            t[10 * i : 10 * i + 10, 10 * i : 10 * i + 10] = _pin_from_ours(x[:3, :3], x[:3, 3])
        y_pin = pin.computeJointTorqueRegressor(model, data, q[k], dq[k], ddq[k])
        full = arm.regressor(q[k], dq[k], ddq[k])
        ours = full[:, INERTIAL[: 10 * arm.n]]
        scale = max(1.0, np.abs(ours).max())
        # the drive columns: Ia ddq, Fv dq, Fc sign(dq) on the joint's own row
        for i in range(arm.n):
            drive = full[:, 13 * i + 10 : 13 * i + 13]
            expected = np.zeros((arm.n, 3))
            expected[i] = (ddq[k][i], dq[k][i], np.sign(dq[k][i]))
            assert_allclose(drive, expected, atol=0)
        assert np.abs(y_pin @ t - ours).max() <= 1e-10 * scale
        pi_pin = np.concatenate([model.inertias[i + 1].toDynamicParameters() for i in range(arm.n)])
        tau_pin = pin.rnea(model, data, q[k], dq[k], ddq[k])
        assert_allclose(y_pin @ pi_pin, tau_pin, rtol=1e-10, atol=1e-10)
        assert_allclose(t @ arm.inertial_parameters()[INERTIAL[: 10 * arm.n]], pi_pin, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("name", ALL)
def test_base_parameter_count_is_the_numeric_rank(name):
    """The closed-form grouping's count against the rank of Y stacked over random states (SVD)."""
    arm = _arm(name, "compiled")
    q, dq, ddq, _ = verify.random_states(arm, 40, seed=21)
    stacked = arm.regressor(q, dq, ddq).reshape(-1, 13 * arm.n)

    def rank(m):
        sv = np.linalg.svd(m, compute_uv=False)
        return int((sv > sv[0] * 1e-10).sum())

    assert rank(stacked) == len(arm.base_parameter_names) == BASE_COUNTS[name]
    assert rank(stacked[:, INERTIAL[: 10 * arm.n]]) == INERTIAL_COUNTS[name]
    sv = np.linalg.svd(stacked, compute_uv=False)
    base = arm.base_regressor(q, dq, ddq).reshape(-1, BASE_COUNTS[name])
    assert np.linalg.matrix_rank(base, tol=sv[0] * 1e-10) == BASE_COUNTS[name]  # the base columns are independent


def test_the_2r_groups_as_khalils_rules_say():
    """The 2-R in standard D-H (frame i at the distal end of link i, first moments about it); joint 1's rotor
    inertia acts exactly as ZZ1 does."""
    import sympy as sp

    from derive.model import planar_2r
    from derive.regressor import PARAMETERS

    base = base_parameters(planar_2r())
    l1, l2 = sp.symbols("l1 l2", positive=True)
    pi = sp.Matrix([sp.Symbol(f"{k}{i}") for i in (1, 2) for k in PARAMETERS])
    grouped = dict(zip(base.names, base.grouping * pi))
    zz1, m1, m2, mx1, mx2, zz2, ia1 = (sp.Symbol(s) for s in ("ZZ1", "M1", "M2", "MX1", "MX2", "ZZ2", "Ia1"))
    assert set(grouped) == {"ZZ1R", "MX1R", "MY1", "Fv1", "Fc1", "ZZ2R", "MX2R", "MY2", "Ia2", "Fv2", "Fc2"}
    assert sp.expand(grouped["ZZ1R"] - (zz1 - l1**2 * (m1 + m2) + ia1)) == 0
    assert sp.expand(grouped["MX1R"] - (mx1 + l1 * (m1 + m2))) == 0
    assert sp.expand(grouped["ZZ2R"] - (zz2 - l2**2 * m2)) == 0
    assert sp.expand(grouped["MX2R"] - (mx2 + l2 * m2)) == 0


@pytest.mark.parametrize("name", ("twor", "puma560", "panda"))
def test_inverse_dynamics_with_the_base_parameters_as_inputs_is_pinocchios(name):
    """``derive.regressor.base_inverse_dynamics`` (the base parameters as symbols) evaluated at this arm's base
    parameters, with drives added in both, against Pinocchio's ``rnea`` on the exported URDF plus the drive
    torques written out here."""
    import sympy as sp

    from derive import regressor as reg
    from derive.newton_euler import recursion
    from derive.program import prune
    from derive.shipped import shipped_models

    model_arm = next(a for a in shipped_models() if a.name == name)
    reg.clear_caches()
    symbols, torques = reg.base_inverse_dynamics(model_arm)
    steps = prune(recursion(model_arm).program.assignments, torques)
    arm = _arm(name, "compiled")
    rng = np.random.default_rng(5)
    pi = arm.inertial_parameters()
    drives = rng.uniform(0.1, 1.0, (arm.n, 3))  # Ia, Fv, Fc of each joint
    for i in range(arm.n):
        pi[13 * i + 10 : 13 * i + 13] = drives[i]
    base = arm.base_grouping() @ pi
    pinocchio_model = verify.pinocchio_model(arm)
    data = pinocchio_model.createData()
    q, dq, ddq, _ = verify.random_states(arm, 3, seed=8)
    for k in range(3):
        values = dict(zip(symbols, base))
        values.update(zip((*model_arm.q, *model_arm.dq, *model_arm.ddq), (*q[k], *dq[k], *ddq[k])))
        values.update(zip(model_arm.params, arm.params))
        for lhs, rhs in steps:
            values[lhs] = float(sp.sympify(rhs).xreplace(values))
        ours = np.array([float(sp.sympify(t).xreplace(values)) for t in torques])
        expected = pin.rnea(pinocchio_model, data, q[k], dq[k], ddq[k]) + (
            drives[:, 0] * ddq[k] + drives[:, 1] * dq[k] + drives[:, 2] * np.sign(dq[k])
        )
        assert_allclose(ours, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
