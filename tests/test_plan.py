"""Optimal motions of the 2-R, and their certificates (re-simulation, fine-grid cost, energy identities)."""

import json
import re

import numpy as np
import pytest
from conftest import error_lines, require_tool
from numpy.testing import assert_allclose
from reference import planar_2r_energies

from twor_sym import ConvergenceError, TwoR, models
from twor_sym.cli import main
from twor_sym.motion import quintic_rest_to_rest
from twor_sym.plan import certify, plan_motion
from twor_sym.plan.postures import compare_postures, reference_cost

pytestmark = pytest.mark.usefixtures("runtime_path")  # every test on the compiled and the NumPy path


@pytest.fixture(scope="module")
def arm(runtime_path):
    return TwoR()


@pytest.fixture(scope="module")
def move(arm):
    return arm.ik([1.2, 0.6], elbow="down"), arm.ik([-0.5, 1.4], elbow="down")


def test_least_effort_move_is_certified(arm, move):
    q0, qf = move
    plan = plan_motion(arm, q0, qf, objective="effort")
    assert plan.status == "Solve_Succeeded" and plan.primal_infeasibility < 1e-8
    cert = certify(plan)
    assert cert.resimulation_error <= 1e-6  # the dynamics hold between the nodes
    assert cert.cost_gap <= 0.005
    assert cert.net_work == pytest.approx(cert.energy_change, rel=1e-4)  # full regeneration: int tau.dq = dE
    assert cert.positive_work >= max(cert.energy_change, 0.0)
    quintic = quintic_rest_to_rest(q0, qf, 1.0)
    assert plan.cost <= reference_cost(arm, quintic, "effort")  # a feasible point is no better
    # the plan is callable: at the substeps it returns its own states, and ends at rest at the goal
    q, dq, ddq, tau = plan(plan.t)
    assert_allclose(q, plan.q, atol=1e-12)
    assert_allclose(dq, plan.dq, atol=1e-9)
    assert_allclose(q[-1], qf, atol=1e-9)
    assert np.abs(dq[-1]).max() < 1e-9
    assert_allclose(arm.inverse_dynamics(q, dq, ddq), tau, rtol=1e-9, atol=1e-7)


def test_doubling_the_intervals_changes_the_cost_by_at_most_a_thousandth(arm, move):
    """The issue's bound (0.1 %) on the least-effort move at 100 -> 200 intervals, and on positive work from the
    paper's start with its boundary states (elbow down) at 50 -> 100; each cost the fine grid's, from certify."""
    q0, qf = move
    costs = [certify(plan_motion(arm, q0, qf, objective="effort", intervals=k)).cost_fine for k in (100, 200)]
    assert costs[1] == pytest.approx(costs[0], rel=1e-3)
    from twor_sym.motion import paper_trajectory

    poly = paper_trajectory("section_5_1", "elbow_down")
    (a, b), (da, db), _ = poly.evaluate(np.array([0.0, poly.duration]))
    work = [
        certify(plan_motion(arm, a, b, dq0=da, dqf=db, objective="positive-work", intervals=k)).positive_work
        for k in (50, 100)
    ]
    assert work[1] == pytest.approx(work[0], rel=1e-3)


def test_the_papers_case_positive_work(arm):
    """With the paper's boundary states, the optimum is no worse than its polynomials (711.8 J and 1245.7 J by
    this project's model, recomputed here) and no better than the rise of mechanical energy."""
    results = compare_postures(arm, (2.0, 0.0), (3**0.5 / 2, 1.5), objective="positive-work", end_velocity="paper")
    poly = {e: r.references["paper_polynomial"] for e, r in results.items()}
    assert poly["down"] == pytest.approx(711.8, abs=0.05) and poly["up"] == pytest.approx(1245.7, abs=0.05)
    for r in results.values():
        c = r.certificate
        assert r.plan.status == "Solve_Succeeded" and r.plan.method == "ipopt"
        assert c.resimulation_error <= 1e-8 and c.cost_gap <= 0.005 and not c.failures()
        # within the two quadratures' difference (Gauss points against the 1 ms trapezoids: ~1e-6 relative)
        assert (
            max(c.energy_change, 0.0) * (1 - 1e-5) <= c.positive_work <= r.references["paper_polynomial"] * (1 + 1e-5)
        )
        assert c.net_work == pytest.approx(c.energy_change, rel=1e-4)
    assert results["down"].plan.cost < results["up"].plan.cost  # the paper's conclusion survives optimisation


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"objective": "fastest"}, ValueError, "unknown objective"),
        ({"objective": "time"}, ValueError, "free duration"),
        ({"objective": "time", "duration": None}, ValueError, "needs a finite tau_max"),
        (
            {"objective": "time", "duration": None, "tau_max": [50.0, float("inf")]},
            ValueError,
            "needs a finite tau_max on every joint",
        ),
        ({"tau_max": float("nan")}, ValueError, r"tau_max must be positive \(inf: no limit on that joint\)"),
        ({"dq_max": [1.0, 2.0, 3.0]}, ValueError, "dq_max must be one positive number or 2 of them"),
        ({"objective": "electrical"}, ValueError, "motor"),
        ({"intervals": 1}, ValueError, "intervals"),
        ({"eta": 2.0}, ValueError, "eta"),
        ({"tau_max": -1.0}, ValueError, "tau_max"),
        (
            {"objective": "effort", "tau_max": 1.0},
            ConvergenceError,
            r"IPOPT did not converge \(\w+\) for effort after \d+ ",
        ),
        # ipopt_options hold for the least-effort start of another objective too: two iterations stop it there
        (
            {"objective": "absolute-work", "ipopt_options": {"ipopt.max_iter": 2}},
            ConvergenceError,
            r"IPOPT did not converge \(Maximum_Iterations_Exceeded\) for effort after 2 iterations",
        ),
        # options IPOPT refuses: an unknown name (CasADi's or IPOPT's), a value out of range, a missing solver
        ({"objective": "effort", "ipopt_options": {"foo": 1}}, ValueError, r"ipopt_options=.*Unknown option: foo"),
        ({"objective": "effort", "ipopt_options": {"ipopt.nosuch": 3}}, ValueError, "No such IPOPT option: nosuch"),
        ({"objective": "effort", "ipopt_options": {"ipopt.tol": -1.0}}, ValueError, "not accepted by IPOPT"),
        (
            {"objective": "effort", "ipopt_options": {"ipopt.linear_solver": "no-such"}},
            ValueError,
            "not accepted by IPOPT",
        ),
        # a NumPy scalar is the number it holds
        (
            {"objective": "effort", "ipopt_options": {"ipopt.max_iter": np.int64(2)}},
            ConvergenceError,
            r"\(Maximum_Iterations_Exceeded\) for effort after 2 iterations",
        ),
        # malformed options: refused before any solve, naming the option
        ({"objective": "effort", "ipopt_options": [("ipopt.tol", 1e-6)]}, ValueError, "must be a dict"),
        ({"objective": "effort", "ipopt_options": {3: 1}}, ValueError, "option names must be strings"),
        (
            {"objective": "positive-work", "ipopt_options": {"jit_options": {"flags": [np.zeros(2)]}}},
            ValueError,
            r"ipopt_options\['jit_options'\]\['flags'\]\[0\] = array",
        ),
        # a nested option reaches CasADi, which names what it refuses inside it
        (
            {"objective": "effort", "ipopt_options": {"jit_options": {"flags": ["-O1"]}, "foo": {"a": [1, 2]}}},
            ValueError,
            "Unknown option: foo",
        ),
    ],
)
def test_bad_problems_raise_clear_errors(arm, move, kwargs, error, message):
    q0, qf = move
    with pytest.raises(error, match=message):
        plan_motion(arm, q0, qf, **{"intervals": 20, **kwargs})


def test_compiled_problem_plans_the_same_motion(arm, move, tmp_path, monkeypatch):
    """CasADi's nested options reach it: with ``jit`` the problem's functions are compiled C, and IPOPT takes the
    same steps as with CasADi's own evaluation of them, to rounding."""
    require_tool("gcc", "install a C compiler (Debian/Ubuntu: apt install gcc)")
    monkeypatch.chdir(tmp_path)  # CasADi writes the generated C and the library in the working directory
    q0, qf = move
    plain = plan_motion(arm, q0, qf, objective="effort", intervals=20)
    compiled = plan_motion(
        arm,
        q0,
        qf,
        objective="effort",
        intervals=20,
        ipopt_options={"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O1"]}},
    )
    assert compiled.iterations == plain.iterations and compiled.status == "Solve_Succeeded"
    assert_allclose(compiled.tau, plain.tau, rtol=1e-9, atol=1e-9 * np.abs(plain.tau).max())
    assert not certify(compiled).failures()


def test_plan_command_end_to_end(tmp_path, capsys):
    out = tmp_path / "plan"
    args = ["plan", "--target", "-0.5", "1.4", "--start", "1.2", "0.6", "--objective", "effort", "--controls", "12"]
    assert main([*args, "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["postures"]) == {"elbow_up", "elbow_down"}
    for posture, entry in summary["postures"].items():
        assert (entry["solver"], entry["solver_status"]) == ("newton", "converged")
        assert (entry["controls"], entry["degree"]) == (12, 5)
        assert entry["certificate"]["resimulation_error"] <= 1e-8
        table = np.loadtxt(out / f"plan_{posture}.csv", delimiter=",", skiprows=1)
        header = (out / f"plan_{posture}.csv").read_text().splitlines()[0]
        assert header == "t,q1,q2,dq1,dq2,ddq1,ddq2,tau1,tau2"
        assert_allclose(np.diff(table[:, 0]), 1e-3, rtol=1e-9)
        arm = TwoR()
        assert_allclose(arm.inverse_dynamics(table[:, 1:3], table[:, 3:5], table[:, 5:7]), table[:, 7:9], atol=1e-6)
        assert_allclose(arm.fk(table[-1, 1:3]), [-0.5, 1.4], atol=1e-9)
        # the reported energies, recomputed from the written table by the trapezoids (the torques are smooth: the
        # 1 ms table is good to a few parts in a million), and the work from the change of the point-mass energies
        # written in the tests
        power = table[:, 7:9] * table[:, 3:5]
        assert_allclose(entry["positive_work"], np.trapezoid(np.maximum(power, 0).sum(axis=1), table[:, 0]), rtol=1e-4)
        assert_allclose(entry["absolute_work"], np.trapezoid(np.abs(power).sum(axis=1), table[:, 0]), rtol=1e-4)
        assert_allclose(entry["cost"], np.trapezoid((table[:, 7:9] ** 2).sum(axis=1), table[:, 0]), rtol=1e-4)
        paper_model = (1.0, 16.92, 16.92, 1.0, 1.0, 0.0, 0.0, 9.81)  # the paper's point masses at the link ends
        k, v = planar_2r_energies(*paper_model, table[[0, -1], 1:3].T, table[[0, -1], 3:5].T)
        net = 2 * entry["positive_work"] - entry["absolute_work"]
        assert_allclose(net, k[1] - k[0] + v[1] - v[0], rtol=5e-3)
        assert entry["duration"] == pytest.approx(table[-1, 0], abs=1e-12)
        # the certificate's figures as the issue names them, its gap recomputed from its two costs
        cert = entry["certificate"]
        assert set(cert) == {
            "resimulation_error", "cost_solver", "cost_fine", "positive_work", "absolute_work", "net_work",
            "energy_change", "within_limits", "objective", "resimulation_tolerance", "cost_gap", "failures",
        }  # fmt: skip
        assert cert["resimulation_tolerance"] == 1e-8  # a flat plan's bound (an RK4 plan's is 1e-6)
        assert cert["cost_gap"] == pytest.approx(
            abs(cert["cost_fine"] - cert["cost_solver"]) / abs(cert["cost_solver"])
        )
        assert cert["failures"] == [] and cert["within_limits"] is True and cert["objective"] == entry["objective"]
    # the report: its ranking and savings are the summary's figures, and the figure is a PNG
    report = (out / "report.md").read_text()
    costs = {p: e["cost"] for p, e in summary["postures"].items()}
    cheaper, dearer = sorted(costs, key=costs.get)
    assert f"Elbow {cheaper.split('_')[1]} costs less: {costs[cheaper]:.2f} against {costs[dearer]:.2f}" in report
    for entry in summary["postures"].values():
        quintic = entry["references"]["quintic"]
        assert f"quintic {quintic:.2f} (optimum saves {100 * (quintic - entry['cost']) / quintic:.1f} %)" in report
    # whether the quintics rank the postures as the optima do, from the summary's figures
    quintic_cheaper = min(summary["postures"], key=lambda p: summary["postures"][p]["references"]["quintic"])
    same = "the same way" if quintic_cheaper == cheaper else "the other way: optimisation reverses the ranking"
    assert f"The quintic motions rank the postures {same}" in report
    assert (out / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    capsys.readouterr()


def test_the_plan_command_takes_either_transcription(tmp_path, capsys):
    """--transcription rk4 plans with plan_motion on its --intervals (its summary, report and certificate say so);
    the default, flat, on --controls and --degree; both find the same least-effort optimum (to their
    discretisations' difference) and rank the elbows alike."""
    costs = {}
    for name, extra in (("rk4", ["--transcription", "rk4", "--intervals", "40"]), ("flat", ["--degree", "4"])):
        out = tmp_path / name
        args = ["plan", "--target", "-0.5", "1.4", "--objective", "effort", "--quiet", "--workers", "1", *extra]
        assert main([*args, "--out", str(out)]) == 0
        summary = json.loads((out / "summary.json").read_text())
        assert summary["transcription"] == name
        for entry in summary["postures"].values():
            assert entry["transcription"] == name and not entry["certificate"]["failures"]
            if name == "rk4":
                assert (entry["solver"], entry["intervals"], entry["solver_status"]) == ("ipopt", 40, "Solve_Succeeded")
                assert entry["certificate"]["resimulation_tolerance"] == 1e-6
            else:
                assert (entry["solver"], entry["controls"], entry["degree"]) == ("newton", 20, 4)
        report = (out / "report.md").read_text()
        assert ("RK4 multiple shooting" in report) == (name == "rk4") and ("(flat)" in report) == (name == "flat")
        costs[name] = {p: e["cost"] for p, e in summary["postures"].items()}
    for posture in costs["flat"]:
        assert costs["flat"][posture] == pytest.approx(costs["rk4"][posture], rel=5e-3)
    assert min(costs["flat"], key=costs["flat"].get) == min(costs["rk4"], key=costs["rk4"].get)
    with pytest.raises(ValueError, match="unknown transcription 'rk5'; allowed: 'flat', 'rk4'"):
        compare_postures(TwoR(), (2.0, 0.0), (-0.5, 1.4), transcription="rk5")
    capsys.readouterr()


def test_the_written_plan_is_a_faithful_sampling_of_it(tmp_path, capsys):
    """The issue's check of plan_elbow_<e>.csv, read the obvious way with a model of one's own: the trapezoids of
    its columns give the reported positive work within 0.1 %, never below the rise of mechanical energy; dq is the
    derivative of q and ddq of dq; and a cubic spline of its torques, applied open loop by SciPy's integrator to
    the paper's point-mass model written in the tests, reproduces q within 1e-6 rad. The paper's move, rest to
    rest, where the RK4 plan's table gave 394.6 J for a plan reported as 426.1 J."""
    from scipy.integrate import solve_ivp
    from scipy.interpolate import CubicSpline

    out = tmp_path / "plan"
    assert main(["plan", "--target", "0.8660254037844386", "1.5", "--quiet", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for posture, entry in summary["postures"].items():
        table = np.loadtxt(out / f"plan_{posture}.csv", delimiter=",", skiprows=1)
        t, q, dq, tau = table[:, 0], table[:, 1:3], table[:, 3:5], table[:, 7:9]
        work = np.trapezoid(np.maximum(tau * dq, 0.0).sum(axis=1), t)
        assert work == pytest.approx(entry["cost"], rel=1e-3), posture
        assert work >= entry["certificate"]["energy_change"] * (1 - 1e-6)
        # dq the derivative of q, and ddq of dq: the trapezoids corrected by their Euler-Maclaurin term,
        # q(t + h) - q(t) = h (dq(t) + dq(t + h)) / 2 + h^2 (ddq(t) - ddq(t + h)) / 12 + O(h^5) (the RK4 plan's
        # table: dq off the central differences of q by 2.5 % of its range)
        h, ddq = np.diff(t)[:, None], table[:, 5:7]
        step = q[1:] - q[:-1] - h / 2 * (dq[1:] + dq[:-1]) - h**2 / 12 * (ddq[:-1] - ddq[1:])
        assert np.abs(step).max() <= 1e-9, posture
        torque = CubicSpline(t, tau)

        def rhs(time, y, torque=torque):
            m, h = _point_mass_dynamics(y[:2], y[2:])
            return np.concatenate([y[2:], np.linalg.solve(m, torque(time) - h)])

        run = solve_ivp(rhs, (0.0, t[-1]), np.concatenate([q[0], dq[0]]), t_eval=t, rtol=1e-12, atol=1e-12)
        assert run.success and np.abs(run.y[:2].T - q).max() <= 1e-6, posture
    capsys.readouterr()


def _point_mass_dynamics(q, dq):
    """The paper's 2-R (1 m links, 16.92 kg at each link's end, g = 9.81) written out: ``M(q)`` and the bias
    ``C(q, dq) dq + g(q)``, so that ``M ddq + bias = tau``."""
    m, l1, l2, g = 16.92, 1.0, 1.0, 9.81
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    m11 = 2 * m * l1**2 + m * l2**2 + 2 * m * l1 * l2 * c2
    m12 = m * l2**2 + m * l1 * l2 * c2
    mass = np.array([[m11, m12], [m12, m * l2**2]])
    h = m * l1 * l2 * s2
    coriolis = np.array([-h * (2 * dq[0] * dq[1] + dq[1] ** 2), h * dq[0] ** 2])
    gravity = np.array(
        [2 * m * g * l1 * np.cos(q[0]) + m * g * l2 * np.cos(q[0] + q[1]), m * g * l2 * np.cos(q[0] + q[1])]
    )
    return mass, coriolis + gravity


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--target", "5", "5"], "out of reach"),
        (["--target", "2", "0"], "is the start point"),
        (["--target", "1", "1", "--duration", "1", "--free-time"], "give --duration T or --free-time, not both"),
        (["--target", "1", "1", "--objective", "fastest"], "allowed"),
        (["--target", "1", "1", "--end-velocity", "paper"], "the paper's own case"),
        (["--target", "1", "1", "--duration", "-1"], "--duration = -1.0 must be a finite number > 0 and at most 100"),
        (["--target", "1", "1", "--duration", "nan"], "--duration = nan must be"),
        (["--target", "1", "1", "--tau-max", "100", "-1"], "--tau-max = -1.0 must be a finite number > 0"),
        (["--target", "1", "1", "--transcription", "rk4", "--controls", "12"], "not rk4's"),
        (["--target", "1", "1", "--intervals", "30"], "--intervals applies to --transcription rk4"),
        (["--target", "1", "1", "--controls", "9"], "controls must be an integer in [10, 500] for degree 5"),
        (["--target", "1", "1", "--degree", "10"], "degree must be an integer in [3, 9]"),
    ],
)
def test_plan_command_errors_are_one_line(tmp_path, capsys, args, message):
    code = main(["plan", *args, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(error_lines(err)) == 1 and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_an_identified_model_is_planned_and_refused_by_certify(arm, move):
    """IdentifiedArm with the arm's own base parameters plans the same least-effort motion as the arm."""
    from twor_sym.identify import IdentifiedArm

    q0, qf = move
    ident = IdentifiedArm(arm, arm.base_parameters())
    ours = plan_motion(ident, q0, qf, objective="effort", intervals=20)
    theirs = plan_motion(arm, q0, qf, objective="effort", intervals=20)
    assert ours.cost == pytest.approx(theirs.cost, rel=1e-6)
    assert ours.cost_under(arm) == pytest.approx(ours.cost_under(ident), rel=1e-9)
    with pytest.raises(TypeError, match="cost_under"):
        certify(ours)


def test_every_energy_objective_solves_and_orders_as_physics_says(arm, move):
    """Each objective's optimum is certified (same quadrature as the fine grid); on one motion the integrands order
    as they must: bus <= positive <= absolute, electrical >= positive, and full regeneration is the net work."""
    q0, qf = move
    motor = ([0.5, 0.8], [2.0, 1.5])
    costs = {}
    for objective, extra in (
        ("regen", {"eta": 0.6}),
        ("bus", {}),
        ("electrical", {"motor": motor}),
        ("positive-work", {}),
    ):
        plan = plan_motion(arm, q0, qf, objective=objective, intervals=30, substeps=8, **extra)
        cert = certify(plan)
        assert plan.status == "Solve_Succeeded" and cert.resimulation_error <= 1e-6 and cert.cost_gap <= 0.005
        costs[objective] = plan.cost
    # one motion under every integrand
    plan = plan_motion(arm, q0, qf, objective="effort", intervals=30)
    under = {o: plan.cost_under(arm, o) for o in ("bus", "positive-work", "absolute-work")}
    assert under["bus"] <= under["positive-work"] <= under["absolute-work"]
    full = plan_motion(arm, q0, qf, objective="regen", eta=1.0, intervals=30)
    assert full.cost == pytest.approx(certify(full).energy_change, rel=1e-4)  # any motion: the net work = dE
    assert costs["bus"] <= costs["positive-work"] * (1 + 1e-6)
    assert costs["regen"] <= costs["positive-work"] * (1 + 1e-6)
    assert costs["electrical"] >= costs["positive-work"] * (1 - 1e-6)


# Targets of the map test: four reachable ones away from the fold (the elbows differ: elbow down is the cheaper at
# three, elbow up at one), the start itself, and one out of reach.
MAP_TARGETS = np.array([[1.2, 0.6], [-0.5, 1.4], [0.3, -1.1], [1.4, 1.0], [2.0, 0.0], [2.5, 0.0]])


def _quintic_effort_by_pinocchio(arm, q0, qf, duration=1.0):
    """The quintic rest-to-rest move's effort, written out here: its own polynomial, Pinocchio's torques on the
    exported URDF, the trapezoidal rule on the 1 ms grid."""
    import pinocchio as pin

    from twor_sym.verify import pinocchio_model

    model = pinocchio_model(arm)
    data = model.createData()
    t = np.linspace(0.0, duration, 1001)
    s = t / duration
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    rate = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    accel = (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    dqv = np.asarray(qf) - np.asarray(q0)
    power = [
        float(np.sum(pin.rnea(model, data, q0 + dqv * a, dqv * b, dqv * c) ** 2)) for a, b, c in zip(shape, rate, accel)
    ]
    return float(np.trapezoid(power, t))


def test_workspace_map_engines_agree_and_each_cost_is_checked(arm):
    """The map on six targets, in this process, in two local processes and on a Dask LocalCluster: the same
    figures; each quintic cost against Pinocchio's torques of a quintic written out here; each optimum certified,
    no costlier than the quintic and equal to the RK4 transcription's (plan_motion, an independent method); the
    start and the unreachable target marked; the counts those of the independent costs."""
    distributed = pytest.importorskip("distributed", reason="the Dask test needs 'dask[distributed]' (the plan extra)")
    from twor_sym.plan.workspace import posture_map

    progress = {"serial": [], "local": [], "dask": []}

    def record(engine):
        return lambda k, total: progress[engine].append((k, total))

    serial = posture_map(arm, targets=MAP_TARGETS, workers=1, progress=record("serial"))
    local = posture_map(arm, targets=MAP_TARGETS, workers=2, progress=record("local"))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        dask = posture_map(arm, targets=MAP_TARGETS, scheduler=c.scheduler_address, progress=record("dask"))
    assert "dask" in dask.engine and local.engine == "2 local processes"
    # six targets make rows of two: each engine reports rows 1, 2, 3 of 3 as they finish
    assert all(calls == [(1, 3), (2, 3), (3, 3)] for calls in progress.values()), progress
    for other in (local, dask):
        assert other.status == serial.status
        assert_allclose(other.quintic, serial.quintic, rtol=1e-12, equal_nan=True)
        assert_allclose(other.optimal, serial.optimal, rtol=1e-9, equal_nan=True)
    assert serial.status[-2:] == (("start", "start"), ("unreachable", "unreachable"))
    assert all(s == ("ok", "ok") for s in serial.status[:-2])
    assert np.isnan(serial.optimal[-2:]).all() and np.isnan(serial.quintic[-2:]).all()
    independent = np.zeros((4, 2))
    for k, target in enumerate(MAP_TARGETS[:-2]):
        for j, elbow in enumerate(("up", "down")):
            q0, qf = arm.ik([2.0, 0.0], elbow), arm.ik(target, elbow)
            expected = _quintic_effort_by_pinocchio(arm, q0, qf)
            assert serial.quintic[k, j] == pytest.approx(expected, rel=1e-9)
            assert serial.optimal[k, j] <= serial.quintic[k, j]
            independent[k, j] = plan_motion(arm, q0, qf, objective="effort").cost
    assert_allclose(serial.optimal[:-2], independent, rtol=1e-3)
    summary = serial.summary()
    assert summary["targets"] == 6 and summary["optimal"]["costed"] == 4 and summary["not_ok"] == 0
    # the saving's sign says which elbow is cheaper, as the independent costs do (their gaps: 0.4 % to 69 %)
    down_cheaper = independent[:, 0] > independent[:, 1]
    assert_allclose(np.sign(serial.saving("optimal")[:-2]), np.where(down_cheaper, 1.0, -1.0))
    assert (summary["optimal"]["elbow_down_cheaper"], summary["optimal"]["elbow_up_cheaper"]) == (3, 1)
    assert int(down_cheaper.sum()) == 3


def test_the_maps_plan_options_reach_every_plan(arm):
    """The options of the map go to each plan: torque limits of 1 N m, far below what holds the arm up, fail both
    elbows' solves (and the quintic, which ignores them, is still costed)."""
    from twor_sym.plan.workspace import posture_map

    weak = posture_map(arm, targets=MAP_TARGETS[:1], workers=1, controls=10, tau_max=1.0)
    assert all(s.startswith("failed: IPOPT did not converge") for s in weak.status[0]), weak.status
    assert np.isfinite(weak.quintic).all() and np.isnan(weak.optimal).all()


def test_map_command_writes_its_files_and_refuses_bad_options(tmp_path, capsys):
    out = tmp_path / "map"
    assert main(["map", "--points", "3", "--quintic-only", "--workers", "1", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["map.csv", "map.json", "map.png", "twor-sym-manifest.json"]
    summary = json.loads((out / "map.json").read_text())
    assert summary["targets"] == 9 and summary["quintic"]["costed"] == 4
    assert "rows of targets" in capsys.readouterr().err  # progress
    for bad, message in (
        (["--points", "1"], "points must be an integer in [2, 200]"),
        (["--objective", "time"], "not one the map compares"),
        (["--start", "3", "0"], "the start of the map: target (3, 0) is out of reach"),
        (["--duration", "-1"], "--duration"),
        (["--workers", "0"], "--workers must be at least 1"),
    ):
        code = main(["map", "--quintic-only", "--out", str(tmp_path / "bad"), *bad])
        err = capsys.readouterr().err
        assert code == 2 and message in err and "Traceback" not in err, (bad, err)
        assert not (tmp_path / "bad").exists()
    # the spline's options, refused before any solve (and ignored by the quintic-only map, which solves none)
    for bad, message in (
        (["--controls", "9"], "controls must be an integer in [10, 500] for degree 5"),
        (["--degree", "2"], "degree must be an integer in [3, 9], got 2"),
    ):
        code = main(["map", "--points", "2", "--workers", "2", "--out", str(tmp_path / "bad"), *bad])
        err = capsys.readouterr().err
        assert code == 2 and message in err and "Traceback" not in err and "rows of targets" not in err, (bad, err)
        assert not (tmp_path / "bad").exists()


def test_postures_solved_in_parallel_are_the_ones_solved_here(arm):
    """Both elbows in two local processes and in this process: the same plans and certificates, bit for bit."""
    here = compare_postures(arm, (2.0, 0.0), (-0.5, 1.4), objective="effort", controls=12, workers=1)
    there = compare_postures(arm, (2.0, 0.0), (-0.5, 1.4), objective="effort", controls=12, workers=2)
    for elbow in ("up", "down"):
        assert_allclose(there[elbow].plan.controls, here[elbow].plan.controls, rtol=0, atol=0)
        assert there[elbow].certificate == here[elbow].certificate
        assert there[elbow].references == here[elbow].references


def test_a_grid_too_coarse_for_the_dynamics_is_refined_until_it_certifies(arm, move):
    """Ten intervals of one Runge-Kutta step each miss the dynamics between the nodes (the re-simulation fails the
    1e-6 rad bound); certified_plan doubles the substeps, warm-started, until it holds."""
    from twor_sym.plan.certify import RESIMULATION_TOLERANCE, certified_plan

    q0, qf = move
    coarse = certify(plan_motion(arm, q0, qf, objective="effort", intervals=10, substeps=1))
    assert coarse.resimulation_error > RESIMULATION_TOLERANCE and coarse.failures()
    plan, cert = certified_plan(arm, q0, qf, objective="effort", intervals=10, substeps=1)
    assert plan.substeps > 1 and cert.resimulation_error <= RESIMULATION_TOLERANCE and not cert.failures()


def test_a_near_zero_energy_cost_is_compared_on_the_moves_scale():
    """A downhill move costs no positive work: 1.25e-9 J from the solver and 4.5e-11 J on the fine grid agree on
    the scale of its 200 J of absolute work; the same relative gap on a least-effort cost does not."""
    from twor_sym.plan.certify import Certificate

    figures = {"resimulation_error": 1e-9, "cost_solver": 1.25e-9, "cost_fine": 4.5e-11, "positive_work": 4.5e-11}
    energies = {"absolute_work": 200.0, "net_work": -200.0, "energy_change": -200.0, "within_limits": True}
    assert Certificate(**figures, **energies, objective="positive-work").failures() == []
    (failure,) = Certificate(**figures, **energies, objective="effort").failures()
    assert "differs from the solver's" in failure
    # and a real gap of an energy cost still fails
    wrong = {**figures, "cost_solver": 100.0, "cost_fine": 101.0}
    assert Certificate(**wrong, **energies, objective="positive-work").failures()


@pytest.mark.parametrize("side", ["lower", "upper"])
def test_a_move_from_just_inside_a_joint_limit_solves_and_from_just_outside_is_refused(side):
    """The PUMA 560's joint 2 at 1e-9 (relative) inside and outside each of its limits."""
    arm = models.puma560()
    lo, hi = arm.joint_limits[1]
    edge, inward = (lo, 1.0) if side == "lower" else (hi, -1.0)
    q0 = np.array([0.0, edge - inward * 1e-9 * abs(edge), 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"q0\[1\] = .* is outside joint 2's limits"):
        plan_motion(arm, q0, q0 + [0, inward * 0.05, 0, 0, 0, 0], objective="effort", intervals=4, substeps=2)
    q0[1] = edge + inward * 1e-9 * abs(edge)
    qf = q0 + [0, inward * 0.05, 0, 0, 0, 0]
    plan = plan_motion(arm, q0, qf, objective="effort", duration=0.5, intervals=4, substeps=2)
    assert plan.status == "Solve_Succeeded"
    assert (plan.q[:, 1] >= lo).all() and (plan.q[:, 1] <= hi).all()
    with pytest.raises(ValueError, match=r"qf\[1\] = .* is outside joint 2's limits"):
        plan_motion(arm, qf, q0 - [0, inward * 2e-9 * abs(edge), 0, 0, 0, 0], objective="effort", intervals=4)


def test_a_linear_solver_this_build_lacks_is_named_not_reported_as_a_failed_solve(arm, move):
    # CasADi's wheel ships IPOPT with MUMPS only; HSL's MA27 is a valid option value that IPOPT cannot load, which it
    # reports as the status Invalid_Option before its first iteration (earlier this surfaced as a ConvergenceError
    # "after -504317440 iterations", IPOPT's uninitialised counter)
    q0, qf = move
    try:
        plan = plan_motion(arm, q0, qf, objective="effort", intervals=20, ipopt_options={"ipopt.linear_solver": "ma27"})
    except ValueError as exc:
        assert "status Invalid_Option" in str(exc) and "'ipopt.linear_solver': 'ma27'" in str(exc)
    else:  # a machine with the HSL library: the option is fine and the solve succeeds
        assert plan.status == "Solve_Succeeded"


def test_plan_command_with_one_elbow_writes_that_posture_alone(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["plan", "--target", "1", "1", "--elbow", "up", "--objective", "effort", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["postures"]) == {"elbow_up"} and not (out / "plan_elbow_down.csv").exists()
    assert (out / "plan_elbow_up.csv").exists() and (out / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the 3-D view beside the figure plays that one motion, the CSV's samples; `twor-sym view --plan` reads the same
    page = (out / "view.html").read_text()
    data = json.loads(re.search(r'<script id="arm-data" type="application/json">(.*?)</script>', page, re.S).group(1))
    (motion,) = data["motions"]
    rows = np.loadtxt(out / "plan_elbow_up.csv", delimiter=",", skiprows=1)
    assert motion["name"] == "elbow up"
    assert_allclose(motion["t"], rows[:, 0], rtol=0, atol=0)
    assert_allclose(motion["q"], rows[:, 1:3], rtol=0, atol=0)
    assert main(["view", "--plan", str(out), "--out", str(tmp_path / "again.html")]) == 0
    assert (tmp_path / "again.html").read_text() == page
    capsys.readouterr()


def test_the_map_figure_colours_the_log_ratio_on_a_symmetric_scale(monkeypatch):
    """Each panel scatters log10(cost up / cost down) at the costed targets, on a colour scale symmetric about 0 (the
    largest magnitude on both sides, so equal colours mean equal ratios either way), the uncosted ones in grey."""
    from twor_sym.plan import report
    from twor_sym.plan.workspace import PostureMap

    targets = np.array([[1.0, 0.5], [0.5, 1.0], [1.5, 0.2], [0.2, 1.5]])
    quintic = np.array([[1.0, 4.0], [2.0, 1.0], [np.nan, 1.0], [3.0, 3.0]])  # log ratios -0.6, 0.3, -, 0
    optimal = np.array([[10.0, 1.0], [1.0, 2.0], [1.0, 1.0], [np.nan, np.nan]])  # 1, -0.3, 0, -
    result = PostureMap((2.0, 0.0), targets, "effort", 1.0, quintic, optimal, (("ok", "ok"),) * 4, 1.0, "local")
    drawn = []
    monkeypatch.setattr("twor_sym._plotting.png", lambda fig: drawn.append(fig) or b"")
    report.map_figure(result)
    [fig] = drawn
    for ax, costs, limit in zip(fig.axes[:2], (quintic, optimal), (np.log10(4.0), 1.0)):
        grey, coloured = ax.collections
        known = np.isfinite(costs).all(axis=1)
        assert_allclose(grey.get_offsets(), targets[~known])
        assert_allclose(coloured.get_offsets(), targets[known])
        assert_allclose(coloured.get_array(), np.log10(costs[known, 0] / costs[known, 1]), rtol=1e-12, atol=1e-15)
        assert_allclose(coloured.get_clim(), (-limit, limit), rtol=1e-12)
        assert ax.get_xlabel() == "x (m)"
    assert fig.axes[0].get_ylabel() == "y (m)"
    assert [ax.get_title() for ax in fig.axes[:2]] == ["quintic rest-to-rest move", "optimal move (effort)"]
    # the counts, by hand: quintic up cheaper at target 1, down at 2, a tie at 4; optimal down at 1, up at 2, a tie
    # at 3; both costed at targets 1 and 2, where the optimisation reverses the ranking both times
    summary = result.summary()
    assert summary["quintic"] == {"costed": 3, "elbow_down_cheaper": 1, "elbow_up_cheaper": 1}
    assert summary["optimal"] == {"costed": 3, "elbow_down_cheaper": 1, "elbow_up_cheaper": 1}
    assert summary["ranking_reversed_by_optimisation"] == 2 and summary["not_ok"] == 0


def test_a_warm_start_uses_the_neighbours_duals_and_lowers_the_iterations(arm, move):
    # IPOPT ignores given multipliers unless told (warm_start_init_point): the positive work's warm start then
    # took more iterations than a cold one (197 against 168 at 100 intervals)
    q0, qf = move
    near = arm.ik(np.array([-0.49, 1.4]), elbow="down")
    options = {"objective": "positive-work", "intervals": 40}
    neighbour = plan_motion(arm, q0, near, **options)
    cold = plan_motion(arm, q0, qf, **options)
    warm = plan_motion(arm, q0, qf, initial=neighbour, **options)
    assert warm.iterations < cold.iterations
    assert warm.cost == pytest.approx(cold.cost, rel=1e-4)  # the same optimum (positive work is degenerate)
