"""The flat transcription: an optimal motion as one B-spline per joint, its torque exactly the inverse dynamics.

A fully actuated arm is differentially flat: any smooth ``q(t)`` that meets the boundary states is a motion, and
its torque is exactly ``tau = ID(q, dq, ddq)``, with no integration and no dynamics constraint. Each joint's
``q(t)`` is a clamped B-spline (``spline.py``) whose first two and last two control points are fixed by the
boundary states ``(q0, dq0)`` and ``(qf, dqf)``; the free control points are the unknowns, and the objective is
integrated by Gauss-Legendre quadrature on every knot span. Two solvers, on exact derivatives, no compiler at
plan time:

* least effort of a fixed duration (``flat_newton.py``): Newton's method on the generated partials and the
  torques' curvature, joint and velocity limits as a sequential QP; milliseconds;
* every objective of ``plan_motion``, torque limits and a free duration (``flat_ipopt.py``): IPOPT on the same
  spline, a slack at every quadrature point for each positive part, started from the least-effort spline.

Least effort goes to Newton and, when its torque breaks a torque limit, to IPOPT with the limit imposed.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from twor_sym._validate import integer_in, positive_number
from twor_sym.errors import ConvergenceError, InvalidArgumentError, InvalidTypeError
from twor_sym.plan import flat_ipopt, flat_newton
from twor_sym.plan.limits import arm_limits, boundary_states, per_joint_limit
from twor_sym.plan.objectives import OBJECTIVES, integrand
from twor_sym.plan.options import freeze_options
from twor_sym.plan.spline import basis, clamped_knots, gauss_legendre

METHODS = ("newton", "ipopt")
# The spline of each joint unless a caller says otherwise (plan_flat, the map, the command line).
DEFAULT_CONTROLS, DEFAULT_DEGREE = 20, 5
# The torque limits are checked every CHECK_STEP (and at the knots), twice as densely as the certificate samples the
# plan (0.1 ms): a smooth torque cannot overshoot between samples by more than its curvature times 3e-10 s^2.
CHECK_STEP = 5e-5
# A torque within TORQUE_TOLERANCE of its limit meets it (the certificate allows 1e-6); the NLP imposes the limits
# tightened by flat_ipopt.TORQUE_MARGIN, so that what the dense check sees between the imposed points stays inside.
TORQUE_TOLERANCE = 5e-7


@dataclass(frozen=True)
class FlatPlan:
    """An optimal motion as one clamped B-spline per joint; ``plan(t)`` gives ``(q, dq, ddq, tau)``."""

    arm: Any = field(repr=False)
    objective: str
    duration: float
    degree: int
    knots: np.ndarray = field(repr=False)  # s
    controls: np.ndarray = field(repr=False)  # (controls, n): the control points, rad or m
    quadrature: int
    cost: float  # the objective of this motion: COST_POINTS Gauss-Legendre points per span (N^2 m^2 s, J or s)
    status: str
    iterations: int
    seconds: float
    active: int = 0  # Newton: limits active at the optimum (control points on a bound)
    dq_max: tuple[float, ...] | None = None
    tau_max: tuple[float, ...] | None = None
    eta: float = 0.0
    motor: tuple[np.ndarray, np.ndarray] | None = None
    method: str = "newton"
    solution: Any = field(default=None, repr=False)  # IPOPT's primal and dual values, to warm-start a neighbour

    def states(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, dq, ddq)`` at the times ``t`` in [0, duration] (s), each (len(t), n)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.ndim != 1 or not np.isfinite(t).all() or (t < 0).any() or (t > self.duration * (1 + 1e-12)).any():
            raise InvalidArgumentError(f"t must be finite times in [0, {self.duration:g}] s")
        b = basis(self.knots, self.degree, np.minimum(t, self.duration))
        q, dq, ddq = (b[d] @ self.controls for d in range(3))
        return q, dq, ddq

    def __call__(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(q, dq, ddq, tau)`` at the times ``t``: the spline and its torque ``ID(q, dq, ddq)``."""
        q, dq, ddq = self.states(t)
        return q, dq, ddq, self.arm.inverse_dynamics(q, dq, ddq)

    def torque(self, t: Any) -> np.ndarray:
        """The torque at the times ``t`` (s), shape (len(t), n): exactly ``ID(q(t), dq(t), ddq(t))``."""
        return self(t)[3]

    def cost_under(self, model: Any, objective: str | None = None) -> float:
        """The objective of this motion with the torques of ``model`` (its ``inverse_dynamics``) on it.

        The same quadrature as ``cost`` (``COST_POINTS`` Gauss-Legendre points a knot span): a plan of an
        ``IdentifiedArm`` costed on the arm it stands for, or under another objective.
        """
        objective = self.objective if objective is None else objective
        if objective not in OBJECTIVES:
            raise InvalidArgumentError(f"unknown objective {objective!r}; allowed: {', '.join(OBJECTIVES)}")
        if objective == "time":
            return self.duration
        _, b, w = _grid(self.duration, len(self.controls), self.degree, "cost")
        q, dq, ddq = (b[d] @ self.controls for d in range(3))
        return float(w @ integrand(objective, model.inverse_dynamics(q, dq, ddq), dq, self.eta, self.motor))


def plan_flat(
    arm: Any,
    q0: Any,
    qf: Any,
    *,
    duration: float | None = 1.0,
    dq0: Any = None,
    dqf: Any = None,
    objective: str = "effort",
    dq_max: Any = None,
    tau_max: Any = None,
    eta: float = 0.0,
    motor: tuple[Any, Any] | None = None,
    controls: int = DEFAULT_CONTROLS,
    degree: int = DEFAULT_DEGREE,
    quadrature: int | None = None,
    initial: Any = None,
    max_duration: float = 10.0,
    max_iterations: int = flat_newton.MAX_ITERATIONS,
    method: str | None = None,
    ipopt_options: dict[str, Any] | None = None,
) -> FlatPlan:
    """The motion of ``arm`` from ``(q0, dq0)`` to ``(qf, dqf)`` (default: at rest) minimising ``objective``.

    The objectives, ``eta``, ``motor``, ``duration`` (``None``: free, in (0, ``max_duration``]) and ``tau_max``
    are ``plan_motion``'s. ``controls`` control points per joint (four of them fixed by the boundary states),
    ``degree`` in [3, 9], ``quadrature`` Gauss-Legendre points per knot span, in [degree - 1, 20] (default: 5, or
    degree - 1 if more). ``dq_max`` (rad/s or m/s, one value or one per joint, by default the arm's
    ``velocity_limits``) and the arm's joint limits hold at every instant (the convex-hull bounds of
    ``flat_newton``); ``tau_max`` (default the arm's ``effort_limits``) is imposed at the quadrature points and on
    10 intervals of each knot span, checked every 0.05 ms, and tightened where that check finds an overshoot.

    ``method``: ``"newton"`` (least effort of a fixed duration only; a plan that breaks ``tau_max`` is refused
    with ``ConvergenceError``), ``"ipopt"``, or by default Newton for least effort (IPOPT when its plan breaks
    ``tau_max``) and IPOPT for the rest, started from the least-effort spline. ``initial`` warm-starts from a
    plan of the same controls and degree (its control points, and for IPOPT its duals when it solved the same
    problem), or from a motion (``JointPolynomials``: the spline nearest to it; IPOPT then starts there).
    ``max_iterations`` bounds Newton's steps; ``ipopt_options`` are CasADi's IPOPT options, as ``plan_motion``
    takes them. The first solve for an arm builds its kernels (Newton: 10-120 ms; IPOPT: its NLP as one SX graph,
    0.4 s for the 2-R, about 3 s for the PUMA 560), once per process and problem; no compiler runs.
    """
    start = time.perf_counter()
    from twor_sym.arm import SerialArm

    if not isinstance(arm, SerialArm) and not callable(getattr(arm, "casadi_inverse_dynamics", None)):
        raise InvalidTypeError(
            f"plan_flat needs a SerialArm (its generated derivatives) or a model with casadi_inverse_dynamics "
            f"(IdentifiedArm), got {type(arm).__name__}"
        )
    if objective not in OBJECTIVES:
        raise InvalidArgumentError(f"unknown objective {objective!r}; allowed: {', '.join(OBJECTIVES)}")
    if method is not None and method not in METHODS:
        raise InvalidArgumentError(f"unknown method {method!r}; allowed: {', '.join(METHODS)} (or None)")
    n = arm.n
    q0, qf, dq0, dqf = boundary_states(arm, q0, qf, dq0, dqf)
    free = duration is None
    if free:
        max_duration = positive_number("max_duration", max_duration, 1e4)
    else:
        duration = positive_number("duration", duration, 1e4)
    knots = clamped_knots(1.0, controls, degree)  # checks controls and degree
    degree = int(degree)
    controls = len(knots) - degree - 1
    # fewer points than degree - 1 per span do not integrate even a constant-inertia arm's (M ddq)^2 exactly (a
    # polynomial of degree 2 (degree - 2)): with one, the spline can zero the torque at every point and the cost
    quadrature = integer_in(
        "quadrature",
        max(5, degree - 1) if quadrature is None else quadrature,
        degree - 1,
        20,
        f" for degree {degree} (Gauss-Legendre exact on (M ddq)^2)",
    )
    max_iterations = integer_in("max_iterations", max_iterations, 1, 100_000)
    if not isinstance(eta, (int, float)) or isinstance(eta, bool) or not 0.0 <= eta <= 1.0:
        raise InvalidArgumentError(f"eta must lie in [0, 1], got {eta!r}")
    frozen = freeze_options(ipopt_options)
    vmax = per_joint_limit("dq_max", arm_limits(arm, "velocity_limits") if dq_max is None else dq_max, n)
    tmax = per_joint_limit("tau_max", arm_limits(arm, "effort_limits") if tau_max is None else tau_max, n)
    for name, value in (("dq0", dq0), ("dqf", dqf)):
        if vmax is not None and (np.abs(value) > vmax).any():
            raise InvalidArgumentError(f"{name} = {value.tolist()} exceeds dq_max = {vmax.tolist()}")
    if objective == "time" and (not free or tmax is None or not np.isfinite(tmax).all()):
        raise InvalidArgumentError(
            "the time objective needs a free duration (duration=None)"
            if not free
            else "the time objective needs a finite tau_max on every joint: without them the time has no minimum"
        )
    if objective == "electrical":
        if motor is None:
            raise InvalidArgumentError(
                "the electrical objective needs motor = (R, k): resistance (ohm) and torque constant (N m/A)"
            )
        motor = (per_joint_limit("motor R", motor[0], n), per_joint_limit("motor k", motor[1], n))
    if method == "newton" and (objective != "effort" or free):
        raise InvalidArgumentError("method='newton' solves least effort of a fixed duration only; use 'ipopt'")
    if initial is not None and not isinstance(initial, FlatPlan):
        initial = _fitted(arm, initial, controls, degree, quadrature, start)
    if initial is not None and (initial.controls.shape != (controls, n) or initial.degree != degree):
        raise InvalidArgumentError(
            "initial must be a FlatPlan of the same arm, controls and degree (its control points start this solve), "
            "or a motion (a JointPolynomials)"
        )
    ends = np.stack([q0, dq0, qf, dqf], axis=1)  # (n, 4)
    if duration is not None:
        guess = float(duration)
    else:  # a free duration starts from the neighbour's, or 1 s
        guess = initial.duration if initial is not None else min(1.0, max_duration)
    common = (controls, degree, quadrature)
    newton_first = method != "ipopt" and objective == "effort" and not free
    if newton_first or initial is None:
        # least effort by Newton: the answer, or the start of IPOPT
        neighbour = None if initial is None else initial.controls  # the same path at another pace, if need be
        c, _, iterations, status, active = flat_newton.least_effort(
            arm, ends, guess, vmax, *common, neighbour, max_iterations
        )
        plan = _plan(arm, "effort", guess, c, common, status, iterations, start, active, vmax, tmax, 0.0, None)
        _, _, over = _torque_check(plan, tmax)
        if newton_first and over is None:
            return plan
        if method == "newton":
            assert over is not None and tmax is not None
            j, value = over
            raise ConvergenceError(
                f"the least-effort spline needs {value:.6g} on joint {j + 1}, above its tau_max {tmax[j]:g} "
                "(method='newton' does not impose torque limits; method='ipopt' does), or lengthen the move"
            )
        initial = plan
    return _ipopt(
        arm,
        objective,
        free,
        guess,
        ends,
        initial,
        common,
        vmax,
        tmax,
        eta,
        motor,
        max_duration,
        frozen,
        ipopt_options,
        start,
    )


def _ipopt(
    arm: Any,
    objective: str,
    free: bool,
    guess: float,
    ends: np.ndarray,
    initial: FlatPlan,
    common: tuple[int, int, int],
    vmax: np.ndarray | None,
    tmax: np.ndarray | None,
    eta: float,
    motor: Any,
    max_duration: float,
    frozen: Any,
    ipopt_options: Any,
    start: float,
) -> FlatPlan:
    """IPOPT on the flat NLP from ``initial``, re-solved with denser torque limits where the dense check overshoots."""
    controls, degree, quadrature = common
    motor_key = None if motor is None else (tuple(map(float, motor[0])), tuple(map(float, motor[1])))
    vkey = None if vmax is None else tuple(map(float, vmax))
    tkey = None if tmax is None else tuple(map(float, tmax))
    duals = None
    if initial.solution is not None and initial.objective == objective and initial.method == "ipopt":
        duals = initial.solution[1:]
    start_controls, duration = initial.controls, initial.duration if free else guess
    iterations = 0
    nlp = flat_ipopt.build_nlp(
        arm,
        getattr(arm, "compiled", False),
        *common,
        objective,
        float(eta),
        motor_key,
        free,
        vkey,
        tkey,
        max_duration,
        frozen,
    )
    lbg, ubg = nlp.lbg.copy(), nlp.ubg.copy()
    for _ in range(flat_ipopt.MAX_REFINEMENTS + 1):
        c, t_end, stats, solution = flat_ipopt.solve_nlp(
            nlp, lbg, ubg, ends.T.ravel(), duration, start_controls, duals, objective, ipopt_options
        )
        iterations += int(stats["iter_count"])
        plan = _plan(
            arm, objective, t_end, c, common, str(stats["return_status"]), iterations, start, 0, vmax, tmax, eta,
            motor, "ipopt", solution,
        )  # fmt: skip
        over_at, over_excess, over = _torque_check(plan, tmax)
        if over is None:
            return plan
        # where it overshoots, the limit tightened by twice the overshoot near there (doubling the points there
        # only moved the bump beside them: flat_ipopt's docstring)
        assert tmax is not None
        spans = np.unique(nlp.knots)
        peak_span = np.clip(np.searchsorted(spans, over_at / t_end, side="right") - 1, 0, len(spans) - 2)
        for first, joint, points in nlp.torque_rows:
            point_span = np.clip(np.searchsorted(spans, points, side="right") - 1, 0, len(spans) - 2)
            for index, excess in zip(peak_span, over_excess[:, joint]):
                if excess > 0:  # its span and the two beside it (a peak at a knot straddles two)
                    rows = first + np.nonzero(np.abs(point_span - index) <= 1)[0]
                    ubg[rows] -= 2 * excess * tmax[joint]
                    lbg[rows] = -ubg[rows]
        # re-solved from this solution; with its duals only where the warm solver is built already (building
        # a second solver costs more than the iterations it saves: 0.4 s on the 2-R, 2.8 s on the PUMA 560)
        start_controls, duration = c, t_end
        duals = solution[1:] if True in nlp.solvers else None
    assert over is not None and tmax is not None
    j, value = over
    raise ConvergenceError(
        f"the flat plan exceeds tau_max on joint {j + 1} ({value:.9g} > {tmax[j]:.9g}) between its check points "
        f"after {flat_ipopt.MAX_REFINEMENTS} refinements; add control points"
    )


def _plan(
    arm: Any,
    objective: str,
    duration: float,
    c: np.ndarray,
    common: tuple[int, int, int],
    status: str,
    iterations: int,
    start: float,
    active: int,
    vmax: np.ndarray | None,
    tmax: np.ndarray | None,
    eta: float,
    motor: Any,
    method: str = "newton",
    solution: Any = None,
) -> FlatPlan:
    """The plan of the control points ``c`` (m, n) over ``duration``, its cost by ``COST_POINTS`` Gauss points."""
    controls, degree, quadrature = common
    knots, b, w = _grid(duration, controls, degree, "cost")
    q, dq, ddq = (b[d] @ c for d in range(3))
    tau = arm.inverse_dynamics(q, dq, ddq)
    cost = duration if objective == "time" else float(w @ integrand(objective, tau, dq, eta, motor))
    return FlatPlan(
        arm,
        objective,
        float(duration),
        degree,
        knots,
        c,
        quadrature,
        cost,
        status,
        iterations,
        time.perf_counter() - start,
        active,
        None if vmax is None else tuple(map(float, vmax)),
        None if tmax is None else tuple(map(float, tmax)),
        float(eta),
        motor,
        method,
        solution,
    )


def _fitted(arm: Any, motion: Any, controls: int, degree: int, quadrature: int, start: float) -> FlatPlan:
    """A motion (``duration`` and ``evaluate(t) -> (q, dq, ddq)``) as the spline nearest to it, to start a solve.

    The control points are the least-squares fit of ``q`` on ten points a control point; a polynomial of at most
    ``degree`` is reproduced exactly (a clamped spline contains every polynomial of its degree).
    """
    from twor_sym.motion import JointPolynomials

    if not isinstance(motion, JointPolynomials) or motion.n != arm.n:
        raise InvalidArgumentError(
            f"initial must be a FlatPlan or a JointPolynomials motion of {arm.n} joints, got {type(motion).__name__}"
        )
    knots = clamped_knots(motion.duration, controls, degree)
    t = np.linspace(0.0, motion.duration, 10 * controls)
    c = np.linalg.lstsq(basis(knots, degree, t, 0)[0], motion.evaluate(t)[0], rcond=None)[0]
    common = (controls, degree, quadrature)
    return _plan(arm, "effort", motion.duration, c, common, "fitted", 0, start, 0, None, None, 0.0, None, "fit")


@functools.lru_cache(maxsize=64)
def _grid(duration: float, controls: int, degree: int, kind: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(knots, basis, weights)`` of a plan's ``"cost"`` or ``"check"`` points.

    Cost: ``COST_POINTS`` Gauss-Legendre points per span; check: every ``CHECK_STEP`` and the knots (the third
    item is then the times themselves).
    """
    knots = clamped_knots(duration, controls, degree)
    if kind == "cost":
        t, w = gauss_legendre(knots, flat_newton.COST_POINTS)
    else:
        t = w = np.union1d(np.linspace(0.0, duration, int(np.ceil(duration / CHECK_STEP)) + 1), knots)
    return knots, basis(knots, degree, t), w


def _torque_check(plan: FlatPlan, tmax: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, tuple[int, float] | None]:
    """Where the torque exceeds ``tmax`` (by ``TORQUE_TOLERANCE`` of it) on the check times.

    ``(times, excess, (joint, largest |tau|))``: the times (s) of the local maxima of the excess ``|tau| / tmax - 1``
    over the tolerance, the excess of every joint there (P, n), and the worst joint; ``(empty, empty, None)`` when
    the limits hold (or there are none).
    """
    if tmax is None:
        return np.zeros(0), np.zeros((0, plan.controls.shape[1])), None
    _, b, t = _grid(plan.duration, len(plan.controls), plan.degree, "check")
    c = plan.controls
    tau = np.abs(plan.arm.inverse_dynamics(b[0] @ c, b[1] @ c, b[2] @ c))
    excess = tau / tmax - 1.0  # (len(t), n)
    if (excess <= TORQUE_TOLERANCE).all():
        return np.zeros(0), np.zeros((0, len(tmax))), None
    padded = np.pad(excess, ((1, 1), (0, 0)), constant_values=-np.inf)
    peaks = ((excess > TORQUE_TOLERANCE) & (excess >= padded[:-2]) & (excess >= padded[2:])).any(axis=1)
    j = int(np.argmax(excess.max(axis=0)))
    return t[peaks], np.maximum(excess[peaks], 0.0), (j, float(tau[:, j].max()))
