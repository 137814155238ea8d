"""Velocity and effort limits: from the description file to the generated metadata, the URDF and the planner."""

import math

import numpy as np
import pytest

from derive.description import DescriptionError, parse_description
from twor_sym.cli import main
from twor_sym.models import load
from twor_sym.plan import plan_motion

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip package 'pin') is a test dependency")

LIMITED = """
name = "limited"
gravity = [0.0, -9.81, 0.0]

[[joint]]
a = 0.5
mass = 2.0
com = [-0.25, 0.0, 0.0]
inertia = { xx = 0.01, yy = 0.05, zz = 0.05 }
velocity_limit = 6.0
effort_limit = 14.0

[[joint]]
a = 0.4
mass = 1.0
com = [-0.2, 0.0, 0.0]
inertia = { xx = 0.005, yy = 0.02, zz = 0.02 }
effort_limit = 40.0
"""


@pytest.fixture(scope="module")
def limited(tmp_path_factory):
    root = tmp_path_factory.mktemp("limited")
    (root / "arm.toml").write_text(LIMITED)
    assert main(["derive", str(root / "arm.toml"), "--out", str(root / "out"), "--no-compile", "--quiet"]) == 0
    with pytest.warns(RuntimeWarning, match="not available"):
        return load(root / "out")


def test_the_limits_reach_the_generated_arm(limited):
    assert limited.velocity_limits.tolist() == [6.0, math.inf]
    assert limited.effort_limits.tolist() == [14.0, 40.0]
    with pytest.raises(ValueError, match="read-only"):
        limited.effort_limits[0] = 1.0


@pytest.mark.parametrize(
    ("value", "message"),
    [(0.0, "must be > 0 .N m."), (-3.0, "must be > 0"), ("x", "expected a number, got str"), (math.nan, "not finite")],
)
def test_a_limit_that_is_not_positive_is_refused_naming_its_key(value, message):
    table = {
        "name": "bad",
        "joint": [{"a": 0.5, "mass": 1.0, "com": [-0.2, 0, 0], "inertia": {"zz": 0.1, "yy": 0.1, "xx": 0.01}}],
    }
    table["joint"][0]["effort_limit"] = value
    with pytest.raises(DescriptionError, match=f"joint\\[1\\].effort_limit: .*{message}"):
        parse_description(table)


def test_pinocchio_reads_the_limits_from_the_exported_urdf(limited):
    from twor_sym.export import UNLIMITED_VELOCITY, export_urdf

    model = pin.buildModelFromXML(export_urdf(limited))
    assert model.effortLimit.tolist() == [14.0, 40.0]
    assert model.velocityLimit.tolist() == [6.0, float(UNLIMITED_VELOCITY)]


def test_the_planner_keeps_the_descriptions_limits_by_default(limited):
    """A fast move whose least-effort torques exceed joint 1's 14 N m: by default the plan holds the limit."""
    q0, qf = np.array([-0.3, 0.2]), np.array([0.9, 1.0])
    free = plan_motion(limited, q0, qf, duration=0.6, objective="effort", tau_max=math.inf, dq_max=math.inf)
    assert free.tau_max is None and np.abs(free.tau[:, 0]).max() > 14.0 * 1.05  # the limit would bind
    held = plan_motion(limited, q0, qf, duration=0.6, objective="effort")
    assert held.tau_max == (14.0, 40.0) and held.dq_max == (6.0, math.inf)
    assert np.abs(held.tau[:, 0]).max() <= 14.0 * (1 + 1e-6)
    # the torques the plan reports are the arm's own on its motion (an independent evaluation)
    from twor_sym.plan.certify import certify

    cert = certify(held)  # the limits it checks are the plan's own, the description's
    assert cert.within_limits and cert.failures() == [] and cert.resimulation_error < 1e-6
    assert not certify(free, tau_max=held.tau_max).within_limits  # and it would catch the free plan's overshoot
    from dataclasses import replace

    # by default the certificate checks the limits a plan records, not only those it is given
    assert not certify(replace(free, tau_max=held.tau_max)).within_limits
    assert held.cost > free.cost  # holding a limit costs effort
