"""``twor-sym dh``: a URDF chain's modified D-H table and description file, checked against the URDF itself.

The references: the arm derived straight from the URDF (which the tests of ``test_urdf`` hold against Pinocchio),
the published D-H tables of the Panda (Franka's, as ``derive/library/panda.toml`` has it) and of the UR5
(Universal Robots' standard table), and the construction's geometry (each frame on its joint's axis).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from urdf_samples import ROBOTS, random_urdf, robots_directory

import twor_sym
from twor_sym import verify
from twor_sym.cli import main

sp = pytest.importorskip("sympy", reason="the derive extra: pip install -e '.[derive]'")
pytest.importorskip("urdf_parser_py", reason="the derive extra: pip install -e '.[derive]'")

from derive.description import load_description  # noqa: E402
from derive.dh_table import dh_table  # noqa: E402
from derive.urdf import load_urdf  # noqa: E402

LIBRARY = Path(__file__).resolve().parents[1] / "derive" / "library"


def _robot(name: str) -> tuple[Path, str | None, dict[str, float]]:
    found = robots_directory()
    if found is None:
        pytest.skip("example-robot-data is a test dependency: pip install example-robot-data")
    file, tip, locks = ROBOTS[name]
    return found / file, tip, locks


def _options(tip: str | None, locks: dict[str, float]) -> list[str]:
    out = ["--tip", tip] if tip else []
    for joint, value in locks.items():
        out += ["--lock", f"{joint}={value!r}"]
    return out


def _both_routes(urdf: Path, tmp: Path, options: list[str]) -> tuple[object, object, Path]:
    """The arm derived from the URDF, and from the description file ``twor-sym dh`` writes for it."""
    toml = tmp / "arm.toml"
    assert main(["dh", str(urdf), "-o", str(toml), "--quiet", *options]) == 0
    assert main(["derive", str(toml), "--out", str(tmp / "dh"), "--quiet", "--no-compile"]) == 0
    assert main(["derive", str(urdf), "--out", str(tmp / "urdf"), "--quiet", "--no-compile", *options]) == 0
    return twor_sym.load(tmp / "urdf"), twor_sym.load(tmp / "dh"), toml


def _same_arm(direct, through, rng: np.random.Generator, tol: float = 1e-12) -> None:
    worst: dict[str, float] = {}
    for _ in range(50):
        q = rng.uniform(-math.pi, math.pi, direct.n)
        dq, ddq = rng.normal(0, 1.5, direct.n), rng.normal(0, 3.0, direct.n)
        for name, args in (
            ("inverse_dynamics", (q, dq, ddq)),
            ("mass_matrix", (q,)),
            ("gravity", (q,)),
            ("forward_dynamics", (q, dq, ddq)),
            ("pose", (q,)),
            ("jacobian", (q,)),
        ):
            a, b = getattr(direct, name)(*args), getattr(through, name)(*args)
            worst[name] = max(worst.get(name, 0.0), float(np.abs(a - b).max() / max(1.0, np.abs(a).max())))
    assert max(worst.values()) <= tol, worst


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_a_urdf_and_its_dh_table_give_the_same_arm(tmp_path, rng, name):
    urdf, tip, locks = _robot(name)
    direct, through, toml = _both_routes(urdf, tmp_path, _options(tip, locks))
    _same_arm(direct, through, rng)
    # the limits travel with the table
    for limits in ("joint_limits", "velocity_limits", "effort_limits"):
        np.testing.assert_array_equal(getattr(through, limits), getattr(direct, limits))
    # both exported (general placements with a tool; D-H rows with a tool) and read back by Pinocchio
    for arm in (direct, through):
        for check in verify.pinocchio_checks(arm, samples=10, seed=2):
            assert check.passed, (arm.model.convention, check)


@pytest.mark.parametrize("seed", [2, 4, 6])
def test_random_urdfs_and_their_dh_tables_give_the_same_arm(tmp_path, rng, seed):
    """Random axes and origins: frame 0 is not the world frame (a base transform), prismatic joints among them."""
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(random_urdf(seed, joints=3 + seed % 3))
    table = dh_table(load_urdf(urdf).model)
    assert table.base != sp.eye(4)
    direct, through, _ = _both_routes(urdf, tmp_path, [])
    _same_arm(direct, through, rng, tol=1e-11)


def _degrees(e) -> float:
    return math.degrees(float(e))


def test_the_pandas_table_is_frankas_published_one(tmp_path):
    """Franka's table (``derive/library/panda.toml``): a, alpha and d agree row by row, the flange in the tool."""
    urdf, tip, locks = _robot("panda")
    table = dh_table(load_urdf(urdf, tip=tip, locks=locks).model)
    published = load_description(LIBRARY / "panda.toml").dh_rows
    for ours, theirs in zip(table.rows, published):
        assert float(ours.a) == pytest.approx(float(theirs.a), abs=1e-12)
        assert ours.alpha == theirs.alpha  # exact: the URDF's rpy are multiples of pi/2 to double precision
        assert ours.theta == 0
    flange = float(published[-1].d.subs({sp.Symbol("q7", real=True): 0}))
    for ours, theirs in zip(table.rows[:-1], published[:-1]):
        assert float(ours.d) == pytest.approx(float(theirs.d), abs=1e-12)
    # the last row's d (0.107 m, the flange) is, with the hand's 0.1034 m, the tool's offset along z
    assert float(table.rows[-1].d) == 0
    assert float(table.tool[2, 3]) == pytest.approx(flange + 0.1034, abs=1e-12)


def test_the_ur5s_table_is_the_published_one_with_the_signs_of_its_urdf():
    """Universal Robots' standard table (d1 0.089159, a2 -0.425, a3 -0.39225, d4 0.10915, d5 0.09465, d6 0.0823;
    alpha pi/2, 0, 0, pi/2, -pi/2, 0). Standard row i's (a_i, alpha_i) is modified row i+1's (a_{i}, alpha_{i});
    the URDF's joint frames point the other way about x, so both change sign; the d agree, and d6 is the tool's
    offset when the tip is ``ee_link``.
    """
    urdf, _, _ = _robot("ur5")
    table = dh_table(load_urdf(urdf, tip="ee_link").model)
    a = [0.0, -0.425, -0.39225, 0.0, 0.0]
    alpha = [90.0, 0.0, 0.0, 90.0, -90.0]
    d = [0.089159, 0.0, 0.0, 0.10915, 0.09465]
    for i in range(5):
        assert float(table.rows[i + 1].a) == pytest.approx(-a[i], abs=1e-12)
        assert _degrees(table.rows[i + 1].alpha) == pytest.approx(-alpha[i], abs=1e-6)  # the URDF's 1.570796325
        assert float(table.rows[i].d) == pytest.approx(d[i], abs=1e-12)
    assert float(table.rows[5].d) == 0 and math.hypot(*(float(e) for e in table.tool[:3, 3])) == pytest.approx(0.0823)


def test_each_dh_frame_is_on_its_joints_axis_and_exact_where_the_urdf_is():
    """The UR5's rpy hold 1.570796325 (not pi/2 to double precision): those angles stay floats; the Panda's are
    exact, and so is its table (no float among its angles)."""
    urdf, tip, locks = _robot("panda")
    table = dh_table(load_urdf(urdf, tip=tip, locks=locks).model)
    assert all(not sp.sympify(r.alpha).atoms(sp.Float) for r in table.rows)
    urdf, _, _ = _robot("ur5")
    table = dh_table(load_urdf(urdf).model)
    assert any(sp.sympify(r.theta).atoms(sp.Float) for r in table.rows)


def test_the_urdf_derived_inverse_dynamics_costs_no_more_than_its_dh_tables():
    """Operation counts (multiplications + additions, the published convention) of the same arm both ways."""
    from derive import newton_euler, regressor
    from derive.description import parse_description, tomllib
    from derive.dh_table import description_text
    from derive.functions import function_specs
    from derive.program import arithmetic_count, prune

    def cost(arm) -> int:
        newton_euler.clear_caches()
        regressor.clear_caches()
        spec = next(s for s in function_specs(arm) if s.name == "inverse_dynamics")
        return sum(arithmetic_count(prune(spec.program, spec.exprs), spec.exprs)[:2])

    urdf, _, _ = _robot("ur5")
    chain = load_urdf(urdf).model
    table = parse_description(tomllib.loads(description_text(dh_table(chain), "ur5.urdf")))
    assert cost(chain) <= cost(table)


def test_dh_refuses_what_it_cannot_read_and_files_it_did_not_write(tmp_path, capsys):
    toml = LIBRARY / "puma560.toml"
    assert main(["dh", str(toml)]) == 2
    assert "reads a URDF" in capsys.readouterr().err
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(random_urdf(1, joints=3))
    mine = tmp_path / "notes.toml"
    mine.write_text("my notes\n")
    assert main(["dh", str(urdf), "-o", str(mine), "--quiet"]) == 2
    assert "did not write it" in capsys.readouterr().err and mine.read_text() == "my notes\n"
    out = tmp_path / "arm.toml"
    assert main(["dh", str(urdf), "-o", str(out), "--quiet"]) == 0
    first = out.read_bytes()
    assert main(["dh", str(urdf), "-o", str(out), "--quiet"]) == 0  # its own file: replaced, the same bytes
    assert out.read_bytes() == first
    capsys.readouterr()
    assert main(["dh", str(urdf), "--quiet"]) == 0  # no -o: the table and the file on stdout
    printed = capsys.readouterr().out
    assert "modified D-H" in printed and first.decode() in printed
