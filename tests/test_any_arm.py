"""Any serial arm: the shipped models and a user's description file, against Pinocchio, MuJoCo and identities."""

import re
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from conftest import error_lines, numpy_only
from numpy.testing import assert_allclose
from sympy.parsing.latex import parse_latex

from derive import dynamics, newton_euler
from derive.description import DescriptionError, load_description, parse_description
from derive.functions import function_specs
from derive.kinematics import simplify_trig
from derive.model import planar_2r, planar_3r, planar_nr
from twor_sym import ConvergenceError, InvalidModelError, load, models, verify
from twor_sym.arm import METHODS
from twor_sym.cli import main
from twor_sym.errors import GeneratedCodeError, InputShapeError, NonFiniteInputError
from twor_sym.export import export_mjcf

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip package 'pin') is a test dependency")
mujoco = pytest.importorskip("mujoco", reason="MuJoCo is a test dependency")

SPATIAL = ("threer", "puma560", "stanford", "panda")


@pytest.fixture(params=[(name, path) for name in SPATIAL for path in ("compiled", "numpy")], ids=lambda p: "-".join(p))
def any_arm(request):
    name, path = request.param
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        arm = models.by_name(name)
    if path == "compiled":
        if not arm.compiled:
            pytest.fail("the compiled extension is not built (pip install -e . with a C compiler)")
        return arm
    return numpy_only(arm)


def _states(arm, count, seed):
    return verify.random_states(arm, count, seed)


@pytest.mark.parametrize("name", ("twor", *SPATIAL))
def test_pinocchio_from_the_exported_urdf_agrees(name):
    """rnea, crba, aba, gravity, Coriolis (C dq and C + C^T = dM/dt), tool pose and Jacobian, 1e-10."""
    for check in verify.pinocchio_checks(models.by_name(name), samples=40, seed=5):
        assert check.passed, check


def test_pinocchio_agrees_at_random_parameters():
    rng = np.random.default_rng(13)
    for _ in range(3):
        lengths, masses = rng.uniform(0.3, 1.5, 3), rng.uniform(0.5, 10, 3)
        params = {f"l{i + 1}": v for i, v in enumerate(lengths)} | {f"m{i + 1}": v for i, v in enumerate(masses)}
        params |= {f"lc{i + 1}": v * rng.uniform(-0.2, 1.0) for i, v in enumerate(lengths)}
        params |= {f"I{i + 1}": rng.uniform(0.0, 1.0) for i in range(3)} | {"g": rng.uniform(0.0, 12.0)}
        for check in verify.pinocchio_checks(models.threer(**params), samples=20, seed=14):
            assert check.passed, check


@pytest.mark.parametrize("name", ("threer", "panda"))
def test_mujoco_from_the_exported_mjcf_agrees(name):
    arm = models.by_name(name)
    for check in [*verify.mujoco_checks(arm, samples=30, seed=6), verify.simulation_check(arm, duration=1.0)]:
        assert check.passed, check


@pytest.mark.parametrize(("name", "link"), (("puma560", 3), ("stanford", 5)))
def test_mjcf_refuses_an_inertia_mujoco_cannot_hold(name, link):
    with pytest.raises(InvalidModelError, match=f"link {link}'s inertia .* triangle inequality"):
        export_mjcf(models.by_name(name))


def test_mjcf_joint_ranges_are_the_description_files_limits_and_mujoco_stops_there():
    import tomllib

    table = tomllib.loads((Path(__file__).resolve().parent.parent / "derive/library/panda.toml").read_text())
    limits = np.array([joint["limits"] for joint in table["joint"]], dtype=float)  # rad, as the file writes them
    arm = models.panda()
    limited = mujoco.MjModel.from_xml_string(export_mjcf(arm))
    assert limited.jnt_limited.tolist() == [1] * 7
    assert_allclose(limited.jnt_range, limits, rtol=0, atol=1e-15)
    free = mujoco.MjModel.from_xml_string(export_mjcf(arm, limits=False))
    assert free.jnt_limited.tolist() == [0] * 7
    # joint 1 thrown at 3 rad/s towards its upper limit, gravity along its axis: MuJoCo's range stops it there
    ends = []
    for model in (limited, free):
        data = mujoco.MjData(model)
        data.qpos[:] = limits.mean(axis=1)
        data.qpos[0] = limits[0, 1] - 0.1
        data.qvel[0] = 3.0
        for _ in range(300):
            mujoco.mj_step(model, data)
        ends.append(data.qpos[0] - limits[0, 1])
    assert ends[0] < 0.02 < 0.5 < ends[1]
    # the paper's 2-R has no limits: its joints stay free
    assert mujoco.MjModel.from_xml_string(export_mjcf(models.by_name("twor"))).jnt_limited.tolist() == [0, 0]


def test_identities(any_arm):
    """M symmetric positive definite; tau = M ddq + C dq + G; forward(inverse) = identity; dM/dt - 2C skew;
    K = dq M dq / 2; power balance d(K + V)/dt = tau . dq along a motion."""
    arm = any_arm
    q, dq, ddq, _ = _states(arm, 25, 7)
    m, c, g = arm.mass_matrix(q), arm.coriolis(q, dq), arm.gravity(q)
    tau = arm.inverse_dynamics(q, dq, ddq)
    scale = np.abs(tau).max()
    assert_allclose(m, np.swapaxes(m, -1, -2), atol=0)
    assert np.linalg.eigvalsh(m).min() > 0
    assert_allclose(
        np.einsum("...ij,...j->...i", m, ddq) + np.einsum("...ij,...j->...i", c, dq) + g,
        tau,
        rtol=1e-11,
        atol=1e-11 * scale,
    )
    assert_allclose(arm.forward_dynamics(q, dq, tau), ddq, rtol=1e-8, atol=1e-8 * np.abs(ddq).max())
    assert_allclose(arm.kinetic_energy(q, dq), 0.5 * np.einsum("...i,...ij,...j->...", dq, m, dq), rtol=1e-11)
    h = 1e-6
    mdot = (arm.mass_matrix(q + h * dq) - arm.mass_matrix(q - h * dq)) / (2 * h)
    skew = mdot - 2 * c
    assert_allclose(skew + np.swapaxes(skew, -1, -2), 0, atol=1e-6 * np.abs(m).max())

    def energy(s):
        qs = q + s * dq + s * s / 2 * ddq
        return arm.kinetic_energy(qs, dq + s * ddq) + arm.potential_energy(qs)

    rate = (energy(h) - energy(-h)) / (2 * h)
    power = np.einsum("...i,...i->...", tau, dq)
    assert_allclose(rate, power, rtol=1e-5, atol=1e-6 * np.abs(power).max())


def test_every_method_agrees_between_the_compiled_and_numpy_paths():
    rng = np.random.default_rng(8)
    for name in SPATIAL:
        arm = models.by_name(name)
        slow = numpy_only(arm)
        for fn in METHODS:
            if fn not in arm.model.functions:
                continue
            inputs = arm.model.function_inputs[fn][:-1]
            args = [rng.uniform(-1, 1, (5, arm.n)) for _ in inputs]
            ours, ref = getattr(arm, fn)(*args), getattr(slow, fn)(*args)
            assert_allclose(ours, ref, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(ref).max()), err_msg=f"{name}.{fn}")
            single = getattr(arm, fn)(*(a[0] for a in args))
            assert_allclose(single, ref[0], rtol=1e-12, atol=1e-12 * max(1.0, np.abs(ref).max()))


@pytest.mark.parametrize("name", ("puma560", "panda"))
def test_numerical_ik_reaches_poses_within_the_limits(name, runtime_path):
    arm = models.by_name(name)
    rng = np.random.default_rng(9)
    lo, hi = np.array(arm.joint_limits).T
    for _ in range(4):
        q_true = rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
        target = arm.pose(q_true)
        q = arm.ik_numerical(target, seeds=12)
        assert np.all(q >= lo) and np.all(q <= hi)
        assert_allclose(arm.pose(q), target, atol=1e-9)


def test_numerical_ik_position_only_and_unreachable_targets(runtime_path):
    arm = models.stanford()
    q_true = np.array([0.3, -0.4, 0.8, 0.2, 0.5, -0.1])
    p = arm.fk(q_true)
    q = arm.ik_numerical(p)
    assert_allclose(arm.fk(q), p, atol=1e-9)
    with pytest.raises(
        ConvergenceError,
        match=r"^inverse kinematics did not converge for target \[10\.0, 0\.0, 0\.0\]: the smallest error reached "
        r"from 2 starts is [0-9.e+-]+ \(tolerance 1e-10\) at q = \[.*\]; the target may be out of reach",
    ):
        arm.ik_numerical([10.0, 0.0, 0.0], seeds=2)


@pytest.mark.parametrize(
    ("name", "target", "kwargs", "error", "message"),
    [
        (
            "stanford",
            [0.1, 0.2],
            {},
            InputShapeError,
            r"^target must be a position of shape \(3,\) or a pose of shape "
            r"\(4, 4\), got \(2,\)$",
        ),
        ("threer", np.eye(4), {}, InputShapeError, r"^target must be a position of shape \(2,\), got \(4, 4\)$"),
        ("threer", "1, 2", {}, InputShapeError, r"^target must be a position of shape \(2,\), got str$"),
        ("stanford", np.eye(3), {}, InputShapeError, r"got \(3, 3\)$"),
        ("threer", [np.nan, 0.5], {}, NonFiniteInputError, r"^target contains NaN"),
        ("threer", [1.0, 0.5], {"seeds": 0}, ValueError, r"^seeds = 0 must be an integer from 1 to 10000$"),
        ("threer", [1.0, 0.5], {"seeds": 10_001}, ValueError, r"^seeds = 10001 must be an integer from 1 to 10000$"),
        ("threer", [1.0, 0.5], {"seeds": True}, ValueError, r"^seeds = True must be an integer"),
        ("threer", [1.0, 0.5], {"seeds": 2.0}, ValueError, r"^seeds = 2.0 must be an integer"),
        ("threer", [1.0, 0.5], {"max_iter": 0}, ValueError, r"^max_iter = 0 must be an integer from 1 to 10000$"),
        ("threer", [1.0, 0.5], {"max_iter": 10_001}, ValueError, r"^max_iter = 10001 must be an integer from 1 to"),
        ("threer", [1.0, 0.5], {"tol": 1e-16}, ValueError, r"^tol = 1e-16 must be a number from 1e-15 to 1$"),
        ("threer", [1.0, 0.5], {"tol": 1.5}, ValueError, r"^tol = 1.5 must be a number from 1e-15 to 1$"),
        ("threer", [1.0, 0.5], {"tol": "1e-9"}, ValueError, r"^tol = '1e-9' must be a number"),
    ],
)
def test_numerical_ik_names_each_bad_argument_and_its_range(name, target, kwargs, error, message):
    with pytest.raises(error, match=message):
        models.by_name(name).ik_numerical(target, **kwargs)


def test_numerical_ik_accepts_each_bound_of_its_arguments(runtime_path):
    """The ends of the ranges the errors name are allowed: 1 and 10000 seeds or iterations, tol 1e-15 and 1."""
    arm = models.threer()
    q_true = np.array([0.4, -0.3, 0.6])
    target = arm.fk(q_true)
    for kwargs in ({"seeds": 1, "q0": q_true}, {"seeds": 10_000, "q0": q_true}, {"max_iter": 10_000}):
        assert_allclose(arm.fk(arm.ik_numerical(target, **kwargs)), target, atol=1e-10)
    assert_allclose(arm.fk(arm.ik_numerical(target, tol=1e-15, q0=q_true)), target, atol=1e-15)
    loose = arm.ik_numerical(target, tol=1.0, max_iter=1)  # any start within 1 m: the start itself
    assert np.abs(arm.fk(loose) - target).max() <= 1.0
    with pytest.raises(ConvergenceError, match="from 1 starts"):
        arm.ik_numerical(target, seeds=1, max_iter=1)


def _rodrigues(w):
    """The rotation matrix of the rotation vector ``w`` (axis times angle), by Rodrigues' formula."""
    angle = float(np.linalg.norm(w))
    if angle == 0.0:
        return np.eye(3)
    x, y, z = np.asarray(w) / angle
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * k @ k


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-8, 0.3, 2.0, np.pi - 1e-4, np.pi - 1e-7, np.pi])
def test_the_orientation_error_is_the_rotation_vector_from_the_pose_to_the_goal(angle):
    """``_rotation_error(goal, current)`` = axis x angle of ``goal current^T`` (Rodrigues), through the half turn."""
    from twor_sym._ik_numerical import rotation_error as _rotation_error

    rng = np.random.default_rng(17)
    for _ in range(6):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        current = _rodrigues(rng.normal(size=3))
        goal = _rodrigues(axis * angle) @ current
        w = _rotation_error(goal, current)
        assert_allclose(_rodrigues(w) @ current, goal, atol=1e-12)
        if angle < np.pi:  # a unique rotation vector of norm below pi: the sign of the axis is determined
            assert_allclose(w, axis * angle, atol=1e-9)
        else:
            assert_allclose(np.abs(w @ axis), np.pi, rtol=1e-12)


def _inline(program, outputs):
    """The program's outputs as closed-form expressions of the inputs (temporaries substituted back)."""
    values = {}
    for sym, expr in program:
        values[sym] = expr.xreplace(values)
    return [sp.sympify(e).xreplace(values) for e in outputs]


SYMBOLIC_SPATIAL = {
    "name": "spatial3",
    "convention": "standard",
    "gravity": [0.0, 0.0, {"symbol": "g", "value": -9.81}],
    "joint": [
        {
            "a": 0.0,
            "alpha": {"deg": 90},
            "d": {"symbol": "d1", "value": 0.5},
            "mass": {"symbol": "m1", "value": 2.0},
            "com": [0.0, {"symbol": "cy1", "value": 0.1}, 0.0],
            "inertia": {"yy": {"symbol": "iyy1", "value": 0.2}},
        },
        {
            "a": {"symbol": "a2", "value": 0.4},
            "mass": {"symbol": "m2", "value": 3.0},
            "com": [{"symbol": "cx2", "value": -0.2}, 0.0, {"symbol": "cz2", "value": 0.05}],
            "inertia": {
                "xx": {"symbol": "ixx2", "value": 0.01},
                "zz": {"symbol": "izz2", "value": 0.05},
                "xz": {"symbol": "ixz2", "value": 0.001},
            },
        },
        {
            "type": "prismatic",
            "alpha": {"deg": -90},
            "theta": {"deg": 90},
            "mass": {"symbol": "m3", "value": 1.0},
            "com": [0.0, 0.0, {"symbol": "cz3", "value": -0.1}],
            "inertia": {"xx": {"symbol": "ixx3", "value": 0.02}},
        },
    ],
}


# An elbow arm: joint 3 revolute and parallel to joint 2, entered from joint 1's normal axis, with an angle
# offset, so that joints 2 and 3 turn as one through q2 + q3 + pi/9 in both passes of the recursion.
SYMBOLIC_ELBOW = {
    **SYMBOLIC_SPATIAL,
    "name": "elbow3",
    "joint": [
        *SYMBOLIC_SPATIAL["joint"][:2],
        {
            **SYMBOLIC_SPATIAL["joint"][2],
            "type": "revolute",
            "theta": {"deg": 20},
            "d": {"symbol": "d3", "value": 0.1},
        },
    ],
}


@pytest.mark.parametrize(
    "arm",
    [
        planar_2r(),
        planar_3r(),
        parse_description(SYMBOLIC_SPATIAL),
        replace(parse_description(SYMBOLIC_SPATIAL), convention="modified", name="spatial3m"),
        parse_description(SYMBOLIC_ELBOW),
    ],
    ids=["2R", "3R", "spatial-standard", "spatial-modified", "spatial-elbow"],
)
def test_newton_euler_equals_euler_lagrange_symbolically(arm):
    """The two derivations of the inverse dynamics are the same expression (symbolic parameters throughout)."""
    lagrange = replace(arm, method="lagrange")
    recursive = replace(arm, method="newton_euler")
    ne = _inline(newton_euler.recursion(recursive).program.assignments, newton_euler.inverse_dynamics(recursive))
    el = dynamics.euler_lagrange_torques(lagrange)
    if arm.name == "elbow3":  # the case is there for its composite angle: it must be in the recursion's torques
        assert arm.q[1] + arm.q[2] + sp.pi / 9 in {f.args[0] for f in sp.Tuple(*ne).atoms(sp.sin, sp.cos)}
    for a, b in zip(ne, el):
        assert simplify_trig(a - b) == 0


def test_the_composite_rigid_body_mass_matrix_is_the_lagrangian_one_symbolically():
    """CRBA (the mass matrix of every modified-D-H or URDF arm where it is the cheaper) against M of the Euler-Lagrange
    derivation, symbolic parameters throughout, a prismatic joint with an angle offset among the joints."""
    arm = replace(parse_description(SYMBOLIC_SPATIAL), convention="modified", name="spatial3m")
    composite = newton_euler._composite_mass_matrix(arm)
    inlined = _inline(newton_euler.recursion(arm).program.assignments, list(composite))
    lagrange = dynamics.mass_matrix(replace(arm, method="lagrange"))
    for a, b in zip(inlined, lagrange):
        assert simplify_trig(a - b) == 0


@pytest.mark.parametrize("source", ["panda", "random-urdf", "user-arm"])
def test_the_composite_rigid_body_mass_matrix_is_the_newton_euler_columns(source, tmp_path):
    """CRBA against one Newton-Euler pass per column, at random states and parameters: the shipped Panda (where
    the mass matrix is CRBA's, 196 multiplications against the columns' 712), a random URDF (placements, fixed
    joints with masses, a prismatic joint), and the user arm (a symbolic mass, a prismatic joint)."""
    from urdf_samples import random_urdf

    from derive.program import arithmetic_count, prune
    from derive.shipped import shipped_models
    from derive.urdf import load_urdf

    if source == "panda":
        arm = next(a for a in shipped_models() if a.name == "panda")
    elif source == "random-urdf":
        path = tmp_path / "arm.urdf"
        path.write_text(random_urdf(7, joints=5))
        arm = load_urdf(path).model
    else:
        path = tmp_path / "mine.toml"
        path.write_text(USER_ARM)
        arm = load_description(path)
    assert any(row.joint == "prismatic" for row in arm.dh) or source == "panda"
    columns, composite = newton_euler._column_mass_matrix(arm), newton_euler._composite_mass_matrix(arm)
    assignments = newton_euler.recursion(arm).program.assignments
    outputs = [*columns, *composite]
    steps = prune(assignments, outputs)
    rng = np.random.default_rng(4)
    for _ in range(5):
        values = {q: rng.uniform(-2, 2) for q in arm.q}
        values.update({p: v * rng.uniform(0.8, 1.2) for p, (_, v) in zip(arm.params, arm.defaults)})
        for sym, expr in steps:
            values[sym] = sp.Float(float(expr.xreplace(values)))
        got = np.array([float(sp.sympify(e).xreplace(values)) for e in outputs]).reshape(2, arm.n, arm.n)
        assert_allclose(got[1], got[0], rtol=1e-12, atol=1e-12 * np.abs(got[0]).max())
    if source == "panda":

        def cost(m):
            out = list(m)
            return arithmetic_count(prune(assignments, out), out)[:2]

        assert cost(composite) == (196, 155) and cost(columns) == (712, 488)
        assert newton_euler.mass_matrix(arm) == composite


def test_newton_euler_equals_euler_lagrange_on_a_planar_4r_numerically():
    """Four joints: the expanded Lagrangian is checked at random points (exact expansion would take minutes)."""
    arm = planar_nr(
        4,
        "fourr",
        "planar 4-R",
        {**{f"{k}{i}": 1.0 + 0.1 * i for k in ("l", "m", "lc", "I") for i in range(1, 5)}, "g": 9.81},
    )
    ne_arm = replace(arm, method="newton_euler")
    ne = _inline(newton_euler.recursion(ne_arm).program.assignments, newton_euler.inverse_dynamics(ne_arm))
    el = dynamics.euler_lagrange_torques(arm)
    rng = np.random.default_rng(10)
    symbols = [*arm.q, *arm.dq, *arm.ddq, *arm.params]
    for _ in range(5):
        values = dict(zip(symbols, rng.uniform(0.2, 1.5, len(symbols))))
        for a, b in zip(ne, el):
            assert abs(float(a.xreplace(values)) - float(b.xreplace(values))) < 1e-10


USER_ARM = """
name = "mine"
title = "a test arm"
convention = "modified"
gravity = [0.0, 0.0, -9.81]

[[joint]]
d = 0.3
mass = 2.0
com = [0.0, 0.05, 0.1]
inertia = { xx = 0.02, yy = 0.02, zz = 0.01 }

[[joint]]
alpha = { deg = -90 }
a = 0.05
mass = { symbol = "m2", value = 1.5 }
com = [0.2, 0.0, 0.0]
inertia = { xx = 0.001, yy = 0.02, zz = 0.02 }
limits = [{ deg = -120 }, { deg = 120 }]

[[joint]]
type = "prismatic"
alpha = { deg = 90 }
mass = 0.5
com = [0.0, 0.0, -0.05]
inertia = { xx = 0.003, yy = 0.003, zz = 0.0005 }
limits = [0.0, 0.4]
"""


def test_derive_command_end_to_end(tmp_path, capsys):
    """twor-sym derive: description -> generated code (compiled) -> load -> Pinocchio agrees; deterministic."""
    description = tmp_path / "mine.toml"
    description.write_text(USER_ARM)
    out = tmp_path / "mine"
    assert main(["derive", str(description), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "compiled _fast_mine" in err
    # its geometry's family said at derive time (three joints: position only; its closed form not generated yet)
    assert "inverse kinematics: three joints (joints 1-2-3) (not generated yet: ik_numerical serves it)" in err
    arm = load(out, m2=2.5)
    assert arm.compiled and arm.n == 3 and arm.joint_types == ("revolute", "revolute", "prismatic")
    assert arm.named_params() == {"m2": 2.5}
    for check in verify.pinocchio_checks(arm, samples=30, seed=11):
        assert check.passed, check
    texts = {p.name: p.read_bytes() for p in out.rglob("*") if p.suffix in (".py", ".c", ".h", ".tex")}
    times = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    # derived again unchanged: nothing is written and nothing compiled, the extension included
    for extra in ([], ["--no-compile"]):
        assert main(["derive", str(description), "--out", str(out), *extra]) == 0
        assert "is up to date (compiled); nothing written" in capsys.readouterr().err
        assert {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()} == times
    assert main(["derive", str(description), "--out", str(out), "--check"]) == 0  # the extension is not compared
    changed = tmp_path / "changed.toml"
    changed.write_text(USER_ARM.replace("mass = 0.5\n", "mass = 0.75\n"))
    assert main(["derive", str(changed), "--out", str(out), "--no-compile"]) == 0  # a change replaces DIR whole
    assert "not compiled (--no-compile)" in capsys.readouterr().err
    assert not list(out.glob("_fast_mine*"))
    assert main(["derive", str(description), "--out", str(out), "--no-compile"]) == 0
    again = {p.name: p.read_bytes() for p in out.rglob("*") if p.suffix in (".py", ".c", ".h", ".tex")}
    assert again == texts
    assert main(["derive", str(description), "--out", str(out), "--check"]) == 0
    # unchanged, but without its extension: the same tree is written again with the extension compiled into it
    capsys.readouterr()
    assert main(["derive", str(description), "--out", str(out)]) == 0
    assert "compiled _fast_mine" in capsys.readouterr().err and list(out.glob("_fast_mine*"))
    assert {p.name: p.read_bytes() for p in out.rglob("*") if p.suffix in (".py", ".c", ".h", ".tex")} == texts
    import pickle

    restored = pickle.loads(pickle.dumps(arm))
    assert restored == arm and restored.named_params() == {"m2": 2.5}
    (out / "mine_numpy.py").write_text((out / "mine_numpy.py").read_text().replace("def fk(", "def fk_edited("))
    assert main(["derive", str(description), "--out", str(out), "--check"]) == 1
    assert "is stale" in capsys.readouterr().err
    with pytest.raises(GeneratedCodeError, match="mine_numpy.py: changed since it was derived"):
        load(out)  # an edited module is not the derived arm: refused, not run


def test_models_that_cannot_move_are_refused(tmp_path, capsys):
    """A joint that moves nothing: refused by the derivation (numbers) or when the arm is built (parameters)."""
    frozen = USER_ARM.replace('name = "mine"', 'name = "frozen"')
    numeric = tmp_path / "numeric.toml"
    numeric.write_text(frozen.replace("mass = 0.5\n", "mass = 0.0\n"))
    assert main(["derive", str(numeric), "--out", str(tmp_path / "numeric")]) == 2
    err = capsys.readouterr().err
    assert "the mass matrix is singular for every q" in err and "joint 3" in err and len(error_lines(err)) == 1
    named = tmp_path / "named.toml"
    named.write_text(frozen.replace("mass = 0.5\n", 'mass = { symbol = "m3", value = 0.5 }\n'))
    out = tmp_path / "named"
    assert main(["derive", str(named), "--out", str(out), "--no-compile"]) == 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        assert load(out).n == 3
        with pytest.raises(InvalidModelError, match="not positive definite"):
            load(out, m3=0.0)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (('name = "mine"', 'name = "Mine!"'), "name: 'Mine!' must be a lower-case identifier"),
        (('convention = "modified"', 'convention = "craig"'), "convention: 'craig'; allowed"),
        (('convention = "modified"', 'convention = "modified"\nmethod = "kane"'), "method: 'kane'; allowed"),
        (
            ('convention = "modified"', 'convention = "modified"\ninertia_check = "none"'),
            "inertia_check: 'none'; allowed: \"physical\"",
        ),
        (("d = 0.3", "d = 'x'"), "joint[1].d: expected a number, got str"),
        (("d = 0.3", "d = nan"), "joint[1].d: nan is not finite"),
        (("d = 0.3", "d = 1e300"), "outside the supported magnitudes"),
        (("d = 0.3", "dd = 0.3"), "joint[1].dd: unknown key; allowed"),
        (("mass = 2.0", "mass = -2.0"), "joint[1].mass: -2.0 must be >= 0"),
        (("xx = 0.02, yy = 0.02", "xx = -0.02, yy = 0.02"), "joint[1].inertia.xx: -0.02 must be >= 0 (kg m^2)"),
        (('symbol = "m2"', 'symbol = "q1"'), "symbol 'q1' is a name the derivation generates"),
        (('symbol = "m2"', 'symbol = "__import__"'), "symbol '__import__' is not allowed"),
        (("xx = 0.02, yy = 0.02, zz = 0.01", "xx = 0.02, yy = 0.02, zz = 0.05"), "triangle inequality"),
        (
            ("xx = 0.02, yy = 0.02, zz = 0.01", "xx = 0.02, yy = 0.02, zz = 0.01, xy = 0.5"),
            "not positive semi-definite",
        ),
        (("limits = [0.0, 0.4]", "limits = [0.4, 0.0]"), "lower 0.4 must be below upper 0.0"),
        (('type = "prismatic"', 'type = "spherical"'), "joint[3].type: 'spherical'; allowed"),
        (("alpha = { deg = 90 }", "alpha = { deg = 90, value = 1 }"), "give value (SI) or deg, not both"),
        (("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, -9.81]"), "gravity: must be a list of 3 numbers"),
        (("[[joint]]\nd = 0.3", "[[joint]\nd = 0.3"), "not valid TOML"),
        (("gravity = [0.0, 0.0, -9.81]", 'gravity = [0.0, 0.0, -9.81]\nbase = "x"'), "base: must be a table"),
        (("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, 0.0, -9.81]\nbase = { xyz = [0, 0] }"), "base.xyz: must be"),
        (("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, 0.0, -9.81]\ntool = { rpy = [0, 0, nan] }"), "tool.rpy[2]"),
        (("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, 0.0, -9.81]\ntool = { xyz = [1, 2, 3], z = 1 }"), "tool:"),
    ],
)
def test_malformed_descriptions_name_the_file_and_key(tmp_path, change, message):
    path = tmp_path / "arm.toml"
    old, new = change
    assert old in USER_ARM
    path.write_text(USER_ARM.replace(old, new, 1))
    with pytest.raises(DescriptionError) as err:
        load_description(path)
    assert str(err.value).startswith(f"{path}: ") and message in str(err.value), str(err.value)


BASE_AND_TOOL = """
base = { xyz = [0.1, -0.2, 0.3], rpy = [0.4, -0.3, { deg = 30 }] }
tool = { xyz = [0.0, 0.02, 0.15], rpy = [{ deg = 90 }, 0.0, 0.25] }
"""


def _rpy(roll: float, pitch: float, yaw: float, xyz) -> np.ndarray:
    """URDF's ``Rz(yaw) Ry(pitch) Rx(roll)`` with a translation, written out here as the reference."""
    cr, sr, cp, sp_, cy, sy = (f(a) for a in (roll, pitch, yaw) for f in (np.cos, np.sin))
    out = np.eye(4)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp_], [0, 1, 0], [-sp_, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    out[:3, :3] = rz @ ry @ rx
    out[:3, 3] = xyz
    return out


def test_a_base_and_a_tool_transform_place_the_arm_in_the_world(tmp_path):
    """The arm with base B and tool T against the same arm without them: pose B P T, the Jacobian turned by B,
    and the torques of the bare arm under the gravity B^T g (frame 0's); and Pinocchio on its exported URDF."""
    bare, placed = tmp_path / "bare.toml", tmp_path / "placed.toml"
    bare.write_text(USER_ARM)
    placed.write_text(USER_ARM.replace("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, 0.0, -9.81]" + BASE_AND_TOOL))
    for path in (bare, placed):
        assert main(["derive", str(path), "--out", str(tmp_path / path.stem), "--quiet", "--no-compile"]) == 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        a, b = load(tmp_path / "bare"), load(tmp_path / "placed")
    base = _rpy(0.4, -0.3, np.pi / 6, [0.1, -0.2, 0.3])
    tool = _rpy(np.pi / 2, 0.0, 0.25, [0.0, 0.02, 0.15])
    turned = base[:3, :3].T @ np.array([0.0, 0.0, -9.81])
    gravity = tmp_path / "gravity.toml"
    gravity.write_text(USER_ARM.replace("gravity = [0.0, 0.0, -9.81]", f"gravity = {turned.tolist()}"))
    assert main(["derive", str(gravity), "--out", str(tmp_path / "gravity"), "--quiet", "--no-compile"]) == 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        g = load(tmp_path / "gravity")
    rng = np.random.default_rng(8)
    for _ in range(20):
        q = np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0, 0.4)])
        dq, ddq = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(b.pose(q), base @ a.pose(q) @ tool, atol=1e-12)
        jb, ja = b.jacobian(q), a.jacobian(q)
        np.testing.assert_allclose(jb[3:], base[:3, :3] @ ja[3:], atol=1e-12)
        # the tool point's velocity: frame 0's Jacobian turned, plus omega x (the tool offset, in the world)
        lever = base[:3, :3] @ a.pose(q)[:3, :3] @ tool[:3, 3]
        expected = base[:3, :3] @ ja[:3] - np.cross(lever, (base[:3, :3] @ ja[3:]).T).T
        np.testing.assert_allclose(jb[:3], expected, atol=1e-12)
        np.testing.assert_allclose(b.inverse_dynamics(q, dq, ddq), g.inverse_dynamics(q, dq, ddq), atol=1e-12)
        np.testing.assert_allclose(b.mass_matrix(q), a.mass_matrix(q), atol=1e-13)
    for check in verify.pinocchio_checks(b, samples=20, seed=3):
        assert check.passed, check
    # the LaTeX says so: T_base and T_tool, each entry parsed back, against the reference written out above
    tex = (tmp_path / "placed" / "latex" / "mine_equations.tex").read_text()
    for name, reference in (("base", base), ("tool", tool)):
        block = re.search(r"T_\{\\mathrm\{" + name + r"\}\} = \\begin\{bmatrix\}(.*?)\\end\{bmatrix\}", tex, re.S)
        assert block, f"no T_{name} in the LaTeX"
        entries = [[cell.strip() for cell in row.split("&")] for row in block.group(1).strip().split("\\\\")]
        parsed = np.array([[float(parse_latex(cell).evalf()) for cell in row] for row in entries])
        assert_allclose(parsed, reference, atol=1e-12)
    bare_tex = (tmp_path / "bare" / "latex" / "mine_equations.tex").read_text()
    assert "mathrm{base}" not in bare_tex and "mathrm{tool}" not in bare_tex


def test_the_lagrangian_method_is_refused_beyond_four_joints(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text('name = "four"\nmethod = "lagrange"\n' + "[[joint]]\nmass = 1.0\na = 0.3\n" * 4)
    assert load_description(path).method == "lagrange"
    path.write_text('name = "five"\nmethod = "lagrange"\n' + "[[joint]]\nmass = 1.0\na = 0.3\n" * 5)
    with pytest.raises(DescriptionError, match='method: "lagrange" grows exponentially .* allowed up to 4 joints'):
        load_description(path)


def test_too_many_joints_and_the_command_line_error(tmp_path, capsys):
    path = tmp_path / "big.toml"
    path.write_text('name = "big"\n' + "[[joint]]\nmass = 1.0\n" * 8)
    with pytest.raises(DescriptionError, match="needs 1 to 7"):
        load_description(path)
    assert main(["derive", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert len(error_lines(err)) == 1 and "needs 1 to 7 [[joint]] tables" in err and not (tmp_path / "out").exists()
    assert main(["derive", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "out")]) == 2
    assert "cannot read the description file" in capsys.readouterr().err


def test_shipped_descriptions_match_the_toolbox_tables():
    """The PUMA 560 file holds Corke's table (the Robotics Toolbox's Puma560): spot values, SI units."""
    arm = load_description(Path(__file__).resolve().parent.parent / "derive" / "library" / "puma560.toml")
    assert [float(r.a) for r in arm.dh] == [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0]
    assert [float(r.d) for r in arm.dh] == [0.67183, 0.0, 0.15005, 0.4318, 0.0, 0.0]
    assert [r.alpha for r in arm.dh] == [sp.pi / 2, 0, -sp.pi / 2, sp.pi / 2, -sp.pi / 2, 0]
    assert [float(link.mass) for link in arm.links] == [0.0, 17.4, 4.8, 0.82, 0.34, 0.09]


def test_operation_counts_of_a_small_program_are_counted_by_hand():
    """The counting conventions on a program small enough to count by hand: a product of k factors is k - 1
    multiplications, a factor -1 none, x**2 one (x**4 three), a sum of k terms k - 1 additions, a division, a sine and
    a higher power "other"."""
    from derive.program import arithmetic_count, operation_count

    a, b, c, d, e, t1, t2, t3 = sp.symbols("a b c d e t1 t2 t3")
    program = [(t1, a * b * c), (t2, t1**2 - d), (t3, sp.sin(t2) / e)]
    outputs = [t3 + 2 * a, -t1]
    # t1: 2 mul; t2: 1 mul (the square) + 1 add; t3: 1 mul, a sine, a division; t3 + 2a: 1 mul + 1 add; -t1: none
    assert arithmetic_count(program, outputs) == (5, 2, 2)
    # SymPy's count_ops over every assignment and output: 2 + 2 + 2 (a division, a sine) + 2 + 1 (a negation)
    assert operation_count(program, outputs) == 9
    # a power up to the fourth is repeated multiplication (x**4: 3); a higher one, a root or an inverse is a call
    assert arithmetic_count([(t1, a**4)], [b**5 + sp.sqrt(c) + 1 / d]) == (3, 2, 3)


def test_a_sum_takes_a_definition_only_where_it_cancels():
    """``cancelling_sum`` replaces a held term by its definition when a term cancels (U's entry ``wx wz + dw_y``
    with ``dw_y = r - wx wz``: the entry is ``r``), and keeps the held term where the expansion would cost more
    (``wx wz - dw_y`` would be ``2 wx wz - r``)."""
    from derive.link_terms import cancelling_sum
    from derive.program import Program

    a, b, r = sp.symbols("a b r")
    prog = Program()
    product = prog.let(a * b)
    dw = prog.let(r - product)
    assert cancelling_sum(prog, [product, dw]) == r
    assert cancelling_sum(prog, [product, -dw]) == product - dw
    assert cancelling_sum(prog, [product, a]) == product + a  # nothing held to expand


def test_a_scaled_atom_is_held_once_for_both_signs():
    """``Program.scaled`` holds ``c t`` (``|c| != 1``) as one temporary, which ``-c t`` reuses negated; ``-t`` and
    other expressions go through ``let`` unchanged."""
    from derive.program import Program

    t, u = sp.symbols("t u")
    prog = Program()
    held = prog.scaled(-0.4318 * t)
    assert isinstance(held, sp.Mul) and held.args[0] == -1
    assert prog.scaled(0.4318 * t) == -held
    assert prog.assignments == [(-held, 0.4318 * t)]
    assert prog.scaled(-t) == -t and prog.scaled(u) == u
    assert prog.scaled(t * u) == prog.let(t * u)
    assert len(prog.assignments) == 2


def test_puma_inverse_dynamics_costs_no_more_than_the_arm_packages():
    """The PUMA 560's generated inverse dynamics (the Robotics Toolbox's numeric parameters) in multiplications +
    additions, counted as a compiler executes the pruned program, against the ARM package's simplified Newton-Euler
    (224 + 174 = 398, the Robotics Toolbox manual's table): a change of the derivation that grows it fails here."""
    from derive.program import arithmetic_count, prune
    from derive.shipped import shipped_models

    arm = next(a for a in shipped_models() if a.name == "puma560")
    spec = next(s for s in function_specs(arm) if s.name == "inverse_dynamics")
    muls, adds, other = arithmetic_count(prune(spec.program, spec.exprs), spec.exprs)
    assert muls + adds <= 398, (muls, adds)
    # the sines and cosines of the joint angles but q1's (its rotation does not enter), and of q2 + q3: joints 2
    # and 3 are parallel, and turn as one joint through the sum of their angles
    assert other == 12


def test_puma_base_parameter_form_costs_no_more_than_500_operations():
    """The PUMA 560's inverse dynamics with its 36 base inertial parameters as inputs (no drives), counted as
    above: the issue's figure for the customised form (the regrouping is what makes it small)."""
    from derive.newton_euler import recursion
    from derive.program import arithmetic_count, prune
    from derive.regressor import base_inverse_dynamics
    from derive.shipped import shipped_models

    arm = next(a for a in shipped_models() if a.name == "puma560")
    symbols, torques = base_inverse_dynamics(arm)
    drives = {s: 0 for s in symbols if str(s)[:2] in ("Ia", "Fv", "Fc")}
    program = [(t, e.xreplace(drives)) for t, e in prune(recursion(arm).program.assignments, torques)]
    program = prune(program, torques)
    assert len(symbols) - len(drives) == 36
    muls, adds, _ = arithmetic_count(program, torques)
    assert muls + adds <= 500, (muls, adds)


# A UR5's standard D-H table and masses (the Robotics Toolbox's), with an angle offset of 10 deg added on joint 3
# and products of inertia added: joints 2, 3 and 4 are parallel, entered from joint 1, whose axis is normal to
# them, so that every term of the composite rotations (and the offset inside a composite angle) is exercised.
PARALLEL_ARM = """
name = "parallel"
convention = "standard"
gravity = [0.0, 0.0, -9.81]
[[joint]]
d = 0.089159
alpha = { deg = 90 }
mass = 3.7
com = [0.0, -0.02561, 0.00193]
inertia = { xx = 0.010267, yy = 0.010267, zz = 0.00666, xy = 0.001, yz = -0.0005 }
[[joint]]
a = -0.425
mass = 8.393
com = [0.2125, 0.0, 0.11336]
inertia = { xx = 0.2269, yy = 0.2269, zz = 0.0151, xz = 0.004 }
[[joint]]
a = -0.39225
theta = { deg = 10 }
mass = 2.275
com = [0.15, 0.0, 0.0265]
inertia = { xx = 0.0494, yy = 0.0494, zz = 0.004095, xy = -0.002 }
[[joint]]
d = 0.10915
alpha = { deg = 90 }
mass = 1.219
com = [0.0, -0.0018, 0.01634]
inertia = { xx = 0.1111, yy = 0.1111, zz = 0.21942, yz = 0.003 }
[[joint]]
d = 0.09465
alpha = { deg = -90 }
mass = 1.219
com = [0.0, 0.0018, 0.01634]
inertia = { xx = 0.1111, yy = 0.1111, zz = 0.21942 }
[[joint]]
d = 0.0823
mass = 0.1879
com = [0.0, 0.0, -0.001159]
inertia = { xx = 0.017136, yy = 0.017136, zz = 0.033822 }
"""


def test_parallel_joints_turn_as_one_and_pinocchio_agrees(tmp_path):
    """Three parallel joints after a normal one: the recursion rotates through sin/cos of the sum of their angles
    (and of its partial sums), and the arm it generates agrees with Pinocchio built from its URDF."""
    description = tmp_path / "parallel.toml"
    description.write_text(PARALLEL_ARM)
    arm = load_description(description)
    spec = next(s for s in function_specs(arm) if s.name == "inverse_dynamics")
    trig = {e.args[0] for _, e in spec.program if isinstance(e, (sp.sin, sp.cos))}
    q2, q3, q4 = arm.q[1:4]
    assert {q2 + q3 + sp.pi / 18, q2 + q3 + q4 + sp.pi / 18, q3 + q4 + sp.pi / 18} <= trig, trig
    out = tmp_path / "out"
    assert main(["derive", str(description), "--out", str(out), "--no-compile"]) == 0
    with pytest.warns(RuntimeWarning, match="compiled extension of parallel is not available"):
        arm = load(out)
    for check in verify.pinocchio_checks(arm, samples=30, seed=12):
        assert check.passed, check
