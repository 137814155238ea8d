"""The paper's study, run as `twor-sym paper` runs it, checked against the paper's printed numbers and against
closed forms written here."""

import csv
import json

import numpy as np
import pytest
from conftest import error_lines
from numpy.testing import assert_allclose
from PIL import Image
from reference import paper_torques, planar_2r_energies, planar_2r_torques

from twor_sym import TwoR
from twor_sym.cli import main

pytestmark = pytest.mark.usefixtures("runtime_path")  # every test on the compiled and the NumPy path

M, G, L = 16.92, 9.81, 1.0
# the paper's joint polynomials (Section 5.1), degrees, ascending powers of t: (posture, theta1, theta2)
PAPER_POLYNOMIALS = (
    ("elbow_down", [0, 0, 10, 10, 10], [0, 0, 0, 10, 50]),
    ("elbow_up", [0, 0, 10, 20, 60], [0, 0, 0, -10, -50]),
)


@pytest.fixture(scope="module")
def out(tmp_path_factory, runtime_path):
    directory = tmp_path_factory.mktemp(f"paper-{runtime_path}")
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
    # the trajectories as run: Section 5.1's quartics (degrees in the paper, radians here) over 1 s
    for posture, c1, c2 in PAPER_POLYNOMIALS:
        entry = summary["trajectory"][posture]
        assert set(entry) == {"label", "duration_s", "coeffs_rad", "text"} and entry["duration_s"] == 1.0
        assert_allclose(entry["coeffs_rad"], np.radians([c1, c2]), rtol=1e-15)
    assert summary["model"] == {"l1": 1.0, "l2": 1.0, "m1": 16.92, "m2": 16.92, "lc1": 1.0, "lc2": 1.0, "I1": 0.0,
                                "I2": 0.0, "g": 9.81}  # fmt: skip


def test_end_torques_equal_the_papers_equations_at_t_1(summary):
    """Equations (28)-(29) at t = 1 s with hand-differentiated trajectories: an independent reference."""
    for posture, c1, c2 in PAPER_POLYNOMIALS:
        (q1, d1, a1), (q2, d2, a2) = _hand_derivatives(1.0, c1), _hand_derivatives(1.0, c2)
        ref = paper_torques(L, L, M, M, G, [q1, q2], [d1, d2], [a1, a2])
        assert_allclose(summary[posture]["tau_end"], ref, rtol=1e-12)


def _polynomial(t, coeffs):
    """q, dq, ddq of a polynomial with ascending coefficients (rad), differentiated by hand."""
    c = np.asarray(coeffs)
    k = np.arange(len(c))
    q = sum(ck * t**j for j, ck in zip(k, c))
    dq = sum(j * ck * t ** (j - 1) for j, ck in zip(k, c) if j >= 1)
    ddq = sum(j * (j - 1) * ck * t ** (j - 2) for j, ck in zip(k, c) if j >= 2)
    return q, dq, ddq


@pytest.mark.parametrize("study", ["section_5_1", "appendix", "quintic_rest_to_rest", "solidworks_link"])
def test_every_reported_figure_is_recomputed_from_closed_forms(summary, study):
    """Each figure of each posture of each study, against the closed-form 2-R torques and energies written in
    ``reference.py`` on a grid 20 times finer than the study's.

    A figure that drops a term (the absolute value of the energy consumed, a sign of the work) fails on its own,
    not only when the two postures are compared. The motions are the summary's polynomials; those of Section
    5.1 are the paper's, checked against them here.
    """
    s = summary if study == "section_5_1" else summary["extensions"][study]
    m = s["model"]
    model = (m["l1"], m["m1"], m["m2"], m["lc1"], m["lc2"], m["I1"], m["I2"], m["g"])
    assert m["l1"] == m["l2"] == L  # the closed form's second link ends where its length says
    t = np.linspace(0.0, s["trajectory"]["elbow_up"]["duration_s"], 20_001)
    # the integrals are the study's trapezoids on its 1 ms grid: their error is bounded by the change it reports
    # when the step is doubled (the error of the trapezoidal rule is a third of that change)
    quad = max(s["sampling"]["relative_change_at_double_step"], 1e-6)
    for posture, c1, c2 in PAPER_POLYNOMIALS:
        coeffs = s["trajectory"][posture]["coeffs_rad"]
        if study in ("section_5_1", "solidworks_link"):
            assert_allclose(coeffs[0], np.radians(c1), rtol=1e-15)
            assert_allclose(coeffs[1], np.radians(c2), rtol=1e-15)
        (q1, d1, a1), (q2, d2, a2) = _polynomial(t, coeffs[0]), _polynomial(t, coeffs[1])
        tau = planar_2r_torques(*model, (q1, q2), (d1, d2), (a1, a2))
        power = tau * np.array([d1, d2])
        kinetic, potential = planar_2r_energies(*model, (q1, q2), (d1, d2))
        r = s[posture]
        assert_allclose(r["work"], np.trapezoid(power.sum(axis=0), t), rtol=quad)
        assert_allclose(r["energy_consumed"], np.trapezoid(np.abs(power).sum(axis=0), t), rtol=quad)
        assert_allclose(r["tau_max_abs"], np.abs(tau).max(axis=1), rtol=quad)
        assert_allclose(r["tau_end"], tau[:, -1], rtol=1e-10, atol=1e-9)
        assert_allclose(r["kinetic_energy_end"], kinetic[-1], rtol=1e-10, atol=1e-9)
        assert_allclose(r["potential_energy_change"], potential[-1] - potential[0], rtol=1e-10, atol=1e-9)
        # the identities that tie them: the work is the change of mechanical energy; braking costs as driving
        assert_allclose(r["work"], kinetic[-1] - kinetic[0] + potential[-1] - potential[0], rtol=quad)
        braking = np.trapezoid(np.maximum(-power, 0.0).sum(axis=0), t)
        assert_allclose(r["energy_consumed"], r["work"] + 2 * braking, rtol=quad)
    up, down = s["elbow_up"], s["elbow_down"]
    assert_allclose(s["delta_kinetic"], up["kinetic_energy_end"] - down["kinetic_energy_end"], rtol=1e-12)
    cheaper = "elbow_down" if down["energy_consumed"] < up["energy_consumed"] else "elbow_up"
    assert s["lower_energy_posture"] == cheaper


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


def test_the_reports_table_prints_the_summarys_figures_to_two_decimals(out, summary):
    """Each row of report.md's comparison is the summary's figure for elbow up and elbow down, rounded to 0.01."""
    report = (out / "report.md").read_text()
    for label, key in (
        ("work, integral of tau . dq (J)", "work"),
        ("kinetic energy at t end (J)", "kinetic_energy_end"),
    ):
        up, down = summary["elbow_up"][key], summary["elbow_down"][key]
        assert f"| {label} | {up:.2f} | {down:.2f} |" in report, label
    up, down = summary["elbow_up"]["tau_end"][0], summary["elbow_down"]["tau_end"][0]
    assert f"| tau1 at t end (N m) | {up:.2f} | {down:.2f} |" in report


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


def test_each_timeseries_column_is_what_its_name_says(out):
    """The columns, in SI units, against the 2-R's closed forms written here (the paper's arm: l = lc = 1 m,
    m = 16.92 kg, point masses, g = 9.81 m/s^2): positions, centres of mass, energies, powers; to the 10 significant
    digits the file holds."""
    with (out / "timeseries_elbow_down.csv").open() as stream:
        header = next(csv.reader(stream))
    assert header == [
        "t_s", "theta1_rad", "theta2_rad", "dtheta1_rad_s", "dtheta2_rad_s", "ddtheta1_rad_s2", "ddtheta2_rad_s2",
        "px_m", "py_m", "com1_x_m", "com1_y_m", "com2_x_m", "com2_y_m", "kinetic_J", "potential_J", "tau1_Nm",
        "tau2_Nm", "power1_W", "power2_W",
    ]  # fmt: skip
    c = {k: np.array([float(r[k]) for r in csv.DictReader((out / "timeseries_elbow_down.csv").open())]) for k in header}
    m, g = 16.92, 9.81
    a1, a12 = c["theta1_rad"], c["theta1_rad"] + c["theta2_rad"]
    w1, w12 = c["dtheta1_rad_s"], c["dtheta1_rad_s"] + c["dtheta2_rad_s"]
    assert_allclose(c["t_s"], np.linspace(0.0, 1.0, 1001), atol=1e-8)
    assert_allclose(c["px_m"], np.cos(a1) + np.cos(a12), atol=1e-8)
    assert_allclose(c["py_m"], np.sin(a1) + np.sin(a12), atol=1e-8)
    assert_allclose(c["com1_x_m"], np.cos(a1), atol=1e-8)
    assert_allclose(c["com1_y_m"], np.sin(a1), atol=1e-8)
    assert_allclose(c["com2_x_m"], c["px_m"], atol=1e-8)  # the paper's point mass at the end of link 2
    assert_allclose(c["com2_y_m"], c["py_m"], atol=1e-8)
    kinetic = 0.5 * m * w1**2 + 0.5 * m * (w1**2 + w12**2 + 2 * w1 * w12 * np.cos(c["theta2_rad"]))
    assert_allclose(c["kinetic_J"], kinetic, rtol=1e-8, atol=1e-7)
    assert_allclose(c["potential_J"], m * g * np.sin(a1) + m * g * (np.sin(a1) + np.sin(a12)), rtol=1e-8, atol=1e-7)
    assert_allclose(c["power1_W"], c["tau1_Nm"] * w1, rtol=1e-8, atol=1e-7)
    assert_allclose(c["power2_W"], c["tau2_Nm"] * c["dtheta2_rad_s"], rtol=1e-8, atol=1e-7)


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
    # the user's study is the main one: its files carry no prefix, and no study of the paper is added
    names = {p.name for p in (tmp_path / "o").iterdir()}
    assert {"timeseries_elbow_up.csv", "timeseries_elbow_down.csv", "energies.png", "torques.png"} <= names
    assert "extensions" not in s and "paper_section_5_8" not in s


def test_bad_options_give_clear_errors(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path / "o"), "--target", "5", "0"]) == 2
    assert "out of reach" in capsys.readouterr().err
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["paper", "--out", str(tmp_path / "o"), "--trajectory", str(bad)]) == 2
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
    assert "pip install 'twor-sym[paper]'" in run.stderr and len(error_lines(run.stderr)) == 1
    assert not (tmp_path / "o").exists()


def test_each_figure_plots_the_series_its_axes_name(monkeypatch):
    """The study's figures drawn from two runs (the figures caught before they become PNG): every line of every
    panel is the series and the time axis its labels name, and the legend names the posture."""
    from twor_sym.motion import paper_trajectory
    from twor_sym.paper import figures as drawing
    from twor_sym.paper.study import run_posture

    arm = TwoR()
    runs = {p: run_posture(arm, p, paper_trajectory("section_5_1", p), 0.01) for p in ("elbow_up", "elbow_down")}
    drawn = []
    monkeypatch.setattr(drawing, "png", lambda fig: drawn.append(fig) or b"")
    files = drawing.figures(runs, "a title")
    figs = dict(zip(files, drawn))
    label = {"elbow_up": "elbow up", "elbow_down": "elbow down"}

    def lines(ax):
        return [(line.get_xdata(), line.get_ydata(), line.get_label()) for line in ax.get_lines()]

    def check(ax, expected, xlabel="time t (s)"):
        got = lines(ax)
        assert len(got) == len(expected) and ax.get_xlabel() == xlabel
        for (x, y, name), (ex, ey, ename) in zip(got, expected):
            assert_allclose(x, ex, rtol=0, atol=0)
            assert_allclose(y, ey, rtol=0, atol=0)
            assert ename is None or name == ename

    for j, ax in enumerate(figs["joint_angles.png"].axes[:2]):
        assert ax.get_ylabel() == f"joint angle θ{j + 1} (rad)"
        check(ax, [(r.t, r.q[:, j], label[p]) for p, r in runs.items()])
    check(
        figs["end_effector_path.png"].axes[0],
        [(r.p[:, 0], r.p[:, 1], f"{label[p]} end effector") for p, r in runs.items()],
        xlabel="x (m)",
    )
    com_axes = figs["centres_of_mass.png"].axes
    for row, p in enumerate(("elbow_up", "elbow_down")):
        for link in (0, 1):
            for k in (0, 1):
                ax = com_axes[4 * row + 2 * k + link]
                assert ax.get_title() == f"link {link + 1} ({'xy'[k]}), {label[p]}"
                check(ax, [(runs[p].t, runs[p].com[:, link, k], None)], xlabel="time t (s)" if row else "")
    kinetic, potential = figs["energies.png"].axes[:2]
    check(kinetic, [(r.t, r.kinetic, label[p]) for p, r in runs.items()])
    check(potential, [(r.t, r.potential, label[p]) for p, r in runs.items()])
    assert (kinetic.get_ylabel(), potential.get_ylabel()) == ("kinetic energy K (J)", "potential energy V (J)")
    for j, ax in enumerate(figs["torques.png"].axes[:2]):
        assert ax.get_ylabel() == f"joint torque τ{j + 1} (N m)"
        check(ax, [(r.t, r.tau[:, j], label[p]) for p, r in runs.items()])


def test_a_study_with_a_result_that_is_not_finite_writes_nothing():
    """summary.json is strict JSON: a NaN anywhere in the study's results stops the report before any file."""
    from types import SimpleNamespace

    from twor_sym.paper.report import render_files

    study = SimpleNamespace(sections=[], section_5_8=None, table_2=None, summary=lambda: {"delta_kinetic": np.nan})
    with pytest.raises(
        FloatingPointError, match="^the study produced a result that is not finite; nothing was written$"
    ):
        render_files(study, animation=False)


def test_every_figure_names_its_command_and_extra_when_matplotlib_is_missing(monkeypatch):
    """The figures of identify, plan and map (drawn in this process), each with matplotlib missing: an ImportError
    naming the command and the extra that installs it, before any argument is looked at."""
    import sys

    from twor_sym.identify.run import _figure
    from twor_sym.plan.report import map_figure, plan_figure

    monkeypatch.setitem(sys.modules, "matplotlib", None)
    draws = {
        ("identify", "identify"): lambda: _figure({}, ("revolute", "revolute")),
        ("plan", "paper"): lambda: plan_figure({}, None),
        ("map", "paper"): lambda: map_figure(None),
    }
    for (command, extra), draw in draws.items():
        with pytest.raises(ImportError) as info:
            draw()
        assert str(info.value) == (
            f"twor-sym {command} draws its figures with matplotlib (matplotlib is missing): "
            f"pip install 'twor-sym[{extra}]'"
        )


def test_source_folder_shadowing_the_installed_package_says_what_to_do():
    """Without its generated code (the source folder shadowing a `pip install .`), the error says what to do."""
    import subprocess
    import sys

    code = "import sys; sys.modules['twor_sym._generated'] = None\nimport twor_sym\ntwor_sym.TwoR()\n"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode != 0
    assert "this twor_sym is the source folder, not an installed package" in run.stderr
    assert "make setup" in run.stderr


def _view_data(page):
    import json
    import re

    return json.loads(re.search(r'<script id="arm-data" type="application/json">(.*?)</script>', page, re.S).group(1))


def test_the_3d_view_beside_the_figures_plays_both_motions_of_the_study(out):
    """view.html's motions are the study's own (its time series), under the paper's names, and the report links it."""
    data = _view_data((out / "view.html").read_text())
    motions = {m["name"]: m for m in data["motions"]}
    assert set(motions) == {"elbow up", "elbow down"}
    for posture in ("up", "down"):
        rows = list(csv.DictReader((out / f"timeseries_elbow_{posture}.csv").open()))
        t = np.array([float(r["t_s"]) for r in rows])
        q = np.array([[float(r["theta1_rad"]), float(r["theta2_rad"])] for r in rows])
        assert_allclose(motions[f"elbow {posture}"]["t"], t, atol=1e-12)
        assert_allclose(motions[f"elbow {posture}"]["q"], q, rtol=1e-9, atol=1e-12)  # the CSV's 10 digits
    assert "view.html" in (out / "report.md").read_text() and 'href="view.html"' in (out / "report.html").read_text()
