"""Inverse kinematics at the paper's points, and the paper's equation (21) quadrant error."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from twor_sym import TwoR, UnreachableTargetError

pytestmark = pytest.mark.usefixtures("runtime_path")  # every test on the compiled and the NumPy path


@pytest.mark.parametrize("elbow", ["up", "down"])
def test_home_position_on_the_reach_boundary_solves_exactly(paper_arm, elbow):
    q = paper_arm.ik([2.0, 0.0], elbow)
    assert np.isfinite(q).all()
    assert_allclose(q, [0.0, 0.0], atol=0)
    assert_allclose(paper_arm.fk(q), [2.0, 0.0], atol=0)


def test_target_of_section_5_1_both_elbows(paper_arm):
    target = [0.86, 1.5]
    up, down = paper_arm.ik(target, "up"), paper_arm.ik(target, "down")
    assert_allclose(paper_arm.fk(up), target, atol=1e-14)
    assert_allclose(paper_arm.fk(down), target, atol=1e-14)
    assert up[1] < 0 < down[1]
    # The paper's end points (Table 2, t = 1 s) are close: (90, -60) deg up, (30, 60) deg down;
    # they reach (0.866, 1.5), not exactly (0.86, 1.5), hence the 0.35 deg difference.
    assert_allclose(np.degrees(up), [90.0, -60.0], atol=0.4)
    assert_allclose(np.degrees(down), [30.0, 60.0], atol=0.4)


def test_paper_equation_21_loses_the_quadrant(paper_arm):
    """The paper's atan form of theta1 (elbow up) at its own target is off by 180 deg; atan2 is not."""
    px, py = 0.86, 1.5
    c2 = (px**2 + py**2 - 2.0) / 2.0
    s2 = np.sqrt(1 - c2**2)
    theta1_paper = np.arctan((px * s2 + py * (1 + c2)) / (px * (1 + c2) - py * s2))
    ours = paper_arm.ik([px, py], "up")[0]
    assert abs(np.degrees(ours - theta1_paper) - 180.0) < 1e-9


def test_inner_boundary_and_origin():
    arm = TwoR(l1=1.0, l2=0.4)
    q = arm.ik([0.6, 0.0], "down")  # r = l1 - l2: fully folded
    assert_allclose(arm.fk(q), [0.6, 0.0], atol=1e-12)
    assert_allclose(abs(q[1]), np.pi, atol=1e-12)
    equal = TwoR(l1=0.7, l2=0.7)
    assert_allclose(equal.fk(equal.ik([0.0, 0.0], "up")), [0.0, 0.0], atol=1e-12)


def test_batch_and_masked_ik(paper_arm):
    targets = np.array([[0.86, 1.5], [3.0, 0.0], [1.0, 1.0]])
    with pytest.raises(UnreachableTargetError, match=r"1 of 3 targets .* index \(1,\).* distance 3 m"):
        paper_arm.ik(targets)
    q, ok = paper_arm.ik_with_mask(targets, "down")
    assert ok.tolist() == [True, False, True]
    assert np.isnan(q[1]).all() and np.isfinite(q[[0, 2]]).all()
    assert_allclose(paper_arm.fk(q[ok]), targets[ok], atol=1e-14)


def test_angles_stay_in_the_half_open_range_at_a_negative_zero(paper_arm):
    """(-2, -0.0) is on the outer boundary behind the base: theta1 is pi, never -pi, on every path."""
    for elbow in ("up", "down"):
        for p in ([-2.0, -0.0], [[-2.0, -0.0]] * 3, np.array([-2.0, -0.0], ">f8")):
            q = np.asarray(paper_arm.ik(p, elbow)).reshape(-1, 2)
            assert np.all(q[:, 0] == np.pi), (elbow, p, q)
            assert np.all((q > -np.pi) & (q <= np.pi))
    assert paper_arm.model.numpy.ik_elbow_up(np.array([-2.0, -0.0]), paper_arm.params)[0] == np.pi


@pytest.mark.parametrize("relative", [1e-9, 1e-6])
@pytest.mark.parametrize("boundary", ["outer", "inner"])
def test_ik_just_inside_and_just_outside_each_fold(boundary, relative):
    """Where the two elbows fold into one (the outer and the inner reach circle), at a relative distance ``relative``.

    Just inside, both elbows reach the target (single call and batch alike), mirror each other (q2 up = -q2 down,
    elbow up with q2 <= 0) and tend to the folded posture; just outside, every elbow and every form of the call
    raises and the mask says unreachable.
    """
    arm = TwoR(l1=1.0, l2=0.6)
    radius = 1.6 if boundary == "outer" else 0.4
    inward = -1.0 if boundary == "outer" else 1.0
    heading = np.linspace(-np.pi, np.pi, 7, endpoint=False) + 0.1
    inside = radius * (1 + inward * relative) * np.stack([np.cos(heading), np.sin(heading)], axis=-1)
    up, down = arm.ik(inside, "up"), arm.ik(inside, "down")
    for elbow, q in (("up", up), ("down", down)):
        assert_allclose(arm.fk(q), inside, atol=1e-12 * radius)
        singles = np.array([arm.ik(p, elbow) for p in inside])
        assert_allclose(arm.fk(singles), inside, atol=1e-12 * radius)
        # near the fold q2 = acos(c2) magnifies an ulp of c2 by 1 / sin(q2) ~ 1 / sqrt(gap): single calls and
        # the vectorised batch may round c2 apart, so they agree to that conditioning, not to the ulp
        assert_allclose(singles, q, rtol=0, atol=1e-14 / np.sqrt(relative))
    assert_allclose(up[:, 1], -down[:, 1], atol=1e-15)
    assert (up[:, 1] <= 0).all()
    folded = 0.0 if boundary == "outer" else np.pi
    assert np.abs(np.abs(down[:, 1]) - folded).max() <= 10 * np.sqrt(relative)  # q2 moves as sqrt of the gap
    outside = inside * (1 - inward * 2 * relative) / (1 + inward * relative)
    for elbow in ("up", "down"):
        with pytest.raises(UnreachableTargetError, match="7 of 7 targets"):
            arm.ik(outside, elbow)
        with pytest.raises(UnreachableTargetError):
            arm.ik(outside[3], elbow)
        _, ok = arm.ik_with_mask(outside, elbow)
        assert not ok.any()
