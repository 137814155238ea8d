"""The flat planner: B-spline motions of least effort, solved by Newton on exact derivatives, and certified.

References, each independent of the code under test: SciPy's B-splines and NumPy's Gauss-Legendre nodes for the
basis and the quadrature, central differences of the cost for its gradient and Hessian, the RK4 multiple-shooting
transcription (``plan_motion``) for the optimum, dense sampling for the limits, and the certificate's open-loop
re-simulation by adaptive Dormand-Prince for the dynamics.
"""

import pickle

import numpy as np
import pytest
from numpy.testing import assert_allclose

from twor_sym import ConvergenceError, TwoR, models
from twor_sym.errors import InvalidArgumentError, InvalidTypeError
from twor_sym.plan import certify, flat_newton, plan_motion
from twor_sym.plan.flat import FlatPlan, plan_flat
from twor_sym.plan.objectives import integrand
from twor_sym.plan.spline import basis, clamped_knots, gauss_legendre

pytestmark = pytest.mark.usefixtures("runtime_path")  # every test on the compiled and the NumPy path

START, GOAL = (1.2, 0.6), (-0.5, 1.4)  # the planning benchmark's move of the 2-R, elbow down


@pytest.fixture(scope="module")
def arm(runtime_path):
    return TwoR()


@pytest.fixture(scope="module")
def move(arm):
    return arm.ik(START, elbow="down"), arm.ik(GOAL, elbow="down")


def _dense(plan: FlatPlan, count: int = 4001) -> tuple[np.ndarray, ...]:
    return plan(np.linspace(0.0, plan.duration, count))


@pytest.mark.parametrize("degree, controls", [(3, 9), (5, 14), (7, 20)])
def test_the_basis_and_its_derivatives_are_scipys(degree, controls):
    from scipy.interpolate import BSpline

    knots = clamped_knots(1.7, controls, degree)
    inner = np.unique(knots)
    t = np.r_[np.linspace(0.0, 1.7, 53), inner, inner[1:-1] - 1e-9]  # the knots and just left of them
    ours = basis(knots, degree, t)
    spline = BSpline(knots, np.eye(controls), degree)
    for d in range(3):
        reference = (spline.derivative(d) if d else spline)(t)
        assert_allclose(ours[d], reference, atol=1e-9 * np.abs(reference).max())
    assert_allclose(ours[0].sum(axis=1), 1.0, atol=1e-14)  # a partition of unity, up to the right end


def test_gauss_legendre_is_numpys_and_exact_to_its_degree():
    knots = clamped_knots(2.0, 12, 5)
    for points in (1, 3, 5, 8):
        t, w = gauss_legendre(knots, points)
        x, v = np.polynomial.legendre.leggauss(points)
        spans = np.unique(knots)
        a, b = spans[:-1, None], spans[1:, None]
        assert_allclose(t, ((a + b) / 2 + (b - a) / 2 * x).ravel(), atol=1e-15)
        assert_allclose(w, ((b - a) / 2 * v).ravel(), atol=1e-15)
        power = 2 * points - 1  # the highest degree the rule integrates exactly
        assert np.sum(w * t**power) == pytest.approx(2.0 ** (power + 1) / (power + 1), rel=1e-13)
        t, w = gauss_legendre(np.array([0.0, 0.0, 2.0, 2.0]), points)  # one span: one degree more is not exact
        assert np.sum(w * t ** (power + 1)) != pytest.approx(2.0 ** (power + 2) / (power + 2), rel=1e-10)


def test_the_plan_meets_its_boundary_states(arm, move):
    q0, qf = move
    dq0, dqf = np.array([0.7, -0.4]), np.array([-1.1, 0.25])  # unequal, so that a swapped end shows
    plan = plan_flat(arm, q0, qf, duration=0.8, dq0=dq0, dqf=dqf)
    q, dq, _ = plan.states([0.0, 0.8])
    assert_allclose(q, [q0, qf], atol=1e-12)
    assert_allclose(dq, [dq0, dqf], atol=1e-11)
    assert plan.duration == 0.8 and plan.controls.shape == (20, 2)


def _identified(name):
    """An IdentifiedArm of a shipped arm with base parameters moved from its own (each by up to 20 %, and its drives'
    viscous and Coulomb friction 0.5 and 2 in SI units), so that a parameter read wrongly or ignored shows."""
    from twor_sym.identify import IdentifiedArm

    arm = getattr(models, name)()
    pi = arm.base_parameters() * (1 + 0.2 * np.random.default_rng(3).uniform(-1, 1, len(arm.base_parameter_names)))
    for k, p in enumerate(arm.base_parameter_names):
        pi[k] += 0.5 if p.startswith("Fv") else 2.0 if p.startswith("Fc") else 0.0
    return IdentifiedArm(arm, pi)


@pytest.mark.parametrize("name", ["twor", "puma560", "identified puma560"])
def test_the_gradient_and_the_hessian_are_the_costs_derivatives(name):
    arm = _identified("puma560") if name.startswith("identified") else getattr(models, name)()
    n, rng = arm.n, np.random.default_rng(7)
    pr = flat_newton.build_problem(arm, 0.9, 11, 5, 5, False)
    z, fixed = 0.5 * rng.normal(size=(n, 7)), 0.3 * rng.normal(size=(n, 4))
    cost, gradient, hessian, gauss_newton = flat_newton.evaluate(arm, pr, z, fixed, 2)
    step = 1e-6
    numeric_g, numeric_h = np.zeros(z.size), np.zeros((z.size, z.size))
    for i in range(z.size):
        dz = np.zeros(z.size)
        dz[i] = step
        dz = dz.reshape(z.shape)
        up, down = (flat_newton.evaluate(arm, pr, z + s * dz, fixed, 1) for s in (1, -1))
        numeric_g[i] = (up[0] - down[0]) / (2 * step)  # the cost alone: quadrature of the inverse dynamics
        numeric_h[i] = (up[1] - down[1]).ravel() / (2 * step)
    assert_allclose(gradient.ravel(), numeric_g, atol=1e-7 * np.abs(numeric_g).max())
    assert_allclose(hessian, numeric_h, atol=1e-7 * np.abs(numeric_h).max())
    # the curvature term matters here: without it the Hessian would be off by far more than the tolerance
    assert np.abs(hessian - gauss_newton()).max() > 1e-3 * np.abs(hessian).max()


def test_the_least_effort_optimum_is_the_multiple_shootings(arm, move):
    q0, qf = move
    plan = plan_flat(arm, q0, qf)
    assert plan.status == "converged" and plan.iterations >= 2
    reference = plan_motion(arm, q0, qf, objective="effort", intervals=200)
    assert plan.cost == pytest.approx(reference.cost, rel=2e-4)
    q, _, _ = plan.states(reference.t)
    assert np.abs(q - reference.q).max() < 2e-3  # the same motion (the held torques differ from a smooth one)
    # a stationary point of the cost: its central-difference gradient is a millionth of the start's
    pr = flat_newton.build_problem(arm, 1.0, 20, 5, 5, False)
    fixed = np.stack([q0, np.zeros(2), qf, np.zeros(2)], axis=1)

    def numeric_gradient(z):
        out = np.zeros(z.size)
        for i in range(z.size):
            dz = np.zeros(z.size)
            dz[i] = 1e-6
            dz = dz.reshape(z.shape)
            up, down = (flat_newton.evaluate(arm, pr, z + s * dz, fixed, 0)[0] for s in (1, -1))
            out[i] = (up - down) / 2e-6
        return out

    start = flat_newton.least_acceleration(pr, fixed)
    assert np.abs(numeric_gradient(plan.controls[2:-2].T)).max() <= 1e-6 * np.abs(numeric_gradient(start)).max()


def test_every_option_changes_the_plan_as_it_says(arm, move):
    q0, qf = move
    # nested knot vectors (each span halved): a larger space, never a higher cost
    costs = [plan_flat(arm, q0, qf, controls=c).cost for c in (12, 19, 33)]
    assert costs[0] > costs[1] > costs[2] > costs[2] * (1 - 1e-3)
    # the degree is used: a cubic differs from a septic on the same number of spans, both certified
    cubic, septic = plan_flat(arm, q0, qf, degree=3, controls=18), plan_flat(arm, q0, qf, degree=7, controls=22)
    assert cubic.degree == 3 and septic.degree == 7 and abs(cubic.cost - septic.cost) > 1e-7 * cubic.cost
    for plan in (cubic, septic):
        assert certify(plan).failures() == []
    # the quadrature is used (another rule, another optimum), and four points per span (the fewest allowed:
    # degree - 1) find the same motion as twelve to the accuracy the cost needs on this move
    four, twelve = (plan_flat(arm, q0, qf, quadrature=k) for k in (4, 12))
    assert 1e-9 < np.abs(four.controls - twelve.controls).max() < 1e-4
    assert four.cost == pytest.approx(twelve.cost, rel=1e-9) and four.quadrature == 4


def test_a_velocity_limit_holds_at_every_instant_on_its_joint_only(arm, move):
    q0, qf = move
    free = plan_flat(arm, q0, qf)
    peak = np.abs(_dense(free)[1]).max(axis=0)
    limit = np.array([np.inf, 0.8 * peak[1]])  # joint 2 only: joint 1 is read as its own entry
    plan = plan_flat(arm, q0, qf, dq_max=limit)
    _, dq, _, _ = _dense(plan)
    assert np.abs(dq[:, 1]).max() <= limit[1] * (1 + 1e-12)
    assert np.abs(dq[:, 1]).max() >= 0.97 * limit[1] and plan.active > 0  # the limit is what holds it back
    assert plan.cost > free.cost * (1 + 1e-4)
    assert plan.dq_max == (np.inf, limit[1])
    cert = certify(plan)
    assert cert.within_limits and cert.failures() == []
    swapped = plan_flat(arm, q0, qf, dq_max=limit[::-1])  # the same number on joint 1 instead: another plan
    assert np.abs(_dense(swapped)[1][:, 0]).max() <= limit[1] * (1 + 1e-12)
    assert swapped.cost != pytest.approx(plan.cost, rel=1e-6)


def test_joint_limits_hold_at_every_instant():
    arm = models.puma560()
    lo, hi = (np.array(v) for v in zip(*arm.joint_limits))
    # joint 3 starts and ends 0.02 rad inside its upper limit while the shoulder swings: its least-effort motion
    # presses on the limit (it reaches it), and stays within it at every instant
    q0 = np.array([0.0, -0.5, hi[2] - 0.02, 0.0, 0.3, 0.0])
    qf = np.array([0.9, 0.4, hi[2] - 0.02, 0.3, -0.2, 0.4])
    plan = plan_flat(arm, q0, qf, dq_max=5.0)
    q = _dense(plan)[0]
    assert (q >= lo - 1e-12).all() and (q <= hi + 1e-12).all()
    assert q[:, 2].max() >= hi[2] - 1e-6  # it goes to the limit and no further
    cert = certify(plan)
    assert cert.resimulation_error <= 1e-8 and cert.failures() == []


def test_a_warm_start_lowers_the_iterations_and_reaches_the_same_optimum(arm, move):
    q0, qf = move
    near = arm.ik(np.array(GOAL) + [0.01, 0.0], elbow="down")
    cold = plan_flat(arm, q0, near)
    neighbour = plan_flat(arm, q0, qf)
    warm = plan_flat(arm, q0, near, initial=neighbour)
    assert warm.iterations < cold.iterations
    assert warm.cost == pytest.approx(cold.cost, rel=1e-11)
    assert_allclose(warm.controls, cold.controls, atol=1e-7)


@pytest.mark.parametrize(
    "name, q0, qf, dq_max",
    [
        ("threer", [0.0, 0.0, 0.0], [1.0, 1.0, 1.0], None),
        ("puma560", [0.0, -0.3, 0.2, 0.0, 0.4, 0.0], [0.8, -0.6, 0.6, 0.5, -0.4, 0.7], 5.0),
        ("stanford", [0.0, 0.0, 0.5, 0.0, 0.0, 0.0], [0.5, 0.5, 0.8, 0.5, 0.5, 0.5], 5.0),
        ("panda", [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8], [1.0, 0.3, -0.5, -1.2, 0.6, 1.6, -0.3], None),
    ],
)
def test_every_shipped_arm_is_certified_to_1e_8_rad(name, q0, qf, dq_max):
    arm = getattr(models, name)()
    plan = plan_flat(arm, q0, qf, dq_max=dq_max)
    cert = certify(plan)
    assert cert.resimulation_error <= 1e-8, cert.resimulation_error
    assert cert.failures() == [], cert.failures()
    assert cert.cost_fine == pytest.approx(plan.cost, rel=1e-6)  # Simpson on the 1 ms grid against Gauss-Legendre
    assert cert.net_work == pytest.approx(cert.energy_change, abs=1e-6 * cert.absolute_work)
    if name == "panda":  # its description's limits are read by default (Franka's datasheet)
        assert plan.dq_max == tuple(arm.velocity_limits) and plan.tau_max == tuple(arm.effort_limits)
        assert np.abs(_dense(plan)[1]).max(axis=0).round(12).tolist() <= list(arm.velocity_limits)


def test_a_torque_limit_is_checked_not_ignored(arm, move):
    q0, qf = move
    free = plan_flat(arm, q0, qf)
    peak = np.abs(_dense(free)[3]).max(axis=0)
    limit = [np.inf, 0.9 * peak[1]]  # joint 2 only
    with pytest.raises(ConvergenceError, match=r"joint 2, above its tau_max .*method='ipopt' does"):
        plan_flat(arm, q0, qf, tau_max=limit, method="newton")
    plan = plan_flat(arm, q0, qf, tau_max=limit)  # Newton's plan breaks it: IPOPT imposes it
    tau = _dense(plan)[3]
    assert plan.method == "ipopt" and np.abs(tau[:, 1]).max() <= limit[1] * (1 + 1e-9)
    assert np.abs(tau[:, 1]).max() >= limit[1] * (1 - 1e-4)  # it presses on the limit (tightened where it overshot)
    assert np.abs(tau[:, 0]).max() > limit[1]  # joint 1 is not held to joint 2's limit
    assert plan.cost > free.cost * (1 + 1e-4)
    cert = certify(plan)
    assert cert.failures() == [] and cert.resimulation_error <= 1e-8
    loose = plan_flat(arm, q0, qf, tau_max=1.01 * peak)  # a limit Newton's plan meets: Newton's plan
    assert loose.method == "newton" and loose.tau_max == tuple(1.01 * peak) and certify(loose).within_limits


def test_bad_input_gets_a_clear_error(arm, move):
    q0, qf = move
    cases = [
        (dict(objective="work"), InvalidArgumentError, "unknown objective 'work'; allowed: effort, positive-work"),
        (dict(method="sqp"), InvalidArgumentError, "unknown method 'sqp'; allowed: newton, ipopt"),
        (dict(objective="positive-work", method="newton"), InvalidArgumentError, "least effort of a fixed"),
        (dict(duration=None, method="newton"), InvalidArgumentError, "least effort of a fixed duration only"),
        (dict(objective="time"), InvalidArgumentError, "time objective needs a free duration"),
        (dict(objective="time", duration=None), InvalidArgumentError, "needs a finite tau_max on every joint"),
        (dict(objective="electrical"), InvalidArgumentError, "needs motor = \\(R, k\\)"),
        (dict(objective="regen", eta=1.5), InvalidArgumentError, r"eta must lie in \[0, 1\]"),
        (dict(ipopt_options={"ipopt.max_iter": None}), InvalidArgumentError, "must be a number, a string"),
        (
            dict(objective="positive-work", ipopt_options={"ipopt.no_such": 1}),
            InvalidArgumentError,
            "not accepted by IPOPT: No such IPOPT option: no_such",
        ),
        (dict(degree=2), InvalidArgumentError, r"degree must be an integer in \[3, 9\]"),
        (dict(degree=5.0), InvalidArgumentError, "degree must be an integer"),
        (dict(controls=9), InvalidArgumentError, r"controls must be an integer in \[10, 500\]"),
        (dict(quadrature=3), InvalidArgumentError, r"quadrature must be an integer in \[4, 20\] for degree 5"),
        (dict(duration=-1.0), InvalidArgumentError, "duration"),
        (dict(dq0=[np.nan, 0.0]), InvalidArgumentError, "dq0 must be 2 finite numbers"),
        (dict(dq_max=[1.0, -1.0]), InvalidArgumentError, "dq_max must be positive"),
        (dict(dq0=[3.0, 0.0], dq_max=2.0), InvalidArgumentError, "dq0 = .* exceeds dq_max"),
        (dict(dq_max=0.05), ConvergenceError, "meets the joint and velocity limits"),
        (dict(max_iterations=1), ConvergenceError, "max_iterations after 1 Newton steps"),
    ]
    for options, error, message in cases:
        with pytest.raises(error, match=message):
            plan_flat(arm, q0, qf, **options)
    with pytest.raises(InvalidArgumentError, match="q0 must be 2 finite numbers"):
        plan_flat(arm, [0.0, 0.0, 0.0], qf)
    other = plan_flat(arm, q0, qf, controls=15)
    with pytest.raises(InvalidArgumentError, match="initial must be a FlatPlan of the same"):
        plan_flat(arm, q0, qf, initial=other)
    with pytest.raises(InvalidArgumentError, match=r"t must be finite times in \[0, 1\]"):
        other.states([1.5])
    with pytest.raises(InvalidTypeError, match="plan_flat needs a SerialArm"):
        plan_flat(object(), q0, qf)
    puma = models.puma560()
    with pytest.raises(InvalidArgumentError, match=r"q0\[1\] = .* outside joint 2's limits"):
        plan_flat(puma, [0.0, -1.0, 0.0, 0.0, 0.0, 0.0], [0.0] * 6)


def test_a_plan_pickles_and_evaluates_the_same(arm, move):
    q0, qf = move
    plan = plan_flat(arm, q0, qf)
    again = pickle.loads(pickle.dumps(plan))
    t = np.linspace(0.0, 1.0, 7)
    for a, b in zip(plan(t), again(t)):
        assert_allclose(a, b, rtol=0, atol=0)


def _energy_change(arm, plan):
    q, dq, _ = plan.states([0.0, plan.duration])
    energy = arm.kinetic_energy(q, dq) + arm.potential_energy(q)
    return float(energy[1] - energy[0])


def _dense_integral(plan, rate, count=40001):
    t = np.linspace(0.0, plan.duration, count)
    q, dq, ddq, tau = plan(t)
    f = rate(tau, dq)
    return float(np.sum((f[1:] + f[:-1]) / 2 * np.diff(t)))


MOTOR = ([1.0, 2.0], [2.0, 1.5])  # ohm, N m/A: unequal, so that a swapped joint shows


@pytest.mark.parametrize(
    "objective, options",
    [
        ("positive-work", {}),
        ("absolute-work", {}),
        ("regen", {"eta": 0.6}),
        ("bus", {"eta": 0.6}),
        ("electrical", {"motor": MOTOR}),
    ],
)
def test_every_energy_objective_is_its_closed_form_and_beats_its_start(arm, move, objective, options):
    q0, qf = move
    plan = plan_flat(arm, q0, qf, objective=objective, **options)
    assert plan.method == "ipopt" and plan.objective == objective and plan.eta == options.get("eta", 0.0)
    cert = certify(plan)
    assert cert.failures() == [] and cert.resimulation_error <= 1e-8
    # the cost as physics writes it: the energy change from the arm's energies, the positive parts on a dense grid
    de = _energy_change(arm, plan)
    positive = _dense_integral(plan, lambda tau, dq: np.maximum(tau * dq, 0).sum(axis=1))
    eta = options.get("eta", 0.0)
    expected = {
        "positive-work": positive,
        "absolute-work": 2 * positive - de,  # |p| = 2 max(p, 0) - p, and int sum p = dE
        "regen": (1 - eta) * positive + eta * de,  # max(p, 0) - eta max(-p, 0), per joint
        "bus": (1 - eta) * _dense_integral(plan, lambda tau, dq: np.maximum((tau * dq).sum(axis=1), 0)) + eta * de,
        "electrical": _dense_integral(
            plan,
            lambda tau, dq: np.maximum(tau * dq + np.array(MOTOR[0]) / np.array(MOTOR[1]) ** 2 * tau**2, 0).sum(axis=1),
        ),
    }[objective]
    assert plan.cost == pytest.approx(expected, rel=2e-4)
    assert cert.positive_work >= de - 1e-6 * abs(de)
    # an optimum of its own objective: below the least-effort spline it started from, costed the same way
    start = plan_flat(arm, q0, qf)
    start_cost = _dense_integral(start, lambda tau, dq: integrand(objective, tau, dq, eta, plan.motor))
    assert plan.cost < start_cost * (1 - 1e-3)


def test_positive_work_is_the_multiple_shootings_within_a_percent(arm, move):
    q0, qf = move
    flat = plan_flat(arm, q0, qf, objective="positive-work")
    reference = plan_motion(arm, q0, qf, objective="positive-work")
    assert flat.cost == pytest.approx(reference.cost, rel=1e-2)


def test_a_free_duration_and_least_time(arm, move):
    q0, qf = move
    fixed = plan_flat(arm, q0, qf, objective="positive-work")
    free = plan_flat(arm, q0, qf, objective="positive-work", duration=None, max_duration=4.0)
    assert 1.0 < free.duration <= 4.0 and free.cost <= fixed.cost  # 1 s is one of the durations it could take
    assert certify(free).failures() == []
    limits = [600.0, 300.0]
    fastest = plan_flat(arm, q0, qf, objective="time", duration=None, tau_max=limits)
    reference = plan_motion(arm, q0, qf, objective="time", duration=None, tau_max=limits)
    # the spline cannot switch the torque at once: a little slower than the held torques, never faster by more
    # than the two transcriptions' difference
    assert reference.duration * (1 - 1e-3) <= fastest.duration <= reference.duration * 1.02
    tau = _dense(fastest)[3]
    assert (np.abs(tau) <= np.array(limits) * (1 + 1e-6)).all() and (
        np.abs(tau).max(axis=0) >= 0.999 * np.array(limits)
    ).any()
    cert = certify(fastest)
    assert cert.failures() == [] and cert.cost_fine == fastest.duration


def test_an_ipopt_warm_start_lowers_the_iterations(arm, move):
    q0, qf = move
    near = arm.ik(np.array(GOAL) + [0.01, 0.0], elbow="down")
    neighbour = plan_flat(arm, q0, near, objective="positive-work")
    cold = plan_flat(arm, q0, qf, objective="positive-work")
    warm = plan_flat(arm, q0, qf, objective="positive-work", initial=neighbour)
    assert warm.iterations < cold.iterations
    assert warm.cost == pytest.approx(cold.cost, rel=1e-5)


def test_ipopts_spline_meets_moving_boundary_states_at_a_free_duration(arm, move):
    # on t / T, the boundary velocities fix the second control points through T dq0 and T dqf: a wrong scale
    # shows as a wrong velocity at the ends
    q0, qf = move
    dq0, dqf = np.array([0.6, -0.3]), np.array([-0.4, 0.9])
    plan = plan_flat(arm, q0, qf, dq0=dq0, dqf=dqf, objective="absolute-work", duration=None, max_duration=3.0)
    assert plan.method == "ipopt" and plan.duration != pytest.approx(1.0, abs=1e-3)
    q, dq, _ = plan.states([0.0, plan.duration])
    assert_allclose(q, [q0, qf], atol=1e-10)
    assert_allclose(dq, [dq0, dqf], atol=1e-9)
    assert certify(plan).failures() == []


def test_plans_certified_together_are_certified_as_alone(arm, move):
    """certify_flat re-simulates a batch of plans of the same knots at once: each certificate is the one it gets
    alone (to rounding), a plan whose torque limit breaks fails alone and in the batch, and plans of other knots
    are refused, not mixed."""
    from twor_sym.plan.certify import certify_flat

    q0, qf = move
    plans = [plan_flat(arm, q0, qf), plan_flat(arm, qf, q0), plan_flat(arm, q0, qf, objective="absolute-work")]
    together = certify_flat(plans)
    for plan, cert in zip(plans, together):
        alone = certify(plan)
        assert cert.objective == plan.objective and not cert.failures()
        for name in ("resimulation_error", "cost_fine", "positive_work", "absolute_work", "net_work"):
            assert getattr(cert, name) == pytest.approx(getattr(alone, name), rel=1e-9, abs=1e-13), name
    peak = float(np.abs(plans[1].torque(np.linspace(0, 1, 1001))).max())
    tight = certify_flat(plans, tau_max=0.9 * peak)
    assert not tight[1].within_limits and "outside the limits" in tight[1].failures()
    assert not certify(plans[1], tau_max=0.9 * peak).within_limits
    with pytest.raises(InvalidArgumentError, match="one arm, duration, degree and knot vector"):
        certify_flat([plans[0], plan_flat(arm, q0, qf, controls=12)])


def test_an_identified_arm_is_planned_flat_on_its_own_dynamics():
    """The flat planner on an IdentifiedArm (its base parameters moved, friction added): least effort by Newton and
    by IPOPT, each the optimum of the multiple-shooting transcription on the same identified dynamics (an
    independent method), and unlike the nominal arm's; its torque is the identified model's own."""
    ident = _identified("twor")
    arm = ident.arm
    q0, qf = arm.ik([1.2, 0.6], elbow="down"), arm.ik([-0.5, 1.4], elbow="down")
    reference = plan_motion(ident, q0, qf, objective="effort", intervals=200)
    nominal = plan_flat(arm, q0, qf)
    for method in ("newton", "ipopt"):
        plan = plan_flat(ident, q0, qf, method=method)
        assert plan.method == method
        assert plan.cost == pytest.approx(reference.cost, rel=2e-4), method
        assert abs(plan.cost - nominal.cost) > 1e-2 * nominal.cost
        t = np.linspace(0.05, 0.95, 7)
        q, dq, ddq, tau = plan(t)
        assert_allclose(tau, ident.inverse_dynamics(q, dq, ddq), rtol=1e-12)
        # its cost under a model: its own, the nominal arm's (higher: the optimum is the identified model's), and
        # another objective against the trapezoids of a dense sampling written here
        assert plan.cost_under(ident) == pytest.approx(plan.cost, rel=1e-12)
        assert plan.cost_under(arm) > nominal.cost * (1 + 1e-3)
        dense = np.linspace(0.0, 1.0, 40001)
        qd, dqd, _, taud = plan(dense)
        work = np.trapezoid(np.abs(taud * dqd).sum(axis=1), dense)
        # (Gauss-Legendre points across the kinks of |tau . dq|: 2e-5 of it)
        assert plan.cost_under(ident, "absolute-work") == pytest.approx(work, rel=1e-4)
    with pytest.raises(InvalidTypeError, match="needs a plan of a SerialArm"):
        certify(plan)


def test_the_rk4_transcription_stays_for_least_positive_work():
    """The case the flat transcription does not serve yet, and why plan_motion stays (compare_postures and
    twor-sym plan take it with transcription="rk4"): least positive work's optimum is a kick, a coast and a catch,
    which held torques on 50 intervals reach (certified) and the quintic B-splines approach from above by 2 %
    (the paper's move at rest, elbow up)."""
    from twor_sym.plan.certify import certified_plan

    arm = TwoR()
    q0, qf = arm.ik([2.0, 0.0], "up"), arm.ik([3**0.5 / 2, 1.5], "up")
    flat = plan_flat(arm, q0, qf, objective="positive-work")
    plan, cert = certified_plan(arm, q0, qf, objective="positive-work", intervals=50)
    assert not cert.failures() and not certify(flat).failures()
    assert cert.positive_work < flat.cost * (1 - 0.02)
    assert cert.positive_work >= cert.energy_change  # both above the rise of mechanical energy, 414.96 J


def test_a_motion_starts_a_solve_as_the_spline_nearest_to_it(arm, move):
    """initial may be a JointPolynomials: its spline reproduces a quintic exactly (a clamped quintic spline holds
    every quintic), IPOPT started there ends at the optimum the default start finds, and anything else is refused
    by name."""
    from twor_sym.motion import quintic_rest_to_rest
    from twor_sym.plan.flat import _fitted

    q0, qf = move
    quintic = quintic_rest_to_rest(q0, qf, 1.0)
    fitted = _fitted(arm, quintic, 20, 5, 5, 0.0)
    t = np.linspace(0.0, 1.0, 101)
    for ours, theirs in zip(fitted.states(t), quintic.evaluate(t)):
        assert_allclose(ours, theirs, atol=1e-10 * max(1.0, np.abs(theirs).max()))
    started = plan_flat(arm, q0, qf, objective="absolute-work", initial=quintic)
    default = plan_flat(arm, q0, qf, objective="absolute-work")
    assert started.cost == pytest.approx(default.cost, rel=1e-4)
    with pytest.raises(InvalidArgumentError, match="initial must be a FlatPlan or a JointPolynomials motion of 2"):
        plan_flat(arm, q0, qf, initial="the quintic")
    with pytest.raises(InvalidArgumentError, match="initial must be a FlatPlan or a JointPolynomials motion of 2"):
        plan_flat(arm, q0, qf, initial=quintic_rest_to_rest([0.0] * 3, [1.0] * 3, 1.0))
