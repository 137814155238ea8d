"""Optimal point-to-point motions: a CasADi Opti transcription solved by IPOPT, for any arm the runtime serves.

The motion is cut into ``intervals`` of equal length ``h = T / intervals``. The torque is held constant over each
interval (zero-order hold, as a drive applies it), and the state ``x = (q, dq)`` is carried across an interval by
``substeps`` classical Runge-Kutta steps of the generated forward dynamics (multiple shooting: the states at the
interval ends are decision variables, tied by continuity constraints). The objective's integrand is integrated
as one more state by the same Runge-Kutta steps, so the cost is evaluated at every stage of every step, never at
the nodes alone (the trap of sampling the power at the nodes: the solver then hides work between them). Velocity
and joint limits hold at every substep; torque limits on every interval.

Integrands, with the joint powers ``p_i = tau_i dq_i`` (W):

* ``effort``: ``sum tau_i^2`` (N^2 m^2 s when integrated);
* ``positive-work``: ``sum max(p_i, 0)``, the energy consumed without regeneration;
* ``absolute-work``: ``sum |p_i|``, braking costs as much as driving (what ``twor-sym paper`` reports);
* ``regen``: ``sum max(p_i, 0) - eta max(-p_i, 0)``, each drive returns a fraction ``eta`` of its braking energy;
* ``bus``: ``max(sum p_i, 0) - eta max(-sum p_i, 0)``, the drives share a DC bus: only the net power is drawn;
* ``electrical``: ``sum max(p_i + R_i / k_i^2 tau_i^2, 0)``, with copper losses (motor resistance ``R_i`` in ohm
  and torque constant ``k_i`` in N m/A referred to the joint);
* ``time``: the duration ``T`` itself (with ``duration=None``).

Every ``max(g, 0)`` is exact: at each Runge-Kutta stage a slack ``s >= g, s >= 0`` (equal to ``max(g, 0)`` at the
optimum) is integrated with the stage weights of the same Runge-Kutta step (``|p| = 2 max(p, 0) - p``). The
energy objectives start from the least-effort motion.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from twor_sym._validate import positive_number
from twor_sym.errors import ConvergenceError, InvalidArgumentError
from twor_sym.plan.failures import raise_failed_solve
from twor_sym.plan.limits import arm_limits, boundary_states, joint_bounds, per_joint_limit
from twor_sym.plan.objectives import OBJECTIVES, POSITIVE_PART, parts
from twor_sym.plan.options import Frozen, freeze_options, thaw_options
from twor_sym.plan.result import Plan

MAX_INTERVALS = 2000
# J per N^2 m^2 s: the tie-break of bus and regen. At 1e-8 IPOPT's iterations on bus ranged from 108 to 618 for
# starts that differed by rounding; at 1e-7 they are 60-90, and the optimum moves by about 3e-5 of its cost.
REGULARISATION = 1e-7
# IPOPT relaxes every bound of the problem by its bound_relax_factor (1e-8) times the bound's magnitude (at least
# one), so a planned state could lie 1e-8 beyond a joint limit (seen: the PUMA 560's joint 2 held at its lower
# limit); the limits are imposed tightened by twice that, which keeps the relaxed bound inside the arm's own.
LIMIT_MARGIN = 2e-8


def plan_motion(
    arm: Any,
    q0: Any,
    qf: Any,
    *,
    duration: float | None = 1.0,
    dq0: Any = None,
    dqf: Any = None,
    objective: str = "positive-work",
    tau_max: Any = None,
    dq_max: Any = None,
    intervals: int = 100,
    substeps: int = 4,
    eta: float = 0.0,
    motor: tuple[Any, Any] | None = None,
    initial: Plan | None = None,
    max_duration: float = 10.0,
    ipopt_options: dict[str, Any] | None = None,
) -> Plan:
    """The motion of ``arm`` from ``(q0, dq0)`` to ``(qf, dqf)`` (default: at rest) minimising ``objective``.

    ``arm`` is a ``SerialArm``, or any model with its ``n``, ``joint_limits``, ``gravity``, ``forward_dynamics``
    and ``casadi_forward_dynamics`` (``twor_sym.identify.IdentifiedArm``: an identified arm's base parameters).

    ``duration`` in s, or ``None`` for a free duration in (0, ``max_duration``]; ``tau_max`` (N m or N) and
    ``dq_max`` (rad/s or m/s), one value or one per joint (``inf``: none on that joint), by default the arm's own
    ``effort_limits`` and ``velocity_limits`` (its description's); the arm's joint limits always hold. The plan
    records the limits it was solved under (``plan.tau_max``, ``plan.dq_max``), and its certificate checks them.
    ``eta`` in [0, 1] for ``regen`` and ``bus``; ``motor = (R, k)`` (ohm, N m/A at the joint; per joint) for
    ``electrical``.
    ``initial`` warm-starts from a neighbouring plan (primal and dual values). A failed solve raises
    ``ConvergenceError`` with IPOPT's status and the best point's figures. ``ipopt_options`` are the options of
    CasADi's IPOPT interface: IPOPT's own as ``"ipopt.<name>"``, and CasADi's, nested ones too (for example
    ``{"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O1"]}}`` compiles the problem's functions with
    gcc, seconds per new problem; CasADi writes its C file and library in the working directory and removes them).
    Options that IPOPT or CasADi refuse (an unknown name, a value out of range, a linear solver this build lacks) and
    values that are not a number, a string, a bool or a list or dict of them raise ``ValueError`` naming them.
    """
    start = time.perf_counter()
    freeze_options(ipopt_options)  # refuse a malformed one before any solve
    # the limits of the arm's description, unless the caller gives others
    tau_max = arm_limits(arm, "effort_limits") if tau_max is None else tau_max
    dq_max = arm_limits(arm, "velocity_limits") if dq_max is None else dq_max
    if objective not in OBJECTIVES:
        raise InvalidArgumentError(f"unknown objective {objective!r}; allowed: {', '.join(OBJECTIVES)}")
    if objective == "time" and (
        duration is not None or tau_max is None or not np.isfinite(np.asarray(tau_max, dtype=float)).all()
    ):
        raise InvalidArgumentError(
            "the time objective needs a free duration (duration=None)"
            if duration is not None
            else "the time objective needs a finite tau_max on every joint: without them the time has no minimum"
        )
    if objective == "electrical" and motor is None:
        raise InvalidArgumentError(
            "the electrical objective needs motor = (R, k): resistance (ohm) and torque constant (N m/A)"
        )
    if initial is None and objective != "effort":
        # the other objectives start from the least-effort motion (of the same duration, or 1 s when it is free)
        guess = duration if duration is not None else min(1.0, float(max_duration))
        try:
            initial = plan_motion(
                arm,
                q0,
                qf,
                duration=guess,
                dq0=dq0,
                dqf=dqf,
                objective="effort",
                tau_max=tau_max,
                dq_max=dq_max,
                intervals=intervals,
                substeps=substeps,
                ipopt_options=ipopt_options,
            )
        except ConvergenceError as exc:
            hint = (
                f"; the torque limits tau_max = {np.round(np.atleast_1d(tau_max), 6).tolist()} N m may be below what "
                f"this move needs in {guess:g} s: raise them or lengthen the move"
                if tau_max is not None
                else ""
            )
            raise ConvergenceError(
                f"the {objective} plan starts from the least-effort motion, which could not be found ({exc}){hint}"
            ) from None
    return _solve(
        arm,
        q0,
        qf,
        duration,
        dq0,
        dqf,
        objective,
        tau_max,
        dq_max,
        intervals,
        substeps,
        eta,
        motor,
        initial,
        max_duration,
        ipopt_options,
        start,
    )


@dataclass
class _Problem:
    """A transcription built once per (arm, objective, grid, limits) and solved again for new boundary states."""

    opti: Any
    big_x: Any
    big_u: Any
    big_t: Any
    slack: Any
    total: Any
    inner: Any
    steps: Any
    start: Any
    end: Any
    length: Any
    a_pos: float


def interval_function(
    arm: Any, objective: str, substeps: int, eta: float, motor: tuple[np.ndarray, np.ndarray] | None
) -> Any:
    """One interval of the transcription, a ``casadi.Function`` ``(x, u, h) -> (x_end, smooth, states, stages)``.

    ``substeps`` RK4 steps of length ``h`` of the generated forward dynamics under the held torque ``u``. Returned:
    the end state, the substep states (for the limits), the quantities whose positive part the objective integrates
    at every stage (each bounded by a slack), and the RK4 quadrature of the objective's smooth part.
    """
    import casadi as ca

    n = arm.n
    fd = arm.casadi_forward_dynamics()
    x = ca.SX.sym("x", 2 * n)
    u = ca.SX.sym("u", n)
    hs = ca.SX.sym("h")
    _, b_lin = POSITIVE_PART[objective](eta)

    def rhs(xx: Any) -> tuple[Any, Any, Any]:
        qq, vv = xx[:n], xx[n:]
        g, lin, smooth = parts(objective, u, vv, motor)
        return ca.vertcat(vv, fd(qq, vv, u)), g, b_lin * lin + smooth

    xs, smooth_cost, states, stages = x, 0, [], []
    for _ in range(substeps):
        k1, g1, l1 = rhs(xs)
        k2, g2, l2 = rhs(xs + hs / 2 * k1)
        k3, g3, l3 = rhs(xs + hs / 2 * k2)
        k4, g4, l4 = rhs(xs + hs * k3)
        xs = xs + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        smooth_cost = smooth_cost + hs / 6 * (l1 + 2 * l2 + 2 * l3 + l4)
        states.append(xs)
        stages += [g1, g2, g3, g4]
    return ca.Function("interval", [x, u, hs], [xs, smooth_cost, ca.horzcat(*states), ca.horzcat(*stages)])


@functools.lru_cache(maxsize=32)
def _problem(
    arm: Any,
    objective: str,
    intervals: int,
    substeps: int,
    free: bool,
    eta: float,
    motor: tuple[tuple[float, ...], tuple[float, ...]] | None,
    tmax: tuple[float, ...] | None,
    vmax: tuple[float, ...] | None,
    max_duration: float,
    ipopt: Frozen,
    warm: bool = False,
) -> _Problem:
    import casadi as ca

    n = arm.n
    lo, hi = joint_bounds(arm, LIMIT_MARGIN)
    motor_arrays = None if motor is None else (np.array(motor[0]), np.array(motor[1]))
    a_pos, _ = POSITIVE_PART[objective](eta)
    step = interval_function(arm, objective, substeps, eta, motor_arrays)
    steps = step.map(intervals)

    opti = ca.Opti()
    big_x = opti.variable(2 * n, intervals + 1)
    big_u = opti.variable(n, intervals)
    start_p, end_p = opti.parameter(2 * n), opti.parameter(2 * n)
    length = None if free else opti.parameter()
    big_t = opti.variable() if length is None else length
    h = big_t / (intervals * substeps)
    x_next, smooth_costs, inner, g_all = steps(big_x[:, :-1], big_u, h)
    opti.subject_to(big_x[:, 1:] == x_next)
    opti.subject_to(big_x[:, 0] == start_p)
    opti.subject_to(big_x[:, -1] == end_p)
    if objective == "effort":
        # the torque is held over each interval, so every Runge-Kutta stage integrates the same tau.tau: the
        # quadrature is exactly (T / intervals) sum |u|^2, without the derivatives of the steps
        total = (big_t / intervals) * ca.sumsqr(big_u)
    else:
        total = ca.sum2(smooth_costs)
    slack = None
    if a_pos:
        # the positive part, exactly: a slack per stage, slack >= g and slack >= 0 (equal to max(g, 0) at the
        # optimum), integrated with the stage weights of RK4
        slack = opti.variable(g_all.shape[0], g_all.shape[1])
        opti.subject_to(ca.vec(slack) >= 0)
        opti.subject_to(ca.vec(slack) >= ca.vec(g_all))
        weights = np.tile([1.0, 2.0, 2.0, 1.0], substeps * intervals) / 6
        total = total + a_pos * h * ca.sum1(ca.mtimes(slack, ca.DM(weights)))
    qs = inner[:n, :]
    vs = inner[n:, :]
    for i in range(n):
        if np.isfinite(lo[i]):
            opti.subject_to(qs[i, :] >= lo[i])
        if np.isfinite(hi[i]):
            opti.subject_to(qs[i, :] <= hi[i])
        if vmax is not None and np.isfinite(vmax[i]):
            opti.subject_to(opti.bounded(-vmax[i], vs[i, :], vmax[i]))
        if tmax is not None and np.isfinite(tmax[i]):
            opti.subject_to(opti.bounded(-tmax[i], big_u[i, :], tmax[i]))
    if free:
        opti.subject_to(opti.bounded(1e-3, big_t, max_duration))
    # The objectives that credit braking (bus, regen) are degenerate: many motions cost exactly the energy they
    # store, and IPOPT wanders among them. A vanishing effort term (REGULARISATION J per N^2 m^2 s) picks one; the
    # reported cost leaves it out. (On positive and absolute work it made IPOPT slower: they go without.)
    tie_break = REGULARISATION * (big_t / intervals) * ca.sumsqr(big_u) if objective in ("bus", "regen") else 0
    opti.minimize(big_t if objective == "time" else total + tie_break)
    options: dict[str, Any] = {
        "show_eval_warnings": False,  # IPOPT's trial points may overflow; it backs off from them by itself
        # slack >= 0, the torque and duration limits as bounds of the variables, not as constraints: IPOPT keeps
        # them strictly feasible itself (positive work from the paper's start: 570 -> 83 iterations)
        "detect_simple_bounds": True,
        "ipopt.print_level": 0,
        "print_time": False,
        "ipopt.sb": "yes",
        "ipopt.max_iter": 3000,
        "ipopt.tol": 1e-9,
        "ipopt.mu_strategy": "adaptive",
    }
    if warm:
        # the duals given are used (without this IPOPT starts its multipliers afresh and the warm start of least
        # positive work took 197 iterations against 168 cold; with it 116)
        options["ipopt.warm_start_init_point"] = "yes"
    options.update(thaw_options(ipopt))
    opti.solver("ipopt", options)
    return _Problem(opti, big_x, big_u, big_t, slack, total, inner, steps, start_p, end_p, length, a_pos)


def _solve(
    arm: Any,
    q0: Any,
    qf: Any,
    duration: float | None,
    dq0: Any,
    dqf: Any,
    objective: str,
    tau_max: Any,
    dq_max: Any,
    intervals: int,
    substeps: int,
    eta: float,
    motor: Any,
    initial: Plan | None,
    max_duration: float,
    ipopt_options: dict[str, Any] | None,
    start: float,
) -> Plan:
    n = arm.n
    q0, qf, dq0, dqf = boundary_states(arm, q0, qf, dq0, dqf)
    if int(intervals) != intervals or not 2 <= intervals <= MAX_INTERVALS:
        raise InvalidArgumentError(f"intervals must be an integer in [2, {MAX_INTERVALS}], got {intervals!r}")
    if int(substeps) != substeps or not 1 <= substeps <= 50:
        raise InvalidArgumentError(f"substeps must be an integer in [1, 50], got {substeps!r}")
    if not 0.0 <= eta <= 1.0:
        raise InvalidArgumentError(f"eta must lie in [0, 1], got {eta!r}")
    tmax, vmax = per_joint_limit("tau_max", tau_max, n), per_joint_limit("dq_max", dq_max, n)
    tmax_used = None if tmax is None else tuple(map(float, tmax))
    vmax_used = None if vmax is None else tuple(map(float, vmax))
    if objective == "electrical":  # plan_motion checked that motor is given
        motor = (per_joint_limit("motor R", motor[0], n), per_joint_limit("motor k", motor[1], n))
    free = duration is None
    if free:
        max_duration = positive_number("max_duration", max_duration, 1e4)
    else:
        duration = positive_number("duration", duration, 1e4)

    # the duals of a neighbour of the same objective start IPOPT too (warm_start_init_point), when they fit
    duals = (
        initial is not None
        and initial.solution is not None
        and initial.solution[0].shape == (2 * n, intervals + 1)
        and initial.objective == objective
    )
    key = (
        arm,
        objective,
        int(intervals),
        int(substeps),
        free,
        float(eta),
        None if motor is None else (tuple(map(float, motor[0])), tuple(map(float, motor[1]))),
        tmax_used,
        vmax_used,
        float(max_duration),
        freeze_options(ipopt_options),
    )
    pr = _problem(*key, duals)
    if duals and initial is not None and np.size(initial.solution[2]) != pr.opti.ng:
        duals, pr = False, _problem(*key, False)
    opti, big_x, big_u, big_t, slack, total, inner, steps = (
        pr.opti,
        pr.big_x,
        pr.big_u,
        pr.big_t,
        pr.slack,
        pr.total,
        pr.inner,
        pr.steps,
    )
    a_pos = pr.a_pos
    opti.set_value(pr.start, np.concatenate([q0, dq0]))
    opti.set_value(pr.end, np.concatenate([qf, dqf]))
    if not free:
        opti.set_value(pr.length, duration)
    else:
        opti.set_initial(big_t, initial.duration if initial is not None else min(1.0, max_duration))
    opti.set_initial(opti.lam_g, 0.0)
    warm = initial is not None and initial.solution is not None and initial.solution[0].shape == (2 * n, intervals + 1)
    if warm:
        assert initial is not None
        xv, uv, lam = initial.solution
        opti.set_initial(big_x, xv)
        opti.set_initial(big_u, uv)
        if duals:
            opti.set_initial(opti.lam_g, lam)
        if slack is not None:  # the slacks start at the positive parts they bound, a little inside
            h0 = initial.duration / (intervals * substeps)
            g0 = np.asarray(steps(xv[:, :-1], uv, h0)[3])
            opti.set_initial(slack, np.maximum(g0, 0.0) + 1e-3 * max(1.0, float(np.abs(g0).max())))
    else:
        ramp = np.linspace(0.0, 1.0, intervals + 1)
        opti.set_initial(big_x, np.vstack([q0[:, None] + np.outer(qf - q0, ramp), np.zeros((n, intervals + 1))]))
        rest = arm.gravity(q0[None, :] + np.outer(ramp[:-1], qf - q0))
        opti.set_initial(big_u, rest.T)
        if slack is not None:
            opti.set_initial(slack, 1.0)
    try:
        sol = opti.solve()
    except RuntimeError as exc:
        raise_failed_solve(exc, opti, objective, total, ipopt_options)
    iterations = int(sol.stats()["iter_count"])
    stats = sol.stats()
    xv, uv = np.atleast_2d(sol.value(big_x)), np.atleast_2d(sol.value(big_u))
    if n == 1:
        xv, uv = xv.reshape(2, -1), uv.reshape(1, -1)
    t_end = float(sol.value(big_t)) if duration is None else float(duration)
    # the substep grid: the interval ends and the substeps inside, from the solution
    inner_v = np.asarray(sol.value(inner)).reshape(2 * n, -1)
    grid = np.hstack([xv[:, :1], inner_v])
    t = np.linspace(0.0, t_end, intervals * substeps + 1)
    # the cost with the exact positive parts (max(g, 0) at every stage, not the slacks) and the same quadrature
    h_end = t_end / (intervals * substeps)
    _, smooth_v, _, g_v = steps(xv[:, :-1], uv, h_end)
    weights = np.tile([1.0, 2.0, 2.0, 1.0], substeps * intervals) / 6
    cost_exact = float(np.sum(np.asarray(smooth_v))) + a_pos * h_end * float(
        np.sum(np.maximum(np.asarray(g_v), 0) @ weights)
    )
    if objective == "time":
        cost_exact = t_end
    lam = sol.value(opti.lam_g)
    return Plan(
        arm,
        objective,
        t_end,
        intervals,
        substeps,
        t,
        grid[:n].T.copy(),
        grid[n:].T.copy(),
        uv.T.copy(),
        cost_exact,
        str(stats["return_status"]),
        iterations,
        float(stats["iterations"]["inf_pr"][-1]),
        float(stats["iterations"]["inf_du"][-1]),
        time.perf_counter() - start,
        eta,
        motor,
        (xv, uv, lam),
        tau_max=tmax_used,
        dq_max=vmax_used,
    )
