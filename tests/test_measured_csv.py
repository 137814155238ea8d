"""Measured data is read by column name, whole, and refused in words that name the file and the problem."""

import warnings

import numpy as np
import pytest
from conftest import error_lines

from twor_sym.cli import main
from twor_sym.identify import read_csv, with_derivatives

N = 40
T = np.arange(N) * 0.005  # 200 Hz
COLUMNS = {
    "t": T,
    "q1": 0.1 + 0.01 * np.arange(N),
    "q2": -0.5 + 0.02 * np.sin(np.arange(N)),
    "tau1": 3.0 + np.arange(N),
    "tau2": -7.0 - 0.5 * np.arange(N),
}


def _write(path, columns, sep=",", head="", tail=""):
    names = list(columns)
    lines = [sep.join(names)]
    lines += [sep.join(repr(float(columns[c][i])) for c in names) for i in range(len(columns["t"]))]
    path.write_text(head + "\n".join(lines) + "\n" + tail, encoding="utf-8")
    return path


@pytest.mark.parametrize("order", [["tau1", "tau2", "t", "q1", "q2"], ["q2", "tau2", "q1", "t", "tau1"]])
def test_columns_are_read_by_their_names_in_any_order(tmp_path, order):
    path = _write(tmp_path / "m.csv", {c: COLUMNS[c] for c in order})
    data = read_csv(path, 2)
    np.testing.assert_array_equal(data.t, COLUMNS["t"])
    np.testing.assert_array_equal(data.q, np.stack([COLUMNS["q1"], COLUMNS["q2"]], axis=1))
    np.testing.assert_array_equal(data.tau, np.stack([COLUMNS["tau1"], COLUMNS["tau2"]], axis=1))


def test_a_file_of_another_arm_is_refused_and_other_columns_are_ignored(tmp_path):
    six = dict(COLUMNS, q3=COLUMNS["q1"], tau3=COLUMNS["tau1"])
    with pytest.raises(ValueError, match=r"column 'q3' is for a joint this 2-joint arm does not have"):
        read_csv(_write(tmp_path / "six.csv", six), 2)
    extra = dict(COLUMNS, current1=COLUMNS["q1"] * 0 + 1.0)
    assert read_csv(_write(tmp_path / "extra.csv", extra), 2).q.shape == (N, 2)
    with pytest.raises(ValueError, match="missing columns q2, tau2"):
        read_csv(_write(tmp_path / "one.csv", {c: COLUMNS[c] for c in ("t", "q1", "tau1")}), 2)
    half = dict(COLUMNS, dq1=COLUMNS["q1"])
    with pytest.raises(ValueError, match="give every column dq1..dq2, or none"):
        read_csv(_write(tmp_path / "half.csv", half), 2)


def test_a_byte_order_mark_and_blank_lines_are_skipped(tmp_path):
    path = _write(tmp_path / "bom.csv", COLUMNS, head="\ufeff", tail="\n\n")
    data = read_csv(path, 2)
    assert data.t.size == N
    np.testing.assert_array_equal(data.q[:, 0], COLUMNS["q1"])


@pytest.mark.parametrize(("sep", "name"), [(";", "semicolons"), ("\t", "tabs")])
def test_a_wrong_delimiter_is_named(tmp_path, sep, name):
    with pytest.raises(ValueError, match=f"separated by {name}, not commas"):
        read_csv(_write(tmp_path / "s.csv", COLUMNS, sep=sep), 2)


def test_sampling_jitter_is_accepted_within_a_tolerance_that_scales_with_the_rate(tmp_path):
    """10 us of jitter at 200 Hz (0.2 % of a step) is timing noise; 3 % of a step is not, and the file is named."""
    rng = np.random.default_rng(3)
    long = {k: np.resize(v, 400) for k, v in COLUMNS.items()}
    long["t"] = np.arange(400) * 0.005 + rng.uniform(-5e-6, 5e-6, 400)
    data = read_csv(_write(tmp_path / "jitter.csv", long), 2)
    assert with_derivatives(data, window=7).t.size == 394
    long["t"] = np.arange(400) * 0.005
    long["t"][200:] += 0.00015
    path = _write(tmp_path / "gap.csv", long)
    with pytest.raises(ValueError, match=r"gap\.csv: the samples are not uniformly spaced .* within 1 %"):
        with_derivatives(read_csv(path, 2), window=7)


def test_huge_finite_values_are_named_as_out_of_range_not_as_nan(tmp_path):
    big = dict(COLUMNS, tau2=COLUMNS["tau2"].copy())
    big["tau2"][5] = 1e200
    with pytest.raises(ValueError, match=r"line 7, column tau2: 1e\+200 is outside the supported magnitudes"):
        read_csv(_write(tmp_path / "big.csv", big), 2)


def test_angles_that_look_like_degrees_are_warned_about(tmp_path):
    degrees = dict(COLUMNS, q1=np.linspace(0.0, 90.0, N))
    path = _write(tmp_path / "deg.csv", degrees)
    with pytest.warns(UserWarning, match="q1 spans 90 rad, more than a turn; if the angles are in degrees"):
        read_csv(path, 2, revolute=[True, True])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read_csv(path, 2, revolute=[False, True])  # a prismatic joint's metres are no angle
        read_csv(_write(tmp_path / "rad.csv", COLUMNS), 2, revolute=[True, True])


def test_the_identify_command_says_which_file_and_column(tmp_path, capsys):
    six = dict(COLUMNS, q3=COLUMNS["q1"], tau3=COLUMNS["tau1"])
    path = _write(tmp_path / "six.csv", six)
    assert main(["identify", str(path), "--arm", "twor", "--out", str(tmp_path / "out")]) == 2
    lines = error_lines(capsys.readouterr().err)
    assert len(lines) == 1 and "six.csv" in lines[0] and "'q3'" in lines[0]
