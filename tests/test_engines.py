"""The arm exported to URDF and MJCF, loaded in Pinocchio and MuJoCo, agrees with twor-sym."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from conftest import random_parameters
from numpy.testing import assert_allclose

from twor_sym import TwoR, export_mjcf, export_urdf, verify
from twor_sym.cli import main

pytestmark = pytest.mark.usefixtures("runtime_path")  # every test on the compiled and the NumPy path

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip package 'pin') is a test dependency")
mujoco = pytest.importorskip("mujoco", reason="MuJoCo is a test dependency")


def _arms():
    rng = np.random.default_rng(55)
    return [TwoR(), TwoR(**random_parameters(rng)), TwoR(**random_parameters(rng))]


def test_exports_are_well_formed_xml_with_the_model_inertias():
    arm = TwoR(l1=0.8, l2=0.6, m1=3.0, m2=2.0, lc1=0.3, lc2=0.25, I1=0.05, I2=0.02, g=9.81)
    urdf = ET.fromstring(export_urdf(arm))
    links = {link.get("name"): link for link in urdf.iter("link")}
    inertial = links["link2"].find("inertial")
    assert float(inertial.find("mass").get("value")) == 2.0
    assert inertial.find("origin").get("xyz") == "0.25 0 0"
    assert float(inertial.find("inertia").get("izz")) == 0.02
    assert [j.find("axis").get("xyz") for j in urdf.iter("joint") if j.get("type") == "revolute"] == ["0 0 1"] * 2
    mjcf = ET.fromstring(export_mjcf(arm))
    assert mjcf.find("option").get("gravity") == "0 -9.81 0"
    body = mjcf.find(".//body[@name='link2']")
    assert body.get("pos") == "0.8 0 0"
    # fullinertia xx yy zz xy xz yz: the planar link's Izz, with the 1e-10 floor MuJoCo needs
    assert float(body.find("inertial").get("fullinertia").split()[2]) == pytest.approx(0.02, abs=2e-10)
    # the picture: each link a capsule from its joint to the next one (the tool frame for the last)
    capsules = [(b.get("name"), g.get("fromto")) for b in mjcf.iter("body") for g in b.findall("geom")]
    assert capsules == [("link1", "0 0 0 0.8 0 0"), ("link2", "0 0 0 0.6 0 0")]


@pytest.mark.parametrize("arm", _arms(), ids=["paper", "random1", "random2"])
def test_pinocchio_from_urdf_agrees(arm):
    for check in verify.pinocchio_checks(arm, samples=60, seed=1):
        assert check.passed, check
        assert (check.engine, check.detail) == ("Pinocchio", "60 random states, seed 1")


@pytest.mark.parametrize("arm", _arms(), ids=["paper", "random1", "random2"])
def test_mujoco_from_mjcf_agrees(arm):
    states = verify.mujoco_checks(arm, samples=60, seed=2)
    paths = verify.trajectory_checks(arm)
    for check in [*states, verify.simulation_check(arm), *paths]:
        assert check.passed, check
        assert check.engine == "MuJoCo"
    assert {c.detail for c in states} == {"60 random states, seed 2"}
    # the paper's four trajectories, each sampled every millisecond over its second
    assert len(paths) == 4 and {c.detail for c in paths} == {"1001 samples over 1 s"}


def test_point_masses_load_in_both_engines_and_the_inertia_floor_is_negligible():
    arm = TwoR()  # I1 = I2 = 0
    model = verify.pinocchio_model(arm)
    assert_allclose(model.inertias[2].inertia, np.zeros((3, 3)), atol=0)
    mj = verify.mujoco_model(arm)
    assert mj.body_inertia[1:, 2].min() == pytest.approx(1e-10)
    data = mujoco.MjData(mj)
    data.qpos[:] = [0.4, -1.1]
    mujoco.mj_forward(mj, data)
    m = np.zeros((2, 2))
    mujoco.mj_fullM(mj, data, m)
    # the floor adds 1e-10 kg m^2 per link: the mass matrix moves by at most 2e-10 kg m^2
    assert np.abs(m - arm.mass_matrix([0.4, -1.1])).max() <= 2.5e-10


def test_the_comparison_detects_a_wrong_model():
    """A 1e-6 relative error in one mass is seen by the Pinocchio pipeline (the checks can fail)."""
    arm, wrong = TwoR(), TwoR(m2=16.92 * (1 + 1e-6))
    model = verify.pinocchio_model(wrong)
    data = model.createData()
    q, dq, ddq = np.array([0.3, 0.7]), np.array([1.0, -2.0]), np.array([3.0, 1.0])
    err = verify._relative(arm.inverse_dynamics(q, dq, ddq), pin.rnea(model, data, q, dq, ddq))
    assert err > 100 * verify.PINOCCHIO_TOL
    assert not verify.Check("x", "y", err, verify.PINOCCHIO_TOL).passed


def test_export_command(tmp_path, capsys):
    assert main(["export", "--format", "urdf"]) == 0
    assert capsys.readouterr().out.startswith('<?xml version="1.0"?>')
    target = tmp_path / "arm.xml"
    assert main(["export", "--format", "mjcf", "-o", str(target), "--m2", "3.5"]) == 0
    assert 'mass="3.5"' in target.read_text()
    assert main(["export", "--format", "mjcf", "--l1", "-1"]) == 2
    assert "l1 = -1.0 must be positive" in capsys.readouterr().err
    # an export of ours is replaced; a file that is not one is refused, untouched, before any work
    assert main(["export", "--format", "urdf", "-o", str(target)]) == 0 and "<robot" in target.read_text()
    mine = tmp_path / "notes.xml"
    mine.write_text("<notes>mine</notes>")
    capsys.readouterr()
    assert main(["export", "--format", "urdf", "-o", str(mine)]) == 2
    assert "exists and twor-sym did not write it" in capsys.readouterr().err
    assert mine.read_text() == "<notes>mine</notes>"


def test_verify_refuses_to_replace_a_file_it_did_not_write(tmp_path, capsys):
    mine = tmp_path / "table.md"
    mine.write_text("# my notes\n")
    assert main(["verify", "--samples", "5", "-o", str(mine)]) == 2
    assert "exists and twor-sym did not write it" in capsys.readouterr().err
    assert mine.read_text() == "# my notes\n"
    ours = tmp_path / "v.md"
    assert main(["verify", "--samples", "5", "-o", str(ours)]) == 0
    assert main(["verify", "--samples", "5", "--l1", "0.8", "-o", str(ours)]) == 0  # its own table: replaced
    assert "l1 = 0.8" in ours.read_text()


def test_verify_command_prints_its_table(capsys, tmp_path):
    assert main(["verify", "--samples", "20", "--l1", "0.7", "--I2", "0.3", "-o", str(tmp_path / "v.md")]) == 0
    out = capsys.readouterr().out
    assert "| inverse dynamics (rnea) | Pinocchio |" in out and "| mass matrix (mj_fullM) | MuJoCo |" in out
    assert "16 of 16 checks passed." in out
    assert (tmp_path / "v.md").read_text().strip() == out.strip()
    # the fall starts where it says, and the paper's four motions are named
    assert "| passive simulation, 2 s from rest at q = (0, 0) | MuJoCo |" in out
    for motion in (
        "Section 5.1 trajectory, elbow up",
        "Section 5.1 trajectory, elbow down",
        "Appendix trajectory, elbow up",
    ):
        assert f"| torques along the paper's {motion} | MuJoCo |" in out, motion


def test_the_passive_fall_starts_from_the_posture_given():
    """From q0 = (0.3, 0.2) the fall differs from the one from rest: both engines start where the check says."""
    arm = TwoR()
    check = verify.simulation_check(arm, duration=0.3, q0=[0.3, 0.2])
    assert check.name == "passive simulation, 0.3 s from rest at q = (0.3, 0.2)" and check.passed
    fall = verify._mujoco_passive(arm, np.array([0.3, 0.2]), 0.3, 5e-4, 0.01)
    rest = verify._mujoco_passive(arm, np.zeros(2), 0.3, 5e-4, 0.01)
    assert_allclose(fall[0], [0.3, 0.2], atol=1e-12)
    assert np.abs(fall - rest).max() > 0.1


def test_the_exported_quaternions_are_scipys_for_rotations_of_every_kind():
    """MJCF takes orientations as quaternions (w, x, y, z); ``_quat`` against SciPy's conversion (sign-free: q and -q
    are one rotation; ours has w >= 0), on random rotations and near and at half turns about each axis and diagonal,
    to rounding: a component taken as the square root of a cancellation would lose half its digits there."""
    from scipy.spatial.transform import Rotation

    from twor_sym.export import _quat

    rng = np.random.default_rng(7)
    rotations = list(Rotation.random(200, random_state=rng).as_matrix())
    for axis in ([1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [0, 1, -1], [1, -1, 1]):
        for angle in (np.pi, np.pi - 1e-3, -np.pi / 2, 2.5):
            rotations.append(Rotation.from_rotvec(angle * np.array(axis) / np.linalg.norm(axis)).as_matrix())
    for rot in rotations:
        x, y, z, w = Rotation.from_matrix(rot).as_quat()
        ours = np.array(_quat(rot))
        reference = np.array([w, x, y, z])
        assert ours[0] >= 0 and min(np.abs(ours - reference).max(), np.abs(ours + reference).max()) < 1e-14, rot


def test_the_verify_table_names_the_arm_its_parameters_and_every_check():
    checks = [
        verify.Check("mass matrix (crba)", "Pinocchio", 1.5e-15, 1e-10, "m"),
        verify.Check("x", "MuJoCo", 2.0, 1.0),
    ]
    text = verify.format_table(TwoR(m1=2.5), checks)
    assert text.startswith(
        "twor-sym verify: twor, l1 = 1, l2 = 1, m1 = 2.5, m2 = 16.92, lc1 = 1, lc2 = 1, I1 = 0, I2 = 0, g = 9.81\n"
    )
    assert (
        "| mass matrix (crba) | Pinocchio | 1.50e-15 | 1.0e-10 | pass |" in text and "| x | MuJoCo | 2.00e+00 |" in text
    )
    assert "1 of 2 checks passed." in text and text.endswith("in rad.") and not text.startswith("\n")


def test_the_package_exports_load_lazily_and_an_unknown_name_is_an_attribute_error():
    import importlib

    import twor_sym

    for name in ("simulate", "export_mjcf", "load", "TwoR", "ConvergenceError"):
        module = importlib.import_module(twor_sym._EXPORTS[name])
        assert twor_sym.__getattr__(name) is getattr(module, name)
    assert twor_sym.__getattr__("models") is importlib.import_module("twor_sym.models")
    with pytest.raises(AttributeError, match="module 'twor_sym' has no attribute 'no_such_name'"):
        twor_sym.no_such_name  # noqa: B018


def test_a_missing_engine_is_named_with_its_pip_package(monkeypatch):
    """Without Pinocchio or MuJoCo, the models say which pip package to install (Pinocchio's is 'pin')."""
    import sys

    arm = TwoR()
    for module, package, build in (
        ("pinocchio", "pin", verify.pinocchio_model),
        ("mujoco", "mujoco", verify.mujoco_model),
    ):
        with monkeypatch.context() as patched:
            patched.setitem(sys.modules, module, None)
            with pytest.raises(ImportError) as info:
                build(arm)
        assert (
            str(info.value)
            == f"twor-sym verify needs {module} (pip package '{package}'): pip install 'twor-sym[verify]'"
        )


def test_mujoco_tolerance_follows_what_the_mjcf_export_changed(tmp_path):
    """A 2-joint arm of 0.1 kg links (MuJoCo 3.5e-9 to 3.8e-8 against a fixed 1e-9 before): the MJCF's inertia
    floor (1e-10 added to every principal moment) moves its dynamics by more than the fixed tolerance, and the
    tolerance now carries the bound of that change; the bound stays small enough that a real error shows."""
    from twor_sym.cli import main as cli_main
    from twor_sym.export import MJCF_MIN_INERTIA
    from twor_sym.models import load

    light = """
name = "light"

[[joint]]
a = 0.3
mass = 0.1
com = [-0.15, 0.0, 0.0]
inertia = { xx = 0.0001, yy = 0.0008, zz = 0.0008 }

[[joint]]
a = 0.25
alpha = { deg = 90 }
mass = 0.1
com = [-0.12, 0.01, 0.0]
inertia = { xx = 0.0001, yy = 0.0005, zz = 0.0005 }
"""
    (tmp_path / "light.toml").write_text(light)
    assert cli_main(["derive", str(tmp_path / "light.toml"), "--out", str(tmp_path / "light"), "--quiet"]) == 0
    arm = load(tmp_path / "light")
    checks = verify.mujoco_checks(arm, samples=60, seed=4)
    assert all(c.passed for c in checks), checks
    by_name = {c.name: c for c in checks}
    tau, mass = by_name["inverse dynamics (mj_inverse)"], by_name["mass matrix (mj_fullM)"]
    assert verify.MUJOCO_TOL < mass.tolerance < 1e-6 and verify.MUJOCO_TOL < tau.tolerance < 1e-5
    # the bound covers the change it stands for: the exact mass-matrix change of the floor, d * sum J_w^T J_w
    q, dq, ddq, _ = verify.random_states(arm, 60, 4)
    bound_m, _ = verify.mjcf_change_bound(arm, q, dq, ddq)
    assert bound_m >= arm.n * MJCF_MIN_INERTIA
