"""Identification: excitation, measurements, estimates and the synthetic benchmark, against independent checks."""

import json

import numpy as np
import pytest
from conftest import error_lines
from numpy.testing import assert_allclose

from twor_sym import models
from twor_sym.cli import main
from twor_sym.identify import (
    FourierTrajectory,
    Measurements,
    identify,
    least_squares,
    optimise_excitation,
    physically_consistent,
    read_csv,
    synthetic_benchmark,
    synthetic_measurements,
    weighted_least_squares,
    with_derivatives,
    write_csv,
)
from twor_sym.identify.estimate import pseudo_inertia
from twor_sym.identify.run import observations

pytestmark = pytest.mark.usefixtures("runtime_path")  # every test on the compiled and the NumPy path

pytest.importorskip("scipy", reason="the identify extra: pip install 'twor-sym[identify]'")
pytest.importorskip("cvxpy", reason="the identify extra: pip install 'twor-sym[identify]'")


def _random_fourier(n, rng, period=10.0, harmonics=4, scale=0.3):
    return FourierTrajectory(
        period, rng.uniform(-0.5, 0.5, n), rng.normal(0, scale, (n, harmonics)), rng.normal(0, scale, (n, harmonics))
    )


def test_fourier_derivatives_and_period(rng):
    """dq and ddq against central differences of q; q(t + period) = q(t)."""
    traj = _random_fourier(3, rng)
    t = np.linspace(0.3, 9.0, 50)
    h = 1e-5
    q, dq, ddq = traj(t)
    qp, qm = traj(t + h)[0], traj(t - h)[0]
    assert_allclose(dq, (qp - qm) / (2 * h), atol=1e-8)
    assert_allclose(ddq, (qp - 2 * q + qm) / h**2, atol=1e-4)
    assert_allclose(traj(t + traj.period)[0], q, atol=1e-12)


def test_excitation_of_the_2r_is_well_conditioned_and_within_its_limits():
    """cond <= 20 (the issue's target); the limits re-checked here on a fresh grid with the NumPy path."""
    arm = models.twor()
    result = optimise_excitation(arm, seed=0, tau_max=600.0)
    assert result.condition <= 20 < result.initial_condition
    t = np.linspace(0, result.trajectory.period, 5000)
    q, dq, ddq = result.trajectory(t)
    assert (np.abs(q) <= np.pi + 1e-9).all()
    assert (np.abs(dq) <= 3.0 * (1 + 1e-9)).all()
    assert (np.abs(arm.inverse_dynamics(q, dq, ddq)) <= 600.0 * (1 + 1e-9)).all()
    # the reported condition number is the stacked base regressor's at the samples
    ts = np.linspace(0, result.trajectory.period, result.samples, endpoint=False)
    w = arm.base_regressor(*result.trajectory(ts)).reshape(-1, len(arm.base_parameter_names))
    assert np.linalg.cond(w) == pytest.approx(result.condition, rel=1e-9)


def test_the_excitation_starts_at_80_percent_of_its_tighter_limit():
    """Each random start sits about the centre of the limits and reaches 80 % of the tighter of the position and
    velocity limits on the grid (asymmetric limits, so that a start taken about zero would show)."""
    from twor_sym.identify.excitation import _basis, _starting_point

    fq, fdq, _ = _basis(np.linspace(0.0, 10.0, 404, endpoint=False), 10.0, 5)
    centre, half = np.array([1.0, -0.5]), np.array([0.5, 2.0])
    for vmax in (np.array([3.0, 3.0]), np.array([0.1, 3.0])):
        x0 = _starting_point(np.random.default_rng(4), centre, half, vmax, fq, fdq)
        assert_allclose(x0[:, 0], centre)
        q, dq = fq @ x0.T, fdq @ x0.T
        used = np.concatenate([np.abs(q - centre).max(axis=0) / half, np.abs(dq).max(axis=0) / vmax])
        assert used.max() == pytest.approx(0.8, rel=1e-12)


def test_the_excitation_keeps_the_best_feasible_iterate_when_the_solver_ends_outside(monkeypatch):
    """SLSQP may end outside the limits: the best feasible point it visited (its callback) is what is returned,
    certified; here a stand-in solver visits the real optimum, then ends at a point three times too large."""
    import scipy.optimize

    real = scipy.optimize.minimize
    visited = []

    def ends_outside(fun, x0, **kwargs):
        callback = kwargs.pop("callback", None)
        res = real(fun, x0, **kwargs)
        visited.append(res.x.copy())
        if callback is not None:
            callback(res.x)
        return scipy.optimize.OptimizeResult(x=3.0 * res.x, nit=res.nit, message="left the limits")

    monkeypatch.setattr(scipy.optimize, "minimize", ends_outside)
    arm = models.twor()
    result = optimise_excitation(arm, seed=0, starts=1, max_iterations=20)
    assert result.status == "left the limits"
    [best] = visited
    assert_allclose(result.trajectory.coefficients.ravel(), best, rtol=1e-12, atol=1e-12)
    assert result.condition < result.initial_condition


def test_excitation_refuses_bad_arguments():
    arm = models.twor()
    for kwargs, message in (
        ({"harmonics": 0}, "harmonics"),
        ({"samples": 3}, "samples"),
        ({"period": -1.0}, "period"),
        ({"dq_max": 0.0}, "dq_max"),
        ({"tau_max": np.nan}, "tau_max"),
        ({"q_limits": [[1.0, 0.0], [0.0, 1.0]]}, "q_limits"),
    ):
        with pytest.raises(ValueError, match=message):
            optimise_excitation(arm, **kwargs)
    with pytest.raises(ValueError, match="cannot hold its posture"):
        optimise_excitation(arm, tau_max=1.0)  # gravity alone needs hundreds of N m


def test_least_squares_is_exact_without_noise_and_its_deviations_are_honest(rng):
    """Noise-free data give the true base parameters; with noise, the reported standard deviations match the
    spread of the estimates over repeated noise (Monte Carlo), within sampling error."""
    arm = models.twor()
    traj = optimise_excitation(arm, seed=1).trajectory
    t = np.linspace(0, traj.period, 400, endpoint=False)
    q, dq, ddq = traj(t)
    tau = arm.inverse_dynamics(q, dq, ddq)
    names, n = arm.base_parameter_names, arm.n
    w = arm.base_regressor(q, dq, ddq).reshape(-1, len(names))
    exact = least_squares(w, tau.ravel(), names, n)
    assert_allclose(exact.values, arm.base_parameters(), rtol=1e-9, atol=1e-9)
    assert (exact.method, exact.names) == ("ordinary least squares", names)
    assert weighted_least_squares(w, tau.ravel(), names, n).method == "weighted least squares"
    sigma = np.array([2.0, 0.5])  # N m per joint
    runs, stds = [], []
    for _ in range(200):
        noisy = tau + sigma * rng.standard_normal(tau.shape)
        est = weighted_least_squares(w, noisy.ravel(), names, n)
        runs.append(est.values)
        stds.append(est.std)
    spread = np.std(runs, axis=0)
    assert_allclose(np.mean(stds, axis=0), spread, rtol=0.2)
    ols_spread = np.std(
        [least_squares(w, (tau + sigma * rng.standard_normal(tau.shape)).ravel(), names, n).values for _ in range(200)],
        axis=0,
    )
    assert (spread <= ols_spread * 1.15).all()  # weighting by each joint's noise never does worse


def test_estimates_refuse_what_cannot_be_estimated():
    arm = models.twor()
    names = arm.base_parameter_names
    q = np.zeros((50, 2))
    w = arm.base_regressor(q, q, q).reshape(-1, len(names))  # at rest in one posture: nothing is excited
    with pytest.raises(ValueError, match="determine only"):
        least_squares(w, np.zeros(w.shape[0]), names, 2)
    with pytest.raises(ValueError, match="equations for"):
        least_squares(w[:4], np.zeros(4), names, 2)
    with pytest.raises(ValueError, match="NaN"):
        least_squares(w, np.full(w.shape[0], np.nan), names, 2)


def test_the_physically_consistent_estimate_holds_every_constraint(rng):
    """Each link's pseudo-inertia PSD (mass >= 0, inertia PSD within the triangle inequalities), checked here
    through the inertia about the centre of mass; and its base combinations fit the data like least squares."""
    arm = models.puma560()
    traj = _random_fourier(6, rng, scale=0.4)
    t = np.linspace(0, traj.period, 600, endpoint=False)
    q, dq, ddq = traj(t)
    tau = arm.inverse_dynamics(q, dq, ddq)
    noisy = tau + 0.01 * np.sqrt(np.mean(tau**2, axis=0)) * rng.standard_normal(tau.shape)
    wf = arm.regressor(q, dq, ddq).reshape(-1, 78)
    est = physically_consistent(wf, noisy.ravel(), arm.inertial_parameter_names, 6)
    assert est.method == "physically consistent (LMI)"
    for link in est.values.reshape(6, 13):
        assert (link[10:] >= -1e-9).all()  # rotor inertia and friction nonnegative
        assert np.linalg.eigvalsh(pseudo_inertia(link))[0] >= -1e-7
        m, h = link[9], link[6:9]
        assert m >= -1e-9
        if m > 1e-6:
            c = h / m
            j = np.array([[link[0], link[1], link[2]], [link[1], link[3], link[4]], [link[2], link[4], link[5]]])
            ic = j - m * (c @ c * np.eye(3) - np.outer(c, c))
            moments = np.linalg.eigvalsh(ic)
            assert moments[0] >= -1e-6 and moments[2] <= moments[0] + moments[1] + 1e-6
    wb = arm.base_regressor(q, dq, ddq).reshape(-1, 52)
    ols = least_squares(wb, noisy.ravel(), arm.base_parameter_names, 6)
    assert est.residual_rms.max() <= ols.residual_rms.max() * 1.05


def test_measurements_round_trip_and_derivatives(tmp_path, rng):
    """CSV round trip to the bit; the Savitzky-Golay derivatives against the analytic ones."""
    arm = models.twor()
    traj = _random_fourier(2, rng)
    data = synthetic_measurements(arm, traj, duration=10.0, rate=500.0, torque_noise=0.0, encoder_counts=2**40)
    path = tmp_path / "m.csv"
    path.write_text(write_csv(data))
    back = read_csv(path, 2)
    for a, b in ((back.t, data.t), (back.q, data.q), (back.tau, data.tau)):
        np.testing.assert_array_equal(a, b)
    d = with_derivatives(back, 51)
    _, dq, ddq = traj(d.t)
    assert_allclose(d.dq, dq, atol=1e-6)
    assert_allclose(d.ddq, ddq, atol=1e-4)


def test_the_default_differentiator_window_spans_a_quarter_second_at_any_rate(rng):
    """51 samples at 200 Hz, 251 at 1 kHz (at least 7): on quantised encoder readings the accelerations are as
    good at 1 kHz as at 200 Hz against the analytic ones, where a fixed 51 samples at 1 kHz is far worse."""
    from twor_sym.identify.data import default_window

    assert (default_window(1 / 200), default_window(1e-3), default_window(0.1)) == (51, 251, 7)
    arm = models.twor()
    traj = _random_fourier(2, rng)
    errors = {}
    for rate, window in ((200.0, None), (1000.0, None), (1000.0, 51)):
        data = synthetic_measurements(arm, traj, duration=10.0, rate=rate, torque_noise=0.0, encoder_counts=2**18)
        d = with_derivatives(data, window)
        assert d.t.size == data.t.size - 2 * ((window or default_window(1 / rate)) // 2)
        errors[rate, window] = np.abs(d.ddq - traj(d.t)[2]).max()
    assert errors[1000.0, None] < 2 * errors[200.0, None]
    assert errors[1000.0, 51] > 10 * errors[1000.0, None]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty"),
        ("t,q1,q2,tau1\n" + "0,0,0,0\n" * 20, "missing columns tau2"),
        ("t,q1,q2,tau1,tau2\n0,0,0,0\n", "line 2: 4 fields"),
        (
            "t,q1,q2,tau1,tau2\n" + "".join(f"{i},0,x,0,0\n" for i in range(20)),
            "line 2, column q2: 'x' is not a number",
        ),
        ("t,q1,q2,tau1,tau2\n" + "".join(f"{i},0,nan,0,0\n" for i in range(20)), "is not finite"),
        ("t,q1,q2,tau1,tau2\n" + "".join(f"{i % 5},0,0,0,0\n" for i in range(20)), "increase strictly"),
        ("t,q1,q2,tau1,tau2\n0,0,0,0,0\n", "at least 10"),
        ("t,q1,q2,tau1,tau2,dq1,dq2\n" + "".join(f"{i},0,0,0,0,0,0\n" for i in range(20)), "both dq1"),
        ("t,t,q1,q2,tau1,tau2\n" + "".join(f"{i},{i},0,0,0,0\n" for i in range(20)), "repeats"),
    ],
)
def test_malformed_measurement_files_name_the_file_and_line(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as info:
        read_csv(path, 2)
    assert str(path) in str(info.value)


def _significant_relative_std(r):
    """The weighted estimate's standard deviation of each significant base parameter, relative to its true value."""
    wls = r.identification.wls
    return np.array([wls.std[wls.names.index(k)] / abs(r.true_base_parameters[k]) for k in r.significant])


def test_synthetic_benchmark_of_the_2r():
    """The issue's figures: base parameters within 1 %, validation torque error <= 2 % RMS, the consistent
    estimate feasible, the energy of a move predicted within 1 %; rotor inertia and friction included."""
    r = synthetic_benchmark(models.twor())
    assert r.condition <= 20
    # MY1, MY2 are zero for the paper's arm; the drives' parameters are all significant but Ia1, grouped in ZZ1R
    assert set(r.significant) == {"ZZ1R", "MX1R", "ZZ2R", "MX2R", "Fv1", "Fc1", "Ia2", "Fv2", "Fc2"}
    assert r.significant_max_relative_error <= 0.01
    # the 1 % is at least three standard deviations of every significant parameter: not one noise draw's luck
    assert _significant_relative_std(r).max() <= 1 / 300
    assert r.other_max_torque_error <= 0.01
    assert r.validation_relative_rms <= 0.02
    assert r.consistent_min_eigenvalue >= -1e-9 and r.consistent_base_max_relative_error <= 0.01
    assert r.work_identified == pytest.approx(r.work_true, rel=0.01)
    # the identified model given to the planner: its least positive work predicts the true model's within 1 %
    assert r.planned_work_identified == pytest.approx(r.planned_work_true_same_motion, rel=0.01)
    assert r.planned_work_identified == pytest.approx(r.planned_work_true_optimum, rel=0.01)
    assert r.planned_work_true_optimum <= r.planned_work_true_same_motion * (1 + 1e-3)  # a feasible motion
    # the work of the move re-computed independently: the true model's inverse dynamics, Simpson's rule
    from scipy.integrate import simpson

    arm = models.twor()
    v = r.validation_measurements.q
    a, b = v.min(axis=0), v.max(axis=0)
    t = np.linspace(0, 1, 4001)
    s = 10 * t**3 - 15 * t**4 + 6 * t**5
    ds, dds = 30 * t**2 - 60 * t**3 + 30 * t**4, 60 * t - 180 * t**2 + 120 * t**3
    q, dq, ddq = a + np.outer(s, b - a), np.outer(ds, b - a), np.outer(dds, b - a)
    drives = r.measurements_drives
    tau = arm.inverse_dynamics(q, dq, ddq) + drives[:, 0] * ddq + drives[:, 1] * dq + drives[:, 2] * np.sign(dq)
    work = simpson(np.abs(tau * dq).sum(axis=1), x=t)
    assert r.work_true == pytest.approx(work, rel=1e-4)


def test_synthetic_benchmark_of_the_puma():
    r = synthetic_benchmark(models.puma560())
    assert r.condition < r.initial_condition / 2
    assert r.significant_max_relative_error <= 0.01
    # at 200 Hz MY2's deviation was 0.4-0.5 % and one seed in five missed the 1 %; at 1 kHz the largest is 0.16-0.25 %
    assert _significant_relative_std(r).max() <= 1 / 300
    assert r.other_max_torque_error <= 0.01
    assert r.validation_relative_rms <= 0.02
    assert r.consistent_min_eigenvalue >= -1e-9
    assert r.work_identified == pytest.approx(r.work_true, rel=0.01)


def test_identify_command_end_to_end(tmp_path, capsys):
    out = tmp_path / "synthetic"
    assert main(["identify", "--synthetic", "--arm", "twor", "--out", str(out)]) == 0
    bench = json.loads((out / "benchmark.json").read_text())
    assert bench["validation_relative_rms"] <= 0.02
    again = tmp_path / "again"
    assert (
        main(["identify", str(out / "data.csv"), "--validate", str(out / "validation.csv"), "--out", str(again)]) == 0
    )
    summary = json.loads((again / "summary.json").read_text())
    assert summary["base_parameters"] == 11 and summary["validation_total_relative_rms"] <= 0.02
    assert summary["consistent"]["solver_status"] == "optimal"
    assert "almost solved" not in (again / "report.md").read_text()
    # the validation file, not a holdout of the data: every sample of data.csv identifies
    from twor_sym.identify import read_csv, with_derivatives

    # the default window at the benchmark's 1 kHz: 251 samples (0.25 s), half a window dropped at either end
    assert summary["samples"] == 60_000 - 250 == with_derivatives(read_csv(out / "data.csv", 2), 251).t.size
    assert {p.name for p in again.iterdir()} == {
        "summary.json",
        "estimates.csv",
        "torques.png",
        "report.md",
        "twor-sym-manifest.json",
    }
    arm = models.twor()
    wls = np.array([summary["estimates"][k]["wls"] for k in arm.base_parameter_names])
    true = np.array([bench["true_base_parameters"][k] for k in arm.base_parameter_names])
    big = np.abs(true) > 1.0
    assert_allclose(wls[big], true[big], rtol=0.01)
    # an estimate that Clarabel only almost solved says so in its report and summary
    from dataclasses import replace

    from twor_sym.identify import identify
    from twor_sym.identify.run import write_identification

    result = identify(models.twor(), with_derivatives(read_csv(out / "data.csv", 2), 251))
    inexact = replace(result, consistent=replace(result.consistent, status="optimal_inaccurate"))
    write_identification(inexact, tmp_path / "inexact")
    assert json.loads((tmp_path / "inexact" / "summary.json").read_text())["consistent"]["solver_status"] == (
        "optimal_inaccurate"
    )
    assert 'stopped "almost solved" (status `optimal_inaccurate`)' in (tmp_path / "inexact" / "report.md").read_text()
    capsys.readouterr()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["identify", "--out", "{tmp}/o"], "give a DATA.csv file, or --synthetic"),
        (["identify", "{tmp}/missing.csv", "--out", "{tmp}/o"], "cannot be read"),
        (["identify", "{tmp}/d.csv", "--arm", "nope", "--out", "{tmp}/o"], "neither a shipped arm"),
        (["identify", "{tmp}/d.csv", "--window", "8", "--out", "{tmp}/o"], "odd number"),
        (["identify", "{tmp}/d.csv", "--out", "{tmp}/d.csv"], "not a directory"),
        (["identify", "{tmp}/d.csv", "--arm", "puma560", "--out", "{tmp}/o"], "missing columns"),
    ],
)
def test_identify_command_errors_are_one_line(tmp_path, capsys, args, message):
    (tmp_path / "d.csv").write_text("t,q1,q2,tau1,tau2\n" + "".join(f"{i},0,0,0,0\n" for i in range(200)))
    code = main([a.replace("{tmp}", str(tmp_path)) for a in args])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(error_lines(err)) == 1 and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_synthetic_measurements_refuse_bad_arguments_by_name():
    from twor_sym.identify.excitation import FourierTrajectory

    arm = models.twor()
    traj = FourierTrajectory.from_coefficients(10.0, np.zeros((2, 11)))
    for kwargs, message in (
        ({"duration": 0.0}, "duration = 0.0 must be a finite number > 0"),
        ({"duration": 1.0, "rate": np.nan}, "rate = nan must be a finite number > 0"),
        ({"duration": 0.01}, "gives 2 samples; allowed 10 to 5,000,000"),
        ({"duration": 1.0, "torque_noise": -0.1}, "torque_noise must be a finite fraction >= 0"),
    ):
        with pytest.raises(ValueError, match=message):
            synthetic_measurements(arm, traj, **kwargs)


def test_a_file_longer_than_the_row_limit_is_refused_by_name(tmp_path, monkeypatch):
    from twor_sym import _csv
    from twor_sym.identify import data

    monkeypatch.setattr(_csv, "MAX_ROWS", 10)  # the limit of the shared reader
    path = tmp_path / "long.csv"
    path.write_text("t,q1,q2,tau1,tau2\n" + "".join(f"{i},0,0,0,0\n" for i in range(11)))
    with pytest.raises(ValueError, match=r"long\.csv: 11 rows; at most 10 are read"):
        data.read_csv(path, 2)
    path.write_text("t,q1,q2,tau1,tau2\n" + "".join(f"{i},0,0,0,0\n" for i in range(10)))
    assert data.read_csv(path, 2).t.size == 10


def test_measurements_need_their_derivatives_for_the_observations():
    arm = models.twor()
    data = Measurements(np.arange(20.0), np.zeros((20, 2)), np.zeros((20, 2)))
    with pytest.raises(ValueError, match="need dq and ddq"):
        observations(arm, data)
    with pytest.raises(ValueError, match="2 joints"):
        identify(arm, Measurements(np.arange(20.0), np.zeros((20, 3)), np.zeros((20, 3))))


def test_identified_arm_matches_the_generated_dynamics(rng):
    """With the arm's own base parameters (no drives), IdentifiedArm is the arm: M, forward and inverse dynamics;
    and its CasADi forward dynamics equals its NumPy one away from rest."""
    from twor_sym.identify import IdentifiedArm

    for name in ("twor", "puma560"):
        arm = models.by_name(name)
        ident = IdentifiedArm(arm, arm.base_parameters())
        q, dq, tau = rng.uniform(-1, 1, (3, 5, arm.n))
        dq = dq + np.sign(dq) * 0.5  # away from rest, where the CasADi friction is smoothed
        assert_allclose(ident.mass_matrix(q), arm.mass_matrix(q), rtol=1e-10, atol=1e-10)
        assert_allclose(ident.forward_dynamics(q, dq, tau), arm.forward_dynamics(q, dq, tau), rtol=1e-8, atol=1e-8)
        fd = ident.casadi_forward_dynamics()
        for k in range(5):
            assert_allclose(
                np.asarray(fd(q[k], dq[k], tau[k])).ravel(),
                ident.forward_dynamics(q[k], dq[k], tau[k]),
                rtol=1e-8,
                atol=1e-8,
            )
    with pytest.raises(ValueError, match="finite"):
        IdentifiedArm(models.twor(), np.full(11, np.nan))


def test_identified_coulomb_friction_is_smoothed_joint_by_joint_near_rest(rng):
    """Each joint's own Coulomb friction, a different one per joint, is smoothed as tanh(dq / v) in the CasADi
    forward dynamics: against M^-1 (tau - h) with h the NumPy bias and friction, its sign(dq) replaced here."""
    from twor_sym.identify import IdentifiedArm
    from twor_sym.identify.model import SMOOTH_VELOCITY

    arm = models.puma560()
    names = arm.base_parameter_names
    values = np.array(arm.base_parameters(), dtype=float)
    friction = {j: 0.5 + 0.25 * j for j in range(arm.n) if f"Fc{j + 1}" in names}
    assert len(friction) == arm.n
    for j, fc in friction.items():
        values[names.index(f"Fc{j + 1}")] = fc
    ident = IdentifiedArm(arm, values)
    fd = ident.casadi_forward_dynamics()
    q, tau = rng.uniform(-1, 1, (2, arm.n))
    dq = SMOOTH_VELOCITY * rng.uniform(0.5, 2.0, arm.n) * rng.choice([-1.0, 1.0], arm.n)
    h = ident.inverse_dynamics(q, dq, np.zeros(arm.n))  # bias and friction, with sign(dq)
    smoothed = np.array([fc * (np.tanh(dq[j] / SMOOTH_VELOCITY) - np.sign(dq[j])) for j, fc in friction.items()])
    expected = np.linalg.solve(ident.mass_matrix(q), tau - h - smoothed)
    assert_allclose(np.asarray(fd(q, dq, tau)).ravel(), expected, rtol=1e-9, atol=1e-9)


def test_an_inaccurate_consistent_estimate_says_so(rng, monkeypatch):
    """Clarabel's "almost solved" (cvxpy's ``optimal_inaccurate``): the estimate carries the status and warns in its
    own words, with the smallest pseudo-inertia eigenvalue, instead of cvxpy's generic warning; a solved one says
    ``optimal`` and warns of nothing. The solver's verdict is forced here (a real almost-solved problem takes the
    PUMA 560's whole synthetic benchmark to meet)."""
    import warnings

    import cvxpy as cp

    arm = models.twor()
    traj = _random_fourier(2, rng)
    t = np.linspace(0, traj.period, 400, endpoint=False)
    q, dq, ddq = traj(t)
    tau = arm.inverse_dynamics(q, dq, ddq)
    wf = arm.regressor(q, dq, ddq).reshape(-1, 26)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        est = physically_consistent(wf, tau.ravel(), arm.inertial_parameter_names, 2)
    assert est.status == "optimal"
    solve = cp.Problem.solve

    def almost(self, *args, **kwargs):
        out = solve(self, *args, **kwargs)
        warnings.warn("Solution may be inaccurate. Try another solver, ...", UserWarning, stacklevel=2)
        self._status = "optimal_inaccurate"
        return out

    monkeypatch.setattr(cp.Problem, "solve", almost)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        inexact = physically_consistent(wf, tau.ravel(), arm.inertial_parameter_names, 2)
    assert inexact.status == "optimal_inaccurate"
    assert_allclose(inexact.values, est.values)
    messages = [str(w.message) for w in caught]
    assert not any(m.startswith("Solution may be inaccurate") for m in messages), messages
    ours = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    assert len(ours) == 1 and "optimal_inaccurate" in str(ours[0].message)
    assert "smallest eigenvalue" in str(ours[0].message)
