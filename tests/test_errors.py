"""Bad input gets a clear error naming the problem and the allowed range."""

import numpy as np
import pytest

from twor_sym import (
    InputShapeError,
    InvalidModelError,
    NonFiniteInputError,
    TwoR,
    UnreachableTargetError,
    simulate,
)

pytestmark = pytest.mark.usefixtures("runtime_path")  # every test on the compiled and the NumPy path


def test_unreachable_target_names_distance_and_annulus(paper_arm):
    with pytest.raises(
        UnreachableTargetError,
        match=r"target \(3\.1, 0\.2\) is out of reach: distance 3\.10644 m, "
        r"reachable 0 m <= r <= 2 m",
    ):
        paper_arm.ik([3.1, 0.2])
    with pytest.raises(UnreachableTargetError, match=r"reachable 0\.6 m <= r <= 1\.4 m"):
        TwoR(l1=1.0, l2=0.4).ik([0.1, 0.0])


def test_unknown_elbow(paper_arm):
    with pytest.raises(ValueError, match=r"unknown elbow 'left'; allowed: 'up' .* 'down'"):
        paper_arm.ik([1.0, 1.0], "left")


@pytest.mark.parametrize("bad", [[1.0, 2.0, 3.0], 1.0, np.zeros((2, 3))])
def test_wrong_shape(paper_arm, bad):
    with pytest.raises(InputShapeError, match=r"q must have shape \(\.\.\., 2\)"):
        paper_arm.fk(bad)


def test_mismatched_batch_shapes(paper_arm):
    with pytest.raises(InputShapeError, match="do not broadcast: q \\(3, 2\\), dq \\(4, 2\\)"):
        paper_arm.coriolis(np.zeros((3, 2)), np.zeros((4, 2)))


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_nan_and_inf_inputs(paper_arm, value):
    with pytest.raises(NonFiniteInputError, match=r"dq contains NaN or inf at index \(1,\)"):
        paper_arm.inverse_dynamics([0.0, 0.0], [0.0, value], [0.0, 0.0])


def test_wrong_types(paper_arm):
    with pytest.raises(TypeError, match="q must hold real numbers"):
        paper_arm.fk(["a", "b"])
    with pytest.raises(TypeError, match="q must hold real numbers"):
        paper_arm.fk([1j, 0])
    with pytest.raises(TypeError, match="parameter l1 must be a real number"):
        TwoR(l1="1")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"l1": 0.0}, r"l1 = 0\.0 must be positive"),
        ({"l2": -1.0}, r"l2 = -1\.0 must be positive"),
        ({"m1": 0.0}, r"m1 = 0\.0 must be positive"),
        ({"m2": -3.0}, r"m2 = -3\.0 must be positive"),
        ({"I1": -0.1}, r"I1 = -0\.1 must be non-negative"),
        ({"g": np.nan}, r"g = nan is not finite"),
        ({"lc2": np.inf}, r"lc2 = inf is not finite"),
    ],
)
def test_invalid_model(kwargs, message):
    with pytest.raises(InvalidModelError, match=message):
        TwoR(**kwargs)


def test_simulation_arguments(paper_arm):
    with pytest.raises(ValueError, match="unknown method 'euler'"):
        simulate(paper_arm, [0, 0], method="euler")
    with pytest.raises(ValueError, match="duration = -1.0 must be a finite number > 0"):
        simulate(paper_arm, [0, 0], duration=-1.0)
    with pytest.raises(NonFiniteInputError, match=r"torque\(t, q, dq\) contains NaN"):
        simulate(paper_arm, [0, 0], torque=lambda t, q, dq: [np.nan, 0.0], duration=0.1)
