"""URDF import (derive/urdf.py, twor-sym derive robot.urdf): every arm against Pinocchio on the same file.

Pinocchio's ``buildModelFromUrdf`` reads the file with its own parser (urdfdom) and computes with its own
algorithms; twor-sym derives the chain symbolically and runs the generated code. They must agree on ``rnea``,
``crba``, ``aba``, ``computeGeneralizedGravity``, the tool frame's pose and its Jacobian, to 1e-10 relative at
100 random states within the joint limits: for the serial arms that ``example-robot-data`` ships and for random
URDFs (random origins and axes, fixed joints with masses inside the chain, a fixed branch, continuous and
prismatic joints).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from urdf_samples import ROBOTS, pinocchio_model, random_urdf, robots_directory

import twor_sym
from twor_sym.cli import main

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip package 'pin') is a test dependency")
sp = pytest.importorskip("sympy", reason="the derive extra (SymPy) is needed to derive a URDF")

from derive.urdf import UrdfError, load_urdf, parse_urdf  # noqa: E402


def _robots() -> Path:
    found = robots_directory()
    if found is None:
        pytest.skip("example-robot-data is a test dependency: pip install example-robot-data")
    return found


def _derive(urdf: Path, out: Path, tip: str | None = None, locks: dict | None = None, *extra: str) -> None:
    args = ["derive", str(urdf), "--out", str(out), "--quiet", *extra]
    if tip:
        args += ["--tip", tip]
    for joint, value in (locks or {}).items():
        args += ["--lock", f"{joint}={value!r}"]
    assert main(args) == 0


def _pinocchio(urdf: Path, locks: dict, tip: str):
    model = pinocchio_model(urdf, locks)
    return model, model.createData(), model.getFrameId(tip)


def _pin_q(model, q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration of joint angles ``q``: (cos, sin) for a continuous joint."""
    out = []
    for joint, value in zip(list(model.joints)[1:], q):
        out += [math.cos(value), math.sin(value)] if joint.nq == 2 else [value]
    return np.array(out)


def _states(arm, rng: np.random.Generator, count: int = 100):
    lo = np.array([max(a, -math.pi) if np.isfinite(a) else -math.pi for a, _ in arm.joint_limits])
    hi = np.array([min(b, math.pi) if np.isfinite(b) else math.pi for _, b in arm.joint_limits])
    for _ in range(count):
        yield rng.uniform(lo, hi), rng.normal(0, 1.5, arm.n), rng.normal(0, 3.0, arm.n)


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / max(1.0, float(np.abs(b).max())))


def _agrees_with_pinocchio(arm, urdf: Path, tip: str, locks: dict, rng: np.random.Generator) -> dict[str, float]:
    model, data, frame = _pinocchio(urdf, locks, tip)
    assert model.nv == arm.n
    worst: dict[str, float] = {}

    def check(name: str, ours, theirs) -> None:
        worst[name] = max(worst.get(name, 0.0), _relative(ours, theirs))

    for q, dq, ddq in _states(arm, rng):
        pq = _pin_q(model, q)
        tau = pin.rnea(model, data, pq, dq, ddq)
        check("rnea", arm.inverse_dynamics(q, dq, ddq), tau)
        m = pin.crba(model, data, pq)
        check("crba", arm.mass_matrix(q), np.triu(m) + np.triu(m, 1).T)
        check("aba", arm.forward_dynamics(q, dq, tau), pin.aba(model, data, pq, dq, tau))
        check("gravity", arm.gravity(q), pin.computeGeneralizedGravity(model, data, pq))
        pin.framesForwardKinematics(model, data, pq)
        check("pose", arm.pose(q), data.oMf[frame].homogeneous)
        jac = pin.computeFrameJacobian(model, data, pq, frame, pin.LOCAL_WORLD_ALIGNED)
        check("jacobian", arm.jacobian(q), jac)
    return worst


@pytest.fixture(scope="module")
def derived(tmp_path_factory) -> dict[str, Path]:
    """Every robot of ROBOTS derived once (NumPy path: no compile)."""
    robots = _robots()
    out = {}
    for name, (file, tip, locks) in ROBOTS.items():
        out[name] = tmp_path_factory.mktemp(name)
        _derive(robots / file, out[name], tip, locks, "--no-compile")
    return out


@pytest.mark.parametrize("name", list(ROBOTS))
def test_example_robot_data_arms_agree_with_pinocchio_on_their_own_urdf(derived, name, rng):
    file, tip, locks = ROBOTS[name]
    urdf = _robots() / file
    arm = twor_sym.load(derived[name])
    read = load_urdf(urdf, tip=tip, locks=locks)
    worst = _agrees_with_pinocchio(arm, urdf, read.tip, locks, rng)
    assert max(worst.values()) <= 1e-10, worst
    # the limits of the file, carried into the generated metadata
    model = pin.buildModelFromUrdf(str(urdf))
    for i, joint in enumerate(read.joints):
        j = model.joints[model.getJointId(joint)]
        if j.nq == 1:
            assert arm.joint_limits[i] == pytest.approx(
                (model.lowerPositionLimit[j.idx_q], model.upperPositionLimit[j.idx_q])
            )
        else:
            assert arm.joint_limits[i] == (-math.inf, math.inf)
        assert arm.velocity_limits[i] == pytest.approx(model.velocityLimit[j.idx_v])
        assert arm.effort_limits[i] == pytest.approx(model.effortLimit[j.idx_v])


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_random_urdfs_agree_with_pinocchio(tmp_path, seed, rng):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(random_urdf(seed, joints=3 + seed % 3))
    _derive(urdf, tmp_path / "out", None, None, "--no-compile")
    arm = twor_sym.load(tmp_path / "out")
    read = load_urdf(urdf)
    assert read.tip == "tool" and any(m.startswith("branch_joint") for m in read.merged)
    kinds = {row.joint for row in read.model.dh}
    worst = _agrees_with_pinocchio(arm, urdf, "tool", {}, rng)
    assert max(worst.values()) <= 1e-10, (kinds, worst)


@pytest.mark.parametrize("name", ["ur5", "xarm7"])
def test_real_arms_on_the_compiled_path_agree_with_pinocchio_and_their_numpy_path(tmp_path, rng, name):
    """The compiled path of two example-robot-data arms (the UR5; the xArm7, whose 1.5708 are floats)."""
    file, tip, locks = ROBOTS[name]
    urdf = _robots() / file
    _derive(urdf, tmp_path / "out", tip, locks)
    arm = twor_sym.load(tmp_path / "out")
    assert arm.compiled, "the arm was derived with a compiler: its extension must be built"
    worst = _agrees_with_pinocchio(arm, urdf, load_urdf(urdf, tip=tip, locks=locks).tip, locks, rng)
    assert max(worst.values()) <= 1e-10, worst
    from conftest import numpy_only

    slow = numpy_only(arm)
    for q, dq, ddq in _states(arm, rng, 20):
        np.testing.assert_allclose(arm.inverse_dynamics(q, dq, ddq), slow.inverse_dynamics(q, dq, ddq), rtol=1e-12)
        np.testing.assert_allclose(arm.mass_matrix(q), slow.mass_matrix(q), rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(arm.forward_dynamics(q, dq, ddq), slow.forward_dynamics(q, dq, ddq), rtol=1e-11)
        np.testing.assert_allclose(arm.pose(q), slow.pose(q), rtol=1e-12, atol=1e-15)


def test_a_random_urdf_on_the_compiled_path_equals_its_numpy_path_and_pinocchio(tmp_path, rng):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(random_urdf(11, joints=4))
    _derive(urdf, tmp_path / "out")
    arm = twor_sym.load(tmp_path / "out")
    assert arm.compiled, "the arm was derived with a compiler: its extension must be built"
    worst = _agrees_with_pinocchio(arm, urdf, "tool", {}, rng)
    assert max(worst.values()) <= 1e-10, worst
    from conftest import numpy_only

    slow = numpy_only(arm)
    for q, dq, ddq in _states(arm, rng, 20):
        np.testing.assert_allclose(arm.inverse_dynamics(q, dq, ddq), slow.inverse_dynamics(q, dq, ddq), rtol=1e-12)
        np.testing.assert_allclose(arm.coriolis(q, dq), slow.coriolis(q, dq), rtol=1e-11, atol=1e-12)


def _urdf(joints: str, links: str = "") -> str:
    import re

    names = {"base", *re.findall(r'link="(\w+)"', joints)}
    body = "".join(
        f'<link name="{n}"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" '
        f'iyz="0"/></inertial></link>'
        for n in sorted(names)
    )
    return f'<robot name="t">{body}{links}{joints}</robot>'


def _joint(name: str, kind: str, parent: str, child: str, extra: str = "") -> str:
    limit = '<limit lower="-1" upper="1" velocity="1" effort="1"/>' if kind in ("revolute", "prismatic") else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<axis xyz="0 0 1"/>{limit}{extra}</joint>'
    )


@pytest.mark.parametrize(
    ("joints", "kwargs", "message"),
    [
        (_joint("j1", "floating", "base", "a"), {}, "joint j1: is floating"),
        (_joint("j1", "planar", "base", "a"), {}, "joint j1: is planar"),
        (
            _joint("j1", "revolute", "base", "a") + _joint("j2", "revolute", "a", "b", '<mimic joint="j1"/>'),
            {},
            "joint j2: mimics j1; lock it (--lock j2=VALUE)",
        ),
        (
            _joint("j1", "revolute", "base", "a")
            + _joint("j2", "revolute", "a", "b")
            + _joint("j3", "prismatic", "a", "c"),
            {},
            "link a: the chain branches into b, c",
        ),
        (
            _joint("j1", "revolute", "base", "a")
            + _joint("j2", "revolute", "a", "b")
            + _joint("j3", "prismatic", "a", "c"),
            {"tip": "b"},
            "joint j3: (prismatic) is on a branch off the chain base -> b: lock it (--lock j3=VALUE)",
        ),
        (_joint("j1", "revolute", "base", "a"), {"locks": {"nope": 0.0}}, "lock nope: no joint of that name"),
        (_joint("j1", "revolute", "base", "a"), {"tip": "zz"}, "tip zz: no link of that name"),
        (_joint("j1", "fixed", "base", "a"), {}, "holds no moving joint"),
        (_joint("j1", "revolute", "base", "a"), {"snap": 0.5}, "snap 0.5 rad is outside the allowed range 0 to 0.1"),
        (_joint("j1", "revolute", "base", "a"), {"name": "Bad Name"}, "name 'Bad Name': a model name is a lower-case"),
        (
            _joint("j1", "revolute", "base", "a").replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>'),
            {},
            "joint j1 axis: [0.0, 0.0, 0.0] is not a direction",
        ),
        (
            _joint("j1", "revolute", "base", "a").replace('<axis xyz="0 0 1"/>', '<origin xyz="nan 0 0"/>'),
            {},
            "joint j1 origin xyz: nan is not finite",
        ),
        (
            _joint("j1", "revolute", "base", "a").replace('lower="-1"', 'lower="2"'),
            {},
            "joint j1 limit: lower 2.0 must be below upper 1.0",
        ),
    ],
)
def test_what_a_chain_cannot_hold_is_refused_naming_the_element(joints, kwargs, message):
    with pytest.raises(UrdfError) as err:
        parse_urdf(_urdf(joints), "t.urdf", **kwargs)
    assert message in str(err.value) and str(err.value).startswith("t.urdf: ")
    assert "\n" not in str(err.value)


def test_a_malformed_file_and_an_impossible_inertia_are_refused():
    with pytest.raises(UrdfError, match=r"^t.urdf: not a URDF the parser accepts"):
        parse_urdf("<robot name='t'><link name='a'>", "t.urdf")
    bad = _urdf(_joint("j1", "revolute", "base", "a")).replace(
        '<link name="a"><inertial><mass value="1"/><inertia ixx="0.1"',
        '<link name="a"><inertial><mass value="1"/><inertia ixx="-0.1"',
    )
    with pytest.raises(UrdfError, match="link a inertial: is not positive semi-definite"):
        parse_urdf(bad, "t.urdf")
    negative = _urdf(_joint("j1", "revolute", "base", "a")).replace(
        '<link name="a"><inertial><mass value="1"/>', '<link name="a"><inertial><mass value="-1"/>'
    )
    with pytest.raises(UrdfError, match=r"link a inertial mass: -1.0 must be >= 0"):
        parse_urdf(negative, "t.urdf")


def test_a_locked_branch_and_fixed_links_are_folded_into_the_body_they_hang_from():
    # a: revolute about z at the base; b hangs from a by a fixed joint 0.5 m along x; c by a prismatic joint
    # locked at 0.25 m along x. Every link 1 kg with 0.1 kg m^2 about each axis: the body of joint 1 then has
    # 3 kg, its centre of mass at (0.5 + 0.75) / 3 along x, and about z the parallel-axis sum.
    joints = (
        _joint("j1", "revolute", "base", "a")
        + _joint("f", "fixed", "a", "b").replace('<axis xyz="0 0 1"/>', '<origin xyz="0.5 0 0"/>')
        + _joint("p", "prismatic", "a", "c").replace(
            '<axis xyz="0 0 1"/>', '<axis xyz="1 0 0"/><origin xyz="0.5 0 0"/>'
        )
    )
    read = parse_urdf(_urdf(joints), "t.urdf", tip="a", locks={"p": 0.25})
    link = read.model.links[0]
    assert float(link.mass) == pytest.approx(3.0)
    com = [float(c) for c in link.com]
    assert com == pytest.approx([1.25 / 3, 0.0, 0.0])
    izz = 0.3 + 1 * (0 - com[0]) ** 2 + 1 * (0.5 - com[0]) ** 2 + 1 * (0.75 - com[0]) ** 2
    assert float(link.inertia[2, 2]) == pytest.approx(izz)
    assert float(link.inertia[0, 0]) == pytest.approx(0.3)
    assert sorted(read.merged) == ["f", "p"] and read.joints == ("j1",)


def test_snapping_is_asked_for_reported_and_bounded(tmp_path, capsys):
    urdf = _robots() / ROBOTS["ur5"][0]
    plain = load_urdf(urdf)
    snapped = load_urdf(urdf, snap=1e-9)
    assert plain.snapped == ()
    assert [s.where for s in snapped.snapped] == [
        "joint shoulder_lift_joint origin rpy[1]",
        "joint wrist_1_joint origin rpy[1]",
        "joint ee_fixed_joint origin rpy[2]",
        "joint wrist_3_link-tool0_fixed_joint origin rpy[0]",
    ]
    assert all(s.value == pytest.approx(s.snapped, abs=1e-11) and s.value != s.snapped for s in snapped.snapped)
    # the rotation of joint 2 is exact once snapped, a float before
    assert plain.model.dh[1].rotation.atoms(sp.Float) and not snapped.model.dh[1].rotation.atoms(sp.Float)
    from derive.urdf import pose_change

    moved, turned = pose_change(plain.model, snapped.model)
    assert 1e-13 < moved < 1e-10 and 1e-13 < turned < 1e-10
    assert main(["derive", str(urdf), "--snap", "1e-9", "--out", str(tmp_path / "o"), "--no-compile"]) == 0
    err = capsys.readouterr().err
    assert "snapped joint wrist_1_joint origin rpy[1]: 1.57079632679 -> 1.5707963267948966 rad" in err
    assert "snapping moves the tool pose by at most" in err


def test_urdf_options_on_a_description_file_are_refused(tmp_path, capsys):
    from derive.shipped import LIBRARY

    code = main(["derive", str(LIBRARY / "puma560.toml"), "--tip", "x", "--out", str(tmp_path / "o")])
    assert code == 2
    assert "--tip: only for a URDF (.urdf)" in capsys.readouterr().err


def test_the_numerical_base_parameters_equal_the_exact_ones_where_both_apply():
    from derive import regressor

    read = load_urdf(_robots() / ROBOTS["ur5"][0], snap=1e-9)  # exact angles: the exact method applies
    assert regressor.exact_geometry(read.model)
    exact = regressor.base_parameters(read.model)
    numerical = regressor._numerical_base_parameters(read.model)
    assert numerical.columns == exact.columns and numerical.names == exact.names
    k_exact = np.array(exact.grouping.tolist(), dtype=float)
    k_numerical = np.array(numerical.grouping.tolist(), dtype=float)
    np.testing.assert_allclose(k_numerical, k_exact, rtol=1e-11, atol=1e-12)
    assert not regressor.exact_geometry(load_urdf(_robots() / ROBOTS["ur5"][0]).model)


SYMBOLIC_TWIST = """
name = "symtwist"
convention = "modified"
[[joint]]
d = 0.3
mass = 2.0
com = [0.1, 0.0, 0.05]
inertia = { xx = 0.02, yy = 0.03, zz = 0.04 }
[[joint]]
a = 0.4
alpha = { symbol = "al", deg = 90 }
mass = 1.5
com = [0.2, 0.01, 0.0]
inertia = { xx = 0.01, yy = 0.02, zz = 0.025 }
"""


def _joint_row(alpha: str, a: str, mass: float) -> str:
    return (
        f"[[joint]]\na = {a}\nalpha = {alpha}\nd = 0.12\ntheta = 0.3\nmass = {mass}\ncom = [0.05, 0.01, 0.02]\n"
        "inertia = { xx = 0.02, yy = 0.03, zz = 0.04, xy = 0.001 }\n"
    )


AL, BE, L = '{ symbol = "al", deg = 80 }', '{ symbol = "be", deg = 70 }', '{ symbol = "l", value = 0.3 }'
# a twist shared by three joints (an exact elimination of it had not finished in 30 minutes with two); two twists
# and a length shared by two joints, beside a float twist (taken as the angle of a rational point of the unit
# circle within 1e-30 of it)
SHARED_TWIST = 'name = "shared"\nconvention = "modified"\n' + "".join(
    _joint_row(alpha, a, m)
    for alpha, a, m in (("0.0", "0.0", 2.0), (AL, "0.05", 1.5), (AL, "0.3", 1.0), (AL, "0.2", 0.5))
)
MIXED = 'name = "mixed"\nconvention = "modified"\n' + "".join(
    _joint_row(alpha, a, m) for alpha, a, m in (("0.3", "0.0", 2.0), (AL, L, 1.5), (BE, L, 1.0))
)


@pytest.mark.parametrize("text", [SYMBOLIC_TWIST, SHARED_TWIST, MIXED], ids=["twist", "shared-twist", "mixed"])
def test_a_symbolic_twist_gets_exact_base_parameters_that_hold_at_every_value_of_it(text, monkeypatch):
    """Exact row reduction over functions of the twist took 222 CPU-s; the pivots found numerically and each
    regrouping solved exactly (interpolated in the twist's sine and cosine and in the lengths) give a grouping
    K(al, ...) with Y = Y_base K at any value of the symbols."""
    import tomllib

    from derive import grouping, regressor
    from derive.description import parse_description

    def field_method(*args):
        raise AssertionError("the interpolation must serve these arms; the field method is the slow fallback")

    monkeypatch.setattr(grouping, "_from_half_angle", field_method)
    arm = parse_description(tomllib.loads(text), "symbolic.toml")
    base = regressor.base_parameters(arm)
    assert all(any(e.has(p) for e in base.grouping) for p in arm.params), "the grouping is a function of each"
    rng = np.random.default_rng(4)
    for value in (0.3, 1.2, 2.5, -0.7):
        values = {p: value * rng.uniform(0.5, 1.5) for p in arm.params}
        w = regressor._numeric_samples(arm, values)
        k = np.array(base.grouping.xreplace(values).evalf(17).tolist(), dtype=float)
        residual = np.abs(w - w[:, list(base.columns)] @ k).max() / np.abs(w).max()
        assert residual < 1e-12, (values, residual)
        # and no fewer columns would do: the base columns are independent at this value
        assert np.linalg.matrix_rank(w[:, list(base.columns)], tol=1e-9 * np.abs(w).max()) == len(base.columns)


def test_the_grouping_composed_link_by_link_is_the_one_solved_in_the_pivots_at_once(monkeypatch):
    """Each column's few coefficients on its own and the previous link's columns, composed, give exactly the K that
    one system in terms of the pivots gives; where the window's columns hold a column only through a rational
    function (the shared twist: one column of link 3), the window widens, and the answer is still that K."""
    import tomllib

    from derive import grouping, regressor
    from derive.description import parse_description

    starts: list[tuple[int, int]] = []
    relation = grouping._relation

    def spy(w, nonzero, c, start):
        starts.append((c, start))
        return relation(w, nonzero, c, start)

    monkeypatch.setattr(grouping, "_relation", spy)
    for text, widens in ((SHARED_TWIST, True), (MIXED, False)):
        arm = parse_description(tomllib.loads(text), "symbolic.toml")
        starts.clear()
        linked = regressor._grouped_base_parameters(arm)
        widened = [c for c, start in starts if start < (c // regressor.PER_LINK - 1) * regressor.PER_LINK]
        assert bool(widened) == widens, widened
        starts.clear()
        at_once = regressor._grouped_base_parameters(arm, window=None)
        assert {start for _, start in starts} == {0}
        assert linked.columns == at_once.columns and linked.names == at_once.names
        assert linked.grouping == at_once.grouping
        assert any(len(e.free_symbols) > 1 for e in linked.grouping) == (not widens), "al, be and l compose"


def test_an_external_entity_is_never_read(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("do-not-read")
    text = f'<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY x SYSTEM "file://{secret}">]>\n' + _urdf(
        _joint("j1", "revolute", "base", "a")
    ).replace('<robot name="t">', '<robot name="&x;">')
    try:
        read = parse_urdf(text, "t.urdf")
    except UrdfError as exc:
        assert "do-not-read" not in str(exc)
    else:
        assert "do-not-read" not in read.model.title and "do_not_read" not in read.model.name


@pytest.mark.parametrize("lock", ["j1", "=0.1", "j1=", "j1=nan", "j1=1e400", "j1=ten"])
def test_a_malformed_lock_is_refused_before_anything_is_read(tmp_path, capsys, lock):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(_urdf(_joint("j1", "revolute", "base", "a")))
    assert main(["derive", str(urdf), "--lock", lock, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert f"--lock {lock!r}: expected JOINT=VALUE with a finite VALUE in rad or m" in err
    assert not (tmp_path / "o").exists()


def test_a_chain_from_a_mid_link_is_the_arm_beyond_it(tmp_path, rng):
    """``--base shoulder_link``: the UR5 without its first joint, in the shoulder link's frame.

    Pinocchio's reference is the whole UR5 with the shoulder pan held at 0; its world frame is then the base
    link's, which the shoulder link's frame only translates (by the pan joint's origin), so the torques, the mass
    matrix and the Jacobian are the same, and the poses differ by that one translation.
    """
    urdf = _robots() / ROBOTS["ur5"][0]
    out = tmp_path / "out"
    assert main(["derive", str(urdf), "--out", str(out), "--quiet", "--no-compile", "--base", "shoulder_link"]) == 0
    arm = twor_sym.load(out)
    assert arm.n == 5
    model, data, frame = _pinocchio(urdf, {"shoulder_pan_joint": 0.0}, "wrist_3_link")
    lift = pin.buildModelFromUrdf(str(urdf))
    shoulder = lift.jointPlacements[lift.getJointId("shoulder_pan_joint")].homogeneous
    assert np.abs(shoulder[:3, :3] - np.eye(3)).max() < 1e-15 and shoulder[2, 3] > 0.08
    for q, dq, ddq in _states(arm, rng, 20):
        tau = pin.rnea(model, data, q, dq, ddq)
        assert _relative(arm.inverse_dynamics(q, dq, ddq), tau) <= 1e-10
        assert _relative(arm.mass_matrix(q), pin.crba(model, data, q)) <= 1e-10
        pin.framesForwardKinematics(model, data, q)
        assert _relative(arm.pose(q), np.linalg.inv(shoulder) @ data.oMf[frame].homogeneous) <= 1e-10
        jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        assert _relative(arm.jacobian(q), jac) <= 1e-10


def test_a_name_given_is_the_models_and_its_modules(tmp_path, capsys):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(random_urdf(3, joints=3))
    out = tmp_path / "out"
    assert main(["derive", str(urdf), "--out", str(out), "--quiet", "--no-compile", "--name", "arm_b"]) == 0
    arm = twor_sym.load(tmp_path / "out")
    assert arm.name == "arm_b"
    # the manifest records how the chain was taken, and --check says so when other options are given
    meta = json.loads((out / "twor-sym-manifest.json").read_text())["meta"]
    assert meta["urdf_options"] == {"base": None, "tip": None, "lock": [], "snap": None, "name": "arm_b"}
    assert main(["derive", str(urdf), "--out", str(out), "--check", "--name", "arm_b"]) == 0
    capsys.readouterr()
    assert main(["derive", str(urdf), "--out", str(out), "--check"]) == 1
    assert 'derived with other URDF options: "--name arm_b"' in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "out").glob("*.py") if "arm_b" in p.name), "modules named after it"
    # the default: the URDF's robot name, made a valid model name
    assert load_urdf(urdf).model.name == "random_arm"
