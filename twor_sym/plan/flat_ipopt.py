"""The flat transcription for every objective, torque limits and a free duration: a CasADi NLP solved by IPOPT.

The motion is the flat planner's (``flat.py``): one clamped B-spline per joint, the boundary states built in, the
torque exactly ``ID(q, dq, ddq)``. Here the spline lives on the normalised time ``s = t / T`` in [0, 1], so that
the duration ``T`` can be a variable: ``dq = q'(s) / T``, ``ddq = q''(s) / T^2``, and the boundary velocities fix
the second and second-to-last control points through ``T dq0`` and ``T dqf``.

Objectives as ``plan_motion`` has them (``objectives.py``: ``a sum max(g, 0) + b linear + smooth``), integrated by
Gauss-Legendre quadrature on every knot span; every ``max(g, 0)`` exact through a slack at every quadrature point
(``s >= g``, ``s >= 0``), as the multiple-shooting transcription does at its Runge-Kutta stages. Limits:

* joint and velocity limits at every instant, by the convex-hull property (linear in the control points and
  ``T``: ``|D c| <= dq_max T`` for the derivative's control points ``D c``);
* torque limits at the quadrature points and on ``TORQUE_INTERVALS`` intervals of each span, then checked every
  0.05 ms (``flat.CHECK_STEP``); where that check finds an overshoot the solve is repeated, warm, with the limit
  tightened near it (its span and the two beside) by twice the overshoot found (a bound on the torque between
  the imposed points, taken from the dense check; ``MAX_REFINEMENTS`` times at most). Doubling the imposed points
  there instead only moved the bump: 2.4e-4 -> 7e-6 of the limit in four re-solves of up to 434 iterations, on
  the 2-R's least time.

IPOPT differentiates the problem exactly (CasADi's automatic differentiation of the generated CasADi inverse
dynamics, mapped over the points); no compiler runs. The problem is built once per arm, objective, grid and
limits (some 0.1-1 s) and solved again for new boundary states and durations.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from twor_sym.errors import ConvergenceError, InvalidArgumentError
from twor_sym.plan.flat_newton import casadi_torque
from twor_sym.plan.limits import joint_bounds
from twor_sym.plan.objectives import POSITIVE_PART, parts
from twor_sym.plan.options import Frozen, thaw_options
from twor_sym.plan.spline import basis, boundary_maps, clamped_knots, derivative_controls, gauss_legendre

# plan_motion's: the tie-break of the objectives that credit braking, and the joint limits' margin under IPOPT
from twor_sym.plan.transcription import LIMIT_MARGIN, REGULARISATION

TORQUE_INTERVALS = 10  # the torque limits are imposed on this many equal intervals of each span, and the quadrature
TORQUE_MARGIN = 1e-7  # the torque limits imposed this much tighter (flat.TORQUE_TOLERANCE: the check's slack)
MIN_DURATION = 1e-3  # s: a free duration's lower bound
MAX_REFINEMENTS = 6  # re-solves with the torque-limit points where the dense check found an overshoot


@dataclass
class Nlp:
    """A built flat NLP: the IPOPT solvers (cold, and warm with the duals given), its bounds and its pieces."""

    n: int
    controls: int
    points: int  # quadrature points K
    slack_rows: int  # rows of g per point (n, or 1 for bus), 0 without positive parts
    free: bool
    knots: np.ndarray  # on [0, 1]
    free_map: np.ndarray
    fixed_map: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    build: Any  # (warm: bool) -> the nlpsol
    positive_parts: Any  # casadi.Function (x, p) -> g at the quadrature points (slack_rows, K)
    torque_rows: list[tuple[int, int, np.ndarray]]  # per limited joint: its first row of g and its points in [0, 1]
    solvers: dict[bool, Any]

    def solver(self, warm: bool) -> Any:
        """The IPOPT solver, built on first use: ``warm`` starts from given primal and dual values.

        Building one (its SX graph and derivatives) is most of a cold solve's time: 0.1-0.4 s on the 2-R, about
        2.8 s on the PUMA 560. One solver for both, started warm with zero duals when none are given, lost the
        optimum the paper's polynomial gives it (711.83 J, elbow down) for 716.04 J.
        """
        if warm not in self.solvers:
            self.solvers[warm] = self.build(warm)
        return self.solvers[warm]


@functools.lru_cache(maxsize=32)
def build_nlp(
    arm: Any,
    compiled: bool,
    controls: int,
    degree: int,
    quadrature: int,
    objective: str,
    eta: float,
    motor: tuple[tuple[float, ...], tuple[float, ...]] | None,
    free: bool,
    vmax: tuple[float, ...] | None,
    tmax: tuple[float, ...] | None,
    max_duration: float,
    ipopt: Frozen,
) -> Nlp:
    """The flat NLP of ``arm`` (see the module docstring)."""
    import casadi as ca

    n, m = arm.n, controls
    mz = m - 4
    knots = clamped_knots(1.0, controls, degree)
    free_map, fixed_map = boundary_maps(knots, degree)
    s, w = gauss_legendre(knots, quadrature)
    k = len(s)
    b = basis(knots, degree, s)
    torque = casadi_torque(arm)

    z = ca.MX.sym("z", mz, n)  # column j: joint j's free control points (vec(z) is joint-major)
    p = ca.MX.sym("p", 4 * n + (0 if free else 1))  # q0, dq0, qf, dqf (and T when it is fixed)
    duration = ca.MX.sym("T") if free else p[4 * n]
    q0, dq0, qf, dqf = (p[i * n : (i + 1) * n] for i in range(4))
    ends = ca.horzcat(q0, duration * dq0, qf, duration * dqf).T  # (4, n)
    c = ca.mtimes(ca.DM(free_map), z) + ca.mtimes(ca.DM(fixed_map), ends)  # (m, n) control points

    def states(bb: np.ndarray) -> tuple[Any, Any, Any]:
        return (
            ca.mtimes(ca.DM(bb[0]), c).T,
            ca.mtimes(ca.DM(bb[1]), c).T / duration,
            ca.mtimes(ca.DM(bb[2]), c).T / duration**2,
        )  # each (n, points)

    q, dq, ddq = states(b)
    tau = torque.map(k)(q, dq, ddq)  # (n, K)
    g, linear, smooth = parts(objective, tau, dq, None if motor is None else (np.array(motor[0]), np.array(motor[1])))
    a_pos, b_lin = POSITIVE_PART[objective](eta)
    weights = ca.DM(w)
    slack_rows = int(g.shape[0]) if a_pos else 0
    slack = ca.MX.sym("s", slack_rows, k) if a_pos else None
    total = ca.mtimes(b_lin * linear + smooth, weights)
    if slack is not None:
        total = total + a_pos * ca.sum1(ca.mtimes(slack, weights))
    if objective in ("bus", "regen"):
        total = total + REGULARISATION * ca.mtimes(ca.sum1(tau**2), weights)
    cost = duration if objective == "time" else duration * total

    constraints, lbg, ubg = [], [], []
    torque_rows: list[tuple[int, int, np.ndarray]] = []  # (first row of g, joint, the points' times in [0, 1])
    if slack is not None:
        constraints.append(ca.vec(slack - g))  # slack >= g (and >= 0 by its bounds)
        lbg.append(np.zeros(slack_rows * k))
        ubg.append(np.full(slack_rows * k, np.inf))
    lo, hi = joint_bounds(arm, LIMIT_MARGIN)
    for j in range(n):
        if np.isfinite(lo[j]) or np.isfinite(hi[j]):  # every control point within the joint's limits
            constraints.append(c[1 : m - 1, j])
            lbg.append(np.full(m - 2, lo[j]))
            ubg.append(np.full(m - 2, hi[j]))
    diff = ca.DM(derivative_controls(knots, degree))
    if vmax is not None:
        velocity = ca.mtimes(diff, c)  # (m - 1, n): q'(s)'s control points; dq = q' / T
        for j in range(n):
            if np.isfinite(vmax[j]):
                bound = vmax[j] * (1 - LIMIT_MARGIN) * duration
                constraints += [velocity[:, j] - bound, velocity[:, j] + bound]
                lbg += [np.full(m - 1, -np.inf), np.zeros(m - 1)]
                ubg += [np.zeros(m - 1), np.full(m - 1, np.inf)]
    if tmax is not None:
        spans = np.unique(knots)
        grid = np.linspace(spans[:-1], spans[1:], TORQUE_INTERVALS + 1, axis=1).ravel()
        checks = np.unique(np.r_[s, grid])
        qc, dqc, ddqc = states(basis(knots, degree, checks))
        tau_checks = torque.map(len(checks))(qc, dqc, ddqc)
        for j in range(n):
            if np.isfinite(tmax[j]):
                torque_rows.append((sum(len(b) for b in lbg), j, checks))
                constraints.append(tau_checks[j, :].T)
                lbg.append(np.full(len(checks), -tmax[j] * (1 - TORQUE_MARGIN)))
                ubg.append(np.full(len(checks), tmax[j] * (1 - TORQUE_MARGIN)))

    pieces = [ca.vec(z)] + ([ca.vec(slack)] if slack is not None else []) + ([duration] if free else [])
    x = ca.vertcat(*pieces)
    lbx = np.r_[np.full(n * mz, -np.inf), np.zeros(slack_rows * k), [MIN_DURATION] if free else []]
    ubx = np.r_[np.full(n * mz, np.inf), np.full(slack_rows * k, np.inf), [max_duration] if free else []]
    nlp = {"x": x, "p": p, "f": cost, "g": ca.vertcat(*constraints) if constraints else ca.MX(0, 1)}

    def build(warm: bool) -> Any:
        options: dict[str, Any] = {
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": 3000,
            "ipopt.tol": 1e-9,
            "ipopt.mu_strategy": "adaptive",
            # the problem as one SX graph: a third to a quarter of the MX graph's time per iteration (the 2-R's
            # least time 0.71 -> 0.20 s, the PUMA 560's least positive work 4.6 -> 1.3 s), for a longer build
            # (0.04 -> 0.36 s on the 2-R, about 2.8 s on the PUMA 560)
            "expand": True,
        }
        if warm:  # the primal and dual values given start IPOPT, its barrier small
            options.update({"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-6})

        options.update(thaw_options(ipopt))
        return ca.nlpsol("flat", "ipopt", nlp, options)

    positive = ca.Function("g", [x, p], [g if slack is not None else ca.DM.zeros(0, k)])
    return Nlp(
        n,
        m,
        k,
        slack_rows,
        free,
        knots,
        free_map,
        fixed_map,
        lbx,
        ubx,
        np.concatenate(lbg) if lbg else np.zeros(0),
        np.concatenate(ubg) if ubg else np.zeros(0),
        build,
        positive,
        torque_rows,
        {},
    )


def solve_nlp(
    nlp: Nlp,
    lbg: np.ndarray,
    ubg: np.ndarray,
    ends: np.ndarray,
    duration: float,
    start: np.ndarray,
    duals: tuple[np.ndarray, np.ndarray] | None,
    objective: str,
    ipopt_options: Any,
) -> tuple[np.ndarray, float, dict[str, Any], tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Solve from the control points ``start`` (m, n); ``(controls, duration, stats, (x, lam_x, lam_g))``.

    ``lbg`` and ``ubg``: the constraints' bounds (``nlp.lbg`` and ``nlp.ubg``, the torque rows' tightened where a
    dense check found an overshoot).
    ``ends`` is ``(q0, dq0, qf, dqf)`` stacked (4n); ``duration`` the fixed one, or the start of a free one.
    ``duals`` (``lam_x``, ``lam_g``) of a neighbouring solve of the same problem warm-start IPOPT.
    """
    n, mz = nlp.n, nlp.controls - 4
    p = np.r_[ends, [] if nlp.free else [duration]]
    z0 = start[2:-2].T.ravel()  # the free control points, joint-major
    x0 = np.r_[z0, np.zeros(nlp.slack_rows * nlp.points), [duration] if nlp.free else []]
    if nlp.slack_rows:  # the slacks start at the positive parts they bound, a little inside
        g0 = np.asarray(nlp.positive_parts(x0, p), dtype=float)
        scale = max(1.0, float(np.abs(g0).max(initial=0.0)))
        x0[n * mz : n * mz + nlp.slack_rows * nlp.points] = (np.maximum(g0, 0.0) + 1e-3 * scale).ravel(order="F")
    warm = duals is not None and duals[0].shape == x0.shape and duals[1].shape == nlp.lbg.shape
    try:
        solver = nlp.solver(warm)
    except RuntimeError as exc:  # CasADi or IPOPT refused an option when the solver was built
        found = re.search(
            r"(No such IPOPT option[^\n]*|Invalid options were detected by Ipopt|Unknown option[^\n]*)", str(exc)
        )
        reason = found.group(0) if found else str(exc).strip().splitlines()[-1]
        raise InvalidArgumentError(f"ipopt_options={ipopt_options!r} is not accepted by IPOPT: {reason}") from None
    arguments: dict[str, Any] = {"x0": x0, "p": p, "lbx": nlp.lbx, "ubx": nlp.ubx, "lbg": lbg, "ubg": ubg}
    if warm:
        assert duals is not None
        arguments.update({"lam_x0": duals[0], "lam_g0": duals[1]})
    try:
        sol = solver(**arguments)
    except RuntimeError as exc:
        try:
            status = solver.stats().get("return_status")
        except RuntimeError:  # IPOPT never started: CasADi refused an option (unknown name or wrong type)
            status = None
        if status is None:
            raise InvalidArgumentError(f"ipopt_options={ipopt_options!r} is not accepted by IPOPT: {exc}") from None
        raise ConvergenceError(f"IPOPT failed ({status}) for {objective} on the flat transcription") from None
    stats = solver.stats()
    if stats.get("return_status") == "Invalid_Option":
        raise InvalidArgumentError(
            f"ipopt_options={ipopt_options!r} is not accepted by IPOPT (status Invalid_Option: a value out of its "
            "range, or a linear solver this build does not have)"
        )
    if not stats["success"]:
        raise ConvergenceError(
            f"IPOPT did not converge ({stats['return_status']}) for {objective} on the flat transcription after "
            f"{stats['iter_count']} iterations; best point: cost {float(sol['f']):.6g}"
        )
    x = np.asarray(sol["x"]).ravel()
    z = x[: n * mz].reshape(n, mz)
    t_end = float(x[-1]) if nlp.free else duration
    ends4 = ends.reshape(4, n).T * np.array([1.0, t_end, 1.0, t_end])  # (n, 4): q0, T dq0, qf, T dqf
    controls = nlp.free_map @ z.T + nlp.fixed_map @ ends4.T
    solution = (x, np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel())
    return controls, t_end, stats, solution
