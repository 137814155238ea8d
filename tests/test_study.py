"""The paper's study, run as `twor-sym paper` runs it, checked against the paper's printed numbers and against
closed forms written here."""

import csv
import json

import numpy as np
import pytest
from numpy.testing import assert_allclose
from PIL import Image
from reference import paper_torques

from twor_sym.cli import main

M, G, L = 16.92, 9.81, 1.0


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    directory = tmp_path_factory.mktemp("paper")
    assert main(["paper", "--out", str(directory)]) == 0
    return directory


@pytest.fixture(scope="module")
def summary(out):
    return json.loads((out / "summary.json").read_text())


def _hand_derivatives(t, c):
    """q, dq, ddq of a polynomial with ascending degree coefficients c, differentiated by hand here."""
    q = sum(ck * t**k for k, ck in enumerate(c))
    dq = sum(k * ck * t ** (k - 1) for k, ck in enumerate(c) if k >= 1)
    ddq = sum(k * (k - 1) * ck * t ** (k - 2) for k, ck in enumerate(c) if k >= 2)
    return np.radians([q, dq, ddq])


def test_summary_has_every_field(summary):
    for posture in ("elbow_up", "elbow_down"):
        s = summary[posture]
        assert len(s["tau_end"]) == 2 and len(s["tau_max_abs"]) == 2
        for key in ("kinetic_energy_end", "potential_energy_change", "work", "energy_consumed"):
            assert np.isfinite(s[key])
    for key in ("delta_kinetic", "delta_potential", "model", "trajectory", "sampling"):
        assert key in summary
    assert summary["sampling"]["step_s"] == 1e-3
    assert summary["sampling"]["relative_change_at_double_step"] < 1e-4


def test_end_torques_equal_the_papers_equations_at_t_1(summary):
    """Equations (28)-(29) at t = 1 s with hand-differentiated trajectories: an independent reference."""
    for posture, c1, c2 in (
        ("elbow_down", [0, 0, 10, 10, 10], [0, 0, 0, 10, 50]),
        ("elbow_up", [0, 0, 10, 20, 60], [0, 0, 0, -10, -50]),
    ):
        (q1, d1, a1), (q2, d2, a2) = _hand_derivatives(1.0, c1), _hand_derivatives(1.0, c2)
        ref = paper_torques(L, L, M, M, G, [q1, q2], [d1, d2], [a1, a2])
        assert_allclose(summary[posture]["tau_end"], ref, rtol=1e-12)


def test_paper_headline_numbers_within_its_rounding(summary):
    # Section 5.8, printed to 0.01: these agree with the model within that rounding (or one unit of it).
    assert abs(summary["delta_kinetic"] - 243.02) <= 0.005
    assert abs(summary["elbow_down"]["tau_end"][0] - 395.18) <= 0.005
    assert abs(summary["elbow_down"]["tau_end"][1] - 319.65) <= 0.005
    assert abs(summary["elbow_up"]["tau_end"][0] - 446.33) <= 0.01
    # the paper prints tau2 (elbow up) as +127 N m; the model gives -127.28: the sign is the paper's error
    assert abs(abs(summary["elbow_up"]["tau_end"][1]) - 127) <= 0.5 and summary["elbow_up"]["tau_end"][1] < 0


def test_potential_difference_closed_form_and_the_papers_error(summary):
    """V_up(1) - V_down(1) = m g l (sin 90 - sin 30) for link 1, zero for link 2: 82.99 J, not the paper's 82.95."""
    closed = M * G * L * (np.sin(np.pi / 2) - np.sin(np.pi / 6))
    assert_allclose(summary["delta_potential"], closed, rtol=1e-12)
    rows = {r["quantity"]: r for r in summary["paper_section_5_8"]}
    assert rows["V_up(1) - V_down(1)"]["status"] == "error"
    assert rows["K_up(1) - K_down(1)"]["status"] == "ok"
    assert rows["tau2 at t = 1 s, elbow up"]["status"] == "sign"


def test_conclusion_elbow_down_costs_less(summary):
    assert summary["lower_energy_posture"] == "elbow_down"
    assert summary["elbow_down"]["energy_consumed"] < summary["elbow_up"]["energy_consumed"]
    assert summary["extensions"]["solidworks_link"]["lower_energy_posture"] == "elbow_down"


def test_table_2_flags_the_papers_errors(out):
    rows = list(csv.DictReader((out / "table2.csv").open()))
    assert len(rows) == 11 * 2 * 4
    status = {(r["time_s"], r["posture"], r["column"]): r["status"] for r in rows}
    assert status[("0.9", "elbow_down", "theta1_deg")] == "error"  # printed 20, computed 21.95
    assert status[("0.9", "elbow_up", "theta1_deg")] == "error"  # printed 59.04, computed 62.05
    assert status[("0.6", "elbow_up", "theta2_deg")] == "error"  # printed -8.67, computed -8.64
    assert status[("0.5", "elbow_down", "theta1_deg")] == "ok"
    computed = {(r["time_s"], r["posture"], r["column"]): float(r["computed"]) for r in rows}
    # the same path for both postures: theta1_up = theta1_down + theta2_down, theta2_up = -theta2_down
    for t in ("0.3", "0.7"):
        assert_allclose(computed[(t, "elbow_up", "px_m")], computed[(t, "elbow_down", "px_m")], rtol=1e-12)
        assert_allclose(computed[(t, "elbow_up", "py_m")], computed[(t, "elbow_down", "py_m")], rtol=1e-12)


def test_report_names_every_discrepancy(out):
    report = (out / "report.md").read_text()
    for name in ("table2.csv", "section_5_8.csv"):
        for r in csv.DictReader((out / name).open()):
            if r["status"] not in ("ok",):
                assert r["paper"] in report, (name, r)
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 20 and "data:image/gif;base64," in html


def test_figures_and_animation_are_real_images(out):
    names = ["joint_angles.png", "end_effector_path.png", "centres_of_mass.png", "energies.png", "torques.png"]
    for name in names + [f"solidworks_{n}" for n in names] + [f"appendix_{n}" for n in names]:
        with Image.open(out / name) as img:
            assert img.format == "PNG" and img.size[0] > 300 and img.size[1] > 200
            assert len(np.unique(np.asarray(img.convert("L")))) > 10  # not blank
    with Image.open(out / "animation.gif") as gif:
        assert gif.format == "GIF" and gif.n_frames > 10


def test_timeseries_behind_the_figures(out, summary):
    rows = list(csv.DictReader((out / "timeseries_elbow_up.csv").open()))
    assert len(rows) == 1001
    tau = np.array([[float(r["tau1_Nm"]), float(r["tau2_Nm"])] for r in rows])
    assert_allclose(np.abs(tau).max(axis=0), summary["elbow_up"]["tau_max_abs"], rtol=1e-9)


def test_target_option_runs_a_quintic_study(tmp_path):
    assert main(["paper", "--out", str(tmp_path), "--target", "1.0", "1.0", "--no-animation"]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    for posture in ("elbow_up", "elbow_down"):
        assert_allclose(s[posture]["p_end"], [1.0, 1.0], atol=1e-12)
        assert_allclose(s[posture]["kinetic_energy_end"], 0.0, atol=1e-20)


def test_trajectory_option_reads_json_in_degrees(tmp_path):
    spec = {
        "duration": 1.0,
        "elbow_down": [[0, 0, 10, 10, 10], [0, 0, 0, 10, 50]],
        "elbow_up": [[0, 0, 10, 20, 60], [0, 0, 0, -10, -50]],
    }
    path = tmp_path / "traj.json"
    path.write_text(json.dumps(spec))
    assert main(["paper", "--out", str(tmp_path / "o"), "--trajectory", str(path), "--deg", "--no-animation"]) == 0
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert abs(s["delta_kinetic"] - 243.02) <= 0.005


def test_bad_options_give_clear_errors(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path), "--target", "5", "0"]) == 2
    assert "out of reach" in capsys.readouterr().err
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["paper", "--out", str(tmp_path), "--trajectory", str(bad)]) == 2
    assert "cannot read a JSON trajectory file" in capsys.readouterr().err


def test_a_missing_extra_is_named(tmp_path):
    """Without matplotlib, twor-sym paper says which extra to install, in one line, before writing anything."""
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['matplotlib'] = None\n"
        "from twor_sym.cli import main\n"
        f"raise SystemExit(main(['paper', '--out', {str(tmp_path / 'o')!r}, '--no-animation']))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 2
    assert "pip install 'twor-sym[paper]'" in run.stderr and run.stderr.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_source_folder_shadowing_the_installed_package_says_what_to_do():
    """Without its generated code (the source folder shadowing a `pip install .`), the error says what to do."""
    import subprocess
    import sys

    code = "import sys; sys.modules['twor_sym._generated'] = None\nimport twor_sym\ntwor_sym.TwoR()\n"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode != 0
    assert "this twor_sym is the source folder, not an installed package" in run.stderr
    assert "make setup" in run.stderr
