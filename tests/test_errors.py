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


def test_an_unknown_parameter_is_named_with_the_arms_parameters():
    from twor_sym import models
    from twor_sym.arm import SerialArm

    with pytest.raises(TypeError, match=r"^twor has no parameter 'l3'; allowed: l1, l2, m1, m2, lc1, lc2, I1, I2, g$"):
        SerialArm(TwoR().model, l3=1.0)
    with pytest.raises(
        TypeError, match=r"^puma560 has no parameter 'a2'; allowed: none: every number of this arm is fixed$"
    ):
        SerialArm(models.puma560().model, a2=0.4)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"l1": "1"}, r"^parameter l1 must be a real number, got str$"),
        ({"m2": True}, r"^parameter m2 must be a real number, got bool$"),
        (
            {"l1": 1e-10},
            r"^parameter l1 = 1e-10 is outside the supported magnitudes 1e-09 <= l1 <= 1e\+09 \(SI units\)$",
        ),
        ({"m1": 2e9}, r"^parameter m1 = 2000000000.0 is outside the supported magnitudes"),
    ],
)
def test_parameters_outside_their_types_and_magnitudes(kwargs, message):
    error = TypeError if "real number" in message else InvalidModelError
    with pytest.raises(error, match=message):
        TwoR(**kwargs)


def test_parameters_at_the_ends_of_the_supported_magnitudes_are_accepted():
    lo, hi = 1e-9, 1e9
    for value in (lo, hi):
        assert TwoR(l1=value, l2=value).params[0] == value


def test_the_mass_matrix_check_names_the_posture_and_the_remedy():
    with pytest.raises(
        InvalidModelError,
        match=r"^twor: the mass matrix M\(q\) is not positive definite \(smallest eigenvalue [-0-9.e+]+ at q = "
        r"\[[-0-9., ]+\]\); every joint must move some mass or inertia: give the links beyond each joint a mass "
        r"off its axis or an inertia about it$",
    ):
        TwoR(lc2=0.0, I2=0.0)


def test_the_reach_boundary_itself_is_reachable(paper_arm):
    """Exactly on the outer circle (|p| = l1 + l2) and the inner one (|p| = |l1 - l2|): reachable, folded."""
    arm = TwoR(l1=1.0, l2=0.5)
    on = np.array([[1.5, 0.0], [0.0, -1.5], [0.5, 0.0], [0.0, 0.5]])
    assert arm.reachable(on).all()
    for p in on:
        q = arm.ik(p, "down")
        np.testing.assert_allclose(arm.fk(q), p, atol=1e-12)
    assert not arm.reachable(np.array([[1.5 + 1e-9, 0.0], [0.5 - 1e-9, 0.0]])).any()


def test_batch_and_dtype_limits_of_every_input():
    from twor_sym._validate import MAX_BATCH_DIMS

    arm = TwoR()
    deep = np.zeros((1,) * MAX_BATCH_DIMS + (2,))
    assert arm.fk(deep).shape == deep.shape  # the most leading axes allowed
    with pytest.raises(
        InputShapeError,
        match=rf"^q has {MAX_BATCH_DIMS + 2} dimensions; at most {MAX_BATCH_DIMS} leading \(batch\) dimensions plus "
        r"the last axis are supported$",
    ):
        arm.fk(np.zeros((1,) * (MAX_BATCH_DIMS + 1) + (2,)))
    with pytest.raises(TypeError, match=r"^q must hold real numbers \(int or float\), got dtype <U1 from list$"):
        arm.fk(["a", "b"])
    assert arm.fk(np.array([0, 1], dtype=np.int8)).dtype == np.float64  # integers are numbers


def test_durations_and_tolerances_name_their_bounds():
    from twor_sym._validate import positive_number

    assert positive_number("T", 10.0, 10.0) == 10.0  # the upper bound is allowed
    with pytest.raises(ValueError, match=r"^T = 10.000001 must be a finite number > 0 and at most 10$"):
        positive_number("T", 10.000001, 10.0)
    with pytest.raises(ValueError, match=r"^T = 0 must be a finite number > 0$"):
        positive_number("T", 0)
    with pytest.raises(TypeError, match=r"^T must be a number, got bool$"):
        positive_number("T", True)
    assert positive_number("T", np.float32(0.5)) == 0.5


def test_reach_and_numerical_ik_name_their_inputs(paper_arm):
    from twor_sym import models

    with pytest.raises(InputShapeError, match=r"^p must have shape \(\.\.\., 2\) with last axis 2, got shape \(3,\)$"):
        paper_arm.reachable([1.0, 2.0, 3.0])
    with pytest.raises(InputShapeError, match=r"^q0 must have shape \(\.\.\., 3\) with last axis 3, got shape \(2,\)$"):
        models.threer().ik_numerical([1.0, 0.5], q0=[0.1, 0.2])


def test_the_parameters_are_read_only_and_a_single_state_gives_a_scalar(paper_arm):
    """Writing into ``params`` would change the arm behind its checks; one state's energy is a NumPy scalar."""
    from twor_sym import models

    for arm in (paper_arm, models.threer()):
        before = arm.params.copy()
        with pytest.raises(ValueError, match="read-only"):
            arm.params[0] = 2.0
        np.testing.assert_array_equal(arm.params, before)
    energy = paper_arm.kinetic_energy([0.1, 0.2], [0.3, 0.4])
    assert type(energy) is np.float64  # not a 0-d array, on either path
    batch = paper_arm.kinetic_energy([[0.1, 0.2]], [[0.3, 0.4]])
    assert isinstance(batch, np.ndarray) and batch.shape == (1,)


def test_the_repr_names_the_class_and_every_parameter_in_order():
    assert repr(TwoR(m1=2.0)) == "TwoR(l1=1.0, l2=1.0, m1=2.0, m2=16.92, lc1=1.0, lc2=1.0, I1=0.0, I2=0.0, g=9.81)"


def test_a_file_is_written_through_a_temporary_in_its_own_folder(tmp_path, monkeypatch):
    """Whole or not at all: the temporary file is renamed onto the target, which is atomic only within one file
    system, so the temporary lives beside the target, never in the system's temporary folder."""
    import os

    from twor_sym import _io

    renames = []
    real = os.replace
    monkeypatch.setattr(os, "replace", lambda src, dst: (renames.append((src, dst)), real(src, dst)))
    target = tmp_path / "sub" / "out.json"
    _io.write_atomic(target, b"{}\n")
    assert target.read_bytes() == b"{}\n" and target.stat().st_mode & 0o777 == 0o644
    [(src, dst)] = renames
    assert os.path.dirname(src) == str(tmp_path / "sub") and os.path.basename(src).startswith(".out.json.")
    assert list((tmp_path / "sub").iterdir()) == [target]


def test_a_write_that_fails_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    """An interrupted write (here the rename fails) raises the original error, keeps the file as it was and removes
    its temporary."""
    import os

    from twor_sym import _io

    target = tmp_path / "out.json"
    target.write_bytes(b"old\n")

    def refuse(src, dst):
        raise PermissionError(f"cannot rename onto {dst}")

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(PermissionError, match="cannot rename onto"):
        _io.write_atomic(target, b"new\n")
    assert target.read_bytes() == b"old\n"
    assert list(tmp_path.iterdir()) == [target]
