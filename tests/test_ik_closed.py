"""The generated closed-form inverse kinematics (``SerialArm.ik_all``): the PUMA 560's eight branches.

Every valid branch is checked by the arm's own forward kinematics (a separate generated function, the
Newton-Euler program's pose), the joint values that made a pose are one of the branches, and the compiled
kernel's answers are the NumPy module's to 1e-12; on both runtime paths.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from twor_sym import TwoR, models
from twor_sym.errors import InputShapeError, InvalidArgumentError, InvalidTypeError, NonFiniteInputError

pytestmark = pytest.mark.usefixtures("runtime_path")


@pytest.fixture
def puma(runtime_path):
    return models.puma560()


def _poses(puma, count, seed):
    rng = np.random.default_rng(seed)
    lo, hi = (np.clip(v, -np.pi, np.pi) for v in np.array(puma.joint_limits).T)
    q = rng.uniform(lo, hi, (count, 6))
    return q, puma.pose(q)


def _wrapped(a):
    return np.angle(np.exp(1j * np.asarray(a)))


def test_every_valid_branch_reaches_the_pose_and_the_generating_joints_are_one(puma):
    q, poses = _poses(puma, 2000, 28)
    solutions, valid = puma.ik_all(poses)
    assert solutions.shape == (2000, 8, 6) and valid.shape == (2000, 8) and valid.dtype == bool
    assert len(puma.ik_branches) == 8 and len(set(puma.ik_branches)) == 8
    reached = puma.pose(solutions)  # (2000, 8, 4, 4)
    error = np.abs(reached - poses[:, None]).max(axis=(-1, -2))
    assert error[valid].max() <= 1e-10
    nearest = np.abs(_wrapped(solutions - q[:, None])).max(axis=-1)  # (2000, 8)
    assert np.where(valid, nearest, np.inf).min(axis=1).max() <= 1e-9
    assert ((solutions > -np.pi) & (solutions <= np.pi)).all()
    # eight distinct postures at a generic pose (the wrist or the shoulder singular: fewer)
    distinct = [
        len({tuple(np.round(s, 6)) for s, v in zip(sols, ok) if v}) for sols, ok in zip(solutions[:200], valid[:200])
    ]
    assert np.mean(np.array(distinct) == 8) > 0.95


def test_the_compiled_kernel_is_the_numpy_module(puma):
    _, poses = _poses(puma, 300, 5)
    solutions, valid = puma.ik_all(poses)
    packed = np.concatenate([poses[:, :3, :3].reshape(-1, 9), poses[:, :3, 3]], axis=1)
    numpy_q = puma.model.numpy.ik_all(packed, puma.params)
    numpy_valid = puma.model.numpy.ik_validity(packed, puma.params) >= -1e-12
    assert_allclose(solutions, numpy_q, rtol=0, atol=1e-12)
    assert (valid == numpy_valid).all()


def test_any_batch_shape_and_one_pose(puma):
    _, poses = _poses(puma, 6, 9)
    one_q, one_valid = puma.ik_all(poses[0])
    assert one_q.shape == (8, 6) and one_valid.shape == (8,)
    grid_q, grid_valid = puma.ik_all(poses.reshape(2, 3, 4, 4))
    assert grid_q.shape == (2, 3, 8, 6) and grid_valid.shape == (2, 3, 8)
    assert_allclose(grid_q.reshape(6, 8, 6)[0], one_q, rtol=0, atol=1e-13)  # the vector loop against the scalar
    assert (grid_valid.reshape(6, 8)[0] == one_valid).all()


def test_a_pose_out_of_reach_has_no_solution(puma):
    pose = puma.pose(np.zeros(6))
    pose[:3, 3] = [1.5, 0.2, 0.67183]  # the wrist centre 1.5 m from the shoulder: the arm reaches 0.88 m
    _, valid = puma.ik_all(pose)
    assert not valid.any()
    inside = pose.copy()
    inside[:3, 3] = [0.5, 0.2, 0.67183]
    _, valid = puma.ik_all(inside)
    assert valid.sum() == 8


def test_bad_poses_and_arms_without_a_closed_form_are_refused_by_name(puma):
    pose = puma.pose(np.zeros(6))
    with pytest.raises(InputShapeError, match=r"pose must have shape \(\.\.\., 4, 4\)"):
        puma.ik_all(pose[:3])
    with pytest.raises(NonFiniteInputError):
        puma.ik_all(np.full((4, 4), np.nan))
    scaled = np.stack([pose, pose])
    scaled[1, :3, :3] *= 2.0
    with pytest.raises(InvalidArgumentError, match=r"pose\[1\] is not a rigid transform"):
        puma.ik_all(scaled)
    for arm in (TwoR(), models.stanford(), models.panda()):
        assert arm.ik_branches == ()
        with pytest.raises(InvalidTypeError, match="has no generated closed-form inverse kinematics"):
            arm.ik_all(np.eye(4))


def test_ik_numerical_starts_from_the_closed_form(puma):
    """On the PUMA 560 the random starts alone miss some poses within its limits (local minima); started from the
    closed form, every pose is solved, inside the joint limits, and the solution nearest to q0 is returned."""
    q, poses = _poses(puma, 60, 71)
    lo, hi = np.array(puma.joint_limits).T
    missed = 0
    for target, q_true in zip(poses, q):
        solved = puma.ik_numerical(target)
        assert np.abs(puma.pose(solved) - target).max() <= 1e-9
        assert ((solved >= lo - 1e-12) & (solved <= hi + 1e-12)).all()
        near = puma.ik_numerical(target, q0=q_true)
        assert np.abs(near - q_true).max() <= 1e-9  # the generating joints: the nearest solution to them
        try:
            puma.ik_numerical(target, closed_form=False, seeds=2)
        except Exception:  # noqa: BLE001 - ConvergenceError: the local minima the closed form avoids
            missed += 1
    assert missed > 0  # without the closed form, two starts do not solve them all
    with pytest.raises(InvalidArgumentError, match="closed_form = 1 must be True or False"):
        puma.ik_numerical(poses[0], closed_form=1)


def test_the_ik_command_prints_every_branch_with_its_fk_error(capsys):
    from twor_sym.cli import main

    joints = ["0.3", "0.5", "-0.4", "0.6", "0.7", "-0.2"]
    assert main(["ik", "puma560", "--joints", *joints]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("puma560: 8 of 8 branches reach the pose at")
    puma = models.puma560()
    for name, line in zip(puma.ik_branches, lines[1:]):
        assert line.strip().startswith(name) and float(line.rsplit("FK error ", 1)[1]) <= 1e-12
    assert any("q = [0.3, 0.5, -0.4, 0.6, 0.7, -0.2] rad" in line for line in lines[1:])  # the generating joints
    # a position and an orientation (roll, pitch, yaw in degrees) out of reach: every branch says so
    assert main(["ik", "puma560", "--position", "3", "0", "0", "--rpy", "0", "90", "0"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("puma560: 0 of 8 branches reach") and out.count("does not reach it") == 8
    # an arm without a generated closed form: ik_numerical's one solution, said to be one
    assert main(["ik", "stanford", "--joints", "0.1", "0.2", "0.5", "0.3", "0.4", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "stanford: no closed form is generated" in out and "FK error" in out
    for bad, message in (
        ([], "give the pose by --position X Y Z [--rpy ROLL PITCH YAW], or by --joints"),
        (["--joints", "0.1", "0.2"], "--joints takes 6 values for puma560, got 2"),
        (["--joints", *joints, "--rpy", "0", "0", "0"], "--rpy goes with --position"),
        (["--position", "nan", "0", "0"], "must be finite"),
        (["twor", "--position", "1", "1", "0"], "twor is planar"),
    ):
        args = bad if bad[:1] == ["twor"] else ["puma560", *bad]
        assert main(["ik", *args]) == 2, bad
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err, (bad, err)
