"""The generated partial derivatives of the dynamics, against finite differences and against Pinocchio."""

import numpy as np
import pytest

from twor_sym import models, verify

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip package 'pin') is a test dependency")
pytestmark = pytest.mark.usefixtures("runtime_path")  # every test on the compiled and the NumPy path
SHIPPED = ("twor", "threer", "puma560", "stanford", "panda")


def _states(arm, count, seed):
    q, dq, ddq, tau = verify.random_states(arm, count, seed)
    return q, dq, ddq, tau


def _central(f, x, h):
    """Central differences of ``f`` at ``x`` (n,), one column per coordinate: shape (len(f(x)), n)."""
    cols = []
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h
        cols.append((f(x + e) - f(x - e)) / (2 * h))
    return np.stack(cols, axis=-1)


def _assert_near(ours, central):
    """Each derivative within 1e-6 of its central differences, relative to the largest entry (at least one)."""
    for a, b in zip(ours, central):
        assert np.abs(a - b).max() <= 1e-6 * max(np.abs(b).max(), 1.0)


@pytest.mark.parametrize("name", SHIPPED)
def test_the_partials_are_the_derivatives_of_the_generated_inverse_dynamics(name):
    """Central differences of ``inverse_dynamics`` (an independent evaluation: no derivative code involved)."""
    arm = models.by_name(name)
    q, dq, ddq, _ = _states(arm, 6, 3)
    for k in range(len(q)):
        d_q, d_dq, d_ddq = arm.inverse_dynamics_derivatives(q[k], dq[k], ddq[k])
        fd_q = _central(lambda x, k=k: arm.inverse_dynamics(x, dq[k], ddq[k]), q[k], 1e-6)
        fd_dq = _central(lambda x, k=k: arm.inverse_dynamics(q[k], x, ddq[k]), dq[k], 1e-6)
        _assert_near((d_q, d_dq), (fd_q, fd_dq))
        np.testing.assert_array_equal(d_ddq, arm.mass_matrix(q[k]))


@pytest.mark.parametrize("name", SHIPPED)
def test_the_forward_partials_are_the_derivatives_of_the_generated_forward_dynamics(name):
    """Central differences of ``forward_dynamics`` in q, dq and tau; the third block is the inverse of ``M``."""
    arm = models.by_name(name)
    q, dq, _, tau = _states(arm, 6, 7)
    for k in range(len(q)):
        ours = arm.forward_dynamics_derivatives(q[k], dq[k], tau[k])
        fd_q = _central(lambda x, k=k: arm.forward_dynamics(x, dq[k], tau[k]), q[k], 1e-6)
        fd_dq = _central(lambda x, k=k: arm.forward_dynamics(q[k], x, tau[k]), dq[k], 1e-6)
        fd_tau = _central(lambda x, k=k: arm.forward_dynamics(q[k], dq[k], x), tau[k], 1e-3)  # linear in tau
        _assert_near(ours, (fd_q, fd_dq, fd_tau))
        np.testing.assert_allclose(ours[2] @ arm.mass_matrix(q[k]), np.eye(arm.n), atol=1e-10)


def test_an_arm_derived_before_the_forward_partials_were_generated_composes_them(monkeypatch):
    """A generated directory without ``forward_dynamics_partials`` (derived by an earlier version) gets the same
    three matrices composed from the inverse dynamics' partials and NumPy's inverse of M."""
    arm = models.puma560()
    q, dq, _, tau = _states(arm, 5, 9)
    generated = arm.forward_dynamics_derivatives(q, dq[0], tau)  # dq broadcast over the batch
    older = tuple(f for f in arm.model.functions if f != "forward_dynamics_partials")
    monkeypatch.setattr(arm.model, "functions", older)
    composed = arm.forward_dynamics_derivatives(q, dq[0], tau)
    for a, b in zip(generated, composed):
        assert a.shape == b.shape == (5, 6, 6)
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())


@pytest.mark.parametrize("name", SHIPPED)
def test_they_agree_with_pinocchios_rnea_and_aba_derivatives(name):
    """``computeRNEADerivatives`` and ``computeABADerivatives`` on the exported URDF, to 1e-10 relative."""
    arm = models.by_name(name)
    model = verify.pinocchio_model(arm)
    data = model.createData()
    q, dq, ddq, tau = _states(arm, 20, 5)
    ours_id = arm.inverse_dynamics_derivatives(q, dq, ddq)
    ours_fd = arm.forward_dynamics_derivatives(q, dq, tau)
    for k in range(len(q)):
        theirs_id = [np.array(m) for m in pin.computeRNEADerivatives(model, data, q[k], dq[k], ddq[k])]
        theirs_id[2] = np.triu(theirs_id[2]) + np.triu(theirs_id[2], 1).T  # Pinocchio fills M's upper triangle
        theirs_fd = [np.array(m) for m in pin.computeABADerivatives(model, data, q[k], dq[k], tau[k])]
        theirs_fd[2] = np.triu(theirs_fd[2]) + np.triu(theirs_fd[2], 1).T
        for ours, theirs in ((ours_id, theirs_id), (ours_fd, theirs_fd)):
            for a, b in zip(ours, theirs):
                scale = max(np.abs(b).max(), 1e-300)
                assert np.abs(a[k] - b).max() <= 1e-10 * scale


def test_batches_broadcast_and_bad_input_is_refused():
    arm = models.puma560()
    q, dq, ddq, _ = _states(arm, 4, 1)
    d = arm.inverse_dynamics_partials(q, dq[0], ddq)  # dq broadcast over the batch
    assert d.shape == (4, 2, 6, 6)
    np.testing.assert_allclose(d[2], arm.inverse_dynamics_partials(q[2], dq[0], ddq[2]), rtol=1e-13, atol=1e-12)
    with pytest.raises(ValueError, match="last axis"):
        arm.inverse_dynamics_partials(q[:, :5], dq, ddq)
    with pytest.raises(ValueError, match="q contains NaN or inf at index"):
        arm.inverse_dynamics_partials(np.full(6, np.nan), dq[0], ddq[0])
    tau = arm.inverse_dynamics(q, dq, ddq)
    d = arm.forward_dynamics_partials(q[1], dq, tau)  # q broadcast over the batch
    assert d.shape == (4, 3, 6, 6)
    np.testing.assert_allclose(d[3], arm.forward_dynamics_partials(q[1], dq[3], tau[3]), rtol=1e-13, atol=1e-12)
    with pytest.raises(ValueError, match="last axis"):
        arm.forward_dynamics_partials(q, dq, tau[:, :4])
    with pytest.raises(ValueError, match="tau contains NaN or inf at index"):
        arm.forward_dynamics_partials(q[0], dq[0], np.full(6, np.inf))
