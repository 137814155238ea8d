"""Newton's method on the flat transcription of least effort, with the exact derivatives of the generated code.

The motion is ``flat.py``'s B-spline; the least-effort objective ``int |tau|^2 dt`` is integrated by
Gauss-Legendre quadrature on every knot span. Derivatives, at every quadrature point: the torque, ``d tau / d q``
and ``d tau / d dq`` from the generated ``inverse_dynamics_partials`` and ``d tau / d ddq = M(q)`` from the
generated mass matrix (compiled when built); the curvature ``sum_i tau_i d^2 tau_i / d x^2`` (``x = (q, dq,
ddq)``) by CasADi's automatic differentiation of the generated CasADi inverse dynamics, built once per arm and
evaluated by CasADi's virtual machine (no compiler runs at plan time). The gradient and the Hessian of the
objective are therefore exact, and the method is Newton's:

* without limits, the Newton step of the exact Hessian (its Gauss-Newton part where it is not positive
  definite), with a backtracking line search;
* with joint or velocity limits, a sequential quadratic programme on the same Hessian, each step a convex QP
  (CasADi's DAQP) in a trust region, under the limits as linear constraints on the control points. They are
  imposed by the convex-hull property of B-splines: every ``q(t)`` lies between its smallest and largest control
  point, and every ``dq(t)`` between those of its derivative's spline, ``p (c_{a+1} - c_a) / (t_{a+p+1} -
  t_{a+1})``. The limits therefore hold at every instant, not at check points (certified, slightly
  conservative: the optimum under them costs a little more than under pointwise limits).
"""

from __future__ import annotations

import functools
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

from twor_sym.errors import ConvergenceError
from twor_sym.plan.limits import tightened
from twor_sym.plan.spline import basis, boundary_maps, clamped_knots, derivative_controls, gauss_legendre

MAX_ITERATIONS = 100
# The reported cost of a plan: Gauss-Legendre with this many points per span, which the solve's own quadrature
# (5 points by default) can miss by 1e-5 of it on a fast move (the planar 3-R, 1 rad per joint in 1 s: 1.6e-5).
COST_POINTS = 20
# Newton stops when its predicted decrease of the cost, -g.d, is below TOLERANCE times the cost (the cost is then
# known to about that relative accuracy; the gradient is exact, so the point is the spline's optimum to it) ...
TOLERANCE = 1e-12
# ... or when STALL accepted steps in a row lowered it by less than STALL_TOLERANCE of it in all (IPOPT's tolerance
# in plan_motion is 1e-9): the cost has then converged, along a valley whose curvature is below 1e-9 of the
# largest (seen on the PUMA 560 passing its wrist singularity under velocity limits: steps of 1e-3 rad that gain
# 2e-9 of the cost each), where the motion itself is defined only as far as the cost is.
STALL, STALL_TOLERANCE = 5, 1e-8
BOUNDARY = 4  # control points per joint fixed by (q0, dq0, qf, dqf)
# The QP solver (DAQP, its tolerances set to 1e-10) meets a bound to about that; the limits are imposed tightened
# by LIMIT_MARGIN of their magnitude (at least 1), which keeps the plan inside the arm's own.
LIMIT_MARGIN = 1e-7


def casadi_torque(arm: Any) -> Any:
    """The arm's inverse dynamics as a ``casadi.Function`` ``(q, dq, ddq) -> tau``, its parameters built in.

    A ``SerialArm``'s is its generated CasADi function; another model gives its own ``casadi_inverse_dynamics()``
    (``IdentifiedArm``: the base regressor times the base parameters).
    """
    import casadi as ca

    from twor_sym.arm import SerialArm

    if not isinstance(arm, SerialArm):
        return arm.casadi_inverse_dynamics()
    inverse = arm.model.casadi_function("inverse_dynamics")
    q, dq, ddq = (ca.SX.sym(name, arm.n) for name in ("q", "dq", "ddq"))
    params = ca.DM(np.asarray(arm.params, dtype=float))
    return ca.Function("inverse_dynamics", [q, dq, ddq], [inverse(q, dq, ddq, params)], ["q", "dq", "ddq"], ["tau"])


class _Kernels:
    """The functions a solve evaluates at every quadrature point, without the checked path's overhead.

    For a ``SerialArm`` the torque, its partials and the mass matrix call the generated code directly (compiled
    when built; the inputs are the solver's own finite arrays, and a non-finite cost is a rejected trial step);
    for another model (``IdentifiedArm``) they are CasADi's automatic differentiation of its CasADi inverse
    dynamics, mapped over the points. The curvature ``d^2 (lam . ID(x)) / d x^2`` (``x = (q, dq, ddq)``) is
    CasADi's automatic differentiation of the CasADi inverse dynamics for every model, mapped over the points and
    evaluated through CasADi's buffer interface into NumPy arrays (CasADi's column-major ``(3n, K)`` is NumPy's
    row-major ``(K, 3n)``): converting its output from a ``DM`` cost more than evaluating it on the 2-R.
    """

    def __init__(self, arm: Any, points: int) -> None:
        import casadi as ca

        from twor_sym.arm import SerialArm

        n = arm.n
        self.n = n
        self.generated = isinstance(arm, SerialArm)
        if self.generated:
            self.params, self.model = np.ascontiguousarray(arm.params, dtype=float), arm.model
        inverse = casadi_torque(arm)
        x, lam = ca.SX.sym("x", 3 * n), ca.SX.sym("lam", n)
        tau = inverse(x[:n], x[n : 2 * n], x[2 * n :])
        if not self.generated:  # the torque and d tau / d x, (n, K) and (n, 3n K)
            self.first = ca.Function("first", [x], [tau, ca.densify(ca.jacobian(tau, x))]).map(points)
        hessian = ca.hessian(ca.dot(lam, tau), x)[0]
        # dense: the buffer interface writes the nonzeros only, and the ddq-ddq block is structurally zero
        self.function = ca.Function("curvature", [x, lam], [ca.densify(hessian)]).map(points)
        self.x, self.lam = np.zeros((points, 3 * n)), np.zeros((points, n))
        self.out = np.zeros((points, 3 * n, 3 * n))
        self.buffer, self.trigger = self.function.buffer()
        # CasADi's stubs declare the C++ size argument, which its Python binding takes from the memoryview itself
        self.buffer.set_arg(0, memoryview(self.x))  # type: ignore[call-arg, arg-type]
        self.buffer.set_arg(1, memoryview(self.lam))  # type: ignore[call-arg, arg-type]
        self.buffer.set_res(0, memoryview(self.out))  # type: ignore[call-arg, arg-type]
        self.lock = threading.Lock()

    def _call(self, name: str, *arrays: np.ndarray) -> np.ndarray:
        """The generated ``name`` at ``arrays`` (each (K, n)), compiled when it can be."""
        packed = [np.ascontiguousarray(a) for a in arrays]
        out = getattr(self.model.fast, name)(*packed, self.params)
        if out is NotImplemented:
            with np.errstate(all="ignore"):
                out = getattr(self.model.numpy, name)(*packed, self.params)
        return np.asarray(out)

    def torque(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """``ID(q, dq, ddq)`` at every point, (K, n)."""
        if self.generated:
            return self._call("inverse_dynamics", q, dq, ddq)
        return np.asarray(self.first(np.hstack([q, dq, ddq]).T)[0]).T

    def first_order(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(tau, d tau / d x)`` at every point: (K, n) and (K, n, 3n)."""
        if self.generated:
            d = self._call("inverse_dynamics_partials", q, dq, ddq)  # (K, 2, n, n)
            tau = self._call("inverse_dynamics", q, dq, ddq)
            return tau, np.concatenate([d[:, 0], d[:, 1], self._call("mass_matrix", q)], axis=2)
        tau, jac = self.first(np.hstack([q, dq, ddq]).T)
        k = len(q)
        return np.asarray(tau).T, np.asarray(jac).reshape(self.n, k, 3 * self.n).transpose(1, 0, 2)

    def curvature(self, x: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """``d^2 (lam_k . ID(x_k)) / d x^2`` for every point: ``x`` (K, 3n), ``lam`` (K, n) -> (K, 3n, 3n)."""
        with self.lock:  # one buffer per problem: a second thread waits
            np.copyto(self.x, x)
            np.copyto(self.lam, lam)
            self.trigger()
            return self.out.copy()  # symmetric: each point's column-major block is itself


@functools.lru_cache(maxsize=16)
def kernels(arm: Any, compiled: bool, points: int) -> _Kernels:
    """The kernels of ``arm`` on ``points`` quadrature points (built once per process: some 10-120 ms).

    ``compiled`` is ``arm.compiled`` (False for a model without one), part of the key: an equal arm on the NumPy
    path has kernels of its own.
    """
    return _Kernels(arm, points)


@dataclass
class Problem:
    """Everything about a flat transcription that does not depend on the boundary states."""

    n: int
    knots: np.ndarray
    free_basis: np.ndarray  # (3, K, mz): q, dq, ddq at the quadrature points per free control point
    fixed_basis: np.ndarray  # (3, K, 4): the same per boundary value (q0, dq0, qf, dqf)
    weights: np.ndarray  # (K,)
    free_map: np.ndarray  # (m, mz): control points from the free ones ...
    fixed_map: np.ndarray  # (m, 4): ... and from the boundary values
    rows: np.ndarray  # (r, mz): the convex-hull rows of one joint (control points, then derivative's ones)
    row_fixed: np.ndarray  # (r, 4)
    row_kind: np.ndarray  # (r,): 0 position, 1 velocity
    jacobian: np.ndarray  # (K, 3n, n mz): x_k = (q, dq, ddq) at point k per free control point (joint-major)
    qp: Any  # the QP solver of the SQP steps (None without limits)
    kernels: _Kernels


def build_problem(arm: Any, duration: float, controls: int, degree: int, quadrature: int, limited: bool) -> Problem:
    """The least-effort transcription of ``arm`` on this grid (``limited``: with the QP solver of the limits)."""
    knots = clamped_knots(duration, controls, degree)
    m = controls
    t, w = gauss_legendre(knots, quadrature)
    b = basis(knots, degree, t)
    free_map, fixed_map = boundary_maps(knots, degree)
    diff = derivative_controls(knots, degree)
    rows = np.vstack([free_map, diff @ free_map])
    row_fixed = np.vstack([fixed_map, diff @ fixed_map])
    row_kind = np.r_[np.zeros(m), np.ones(m - 1)]
    keep = np.abs(rows).max(axis=1) > 1e-12  # rows the free control points move
    qp = None
    if limited:
        import casadi as ca

        size = arm.n * (m - BOUNDARY)
        count = arm.n * int(keep.sum())
        qp = ca.conic(
            "flat_step",
            "daqp",
            {"h": ca.Sparsity.dense(size, size), "a": ca.Sparsity.dense(count, size)},
            # DAQP's own tolerances (1e-6) would let a limit be exceeded by a micro-radian per second
            {"error_on_fail": False, "daqp": {"primal_tol": 1e-10, "dual_tol": 1e-10}},
        )
    return Problem(
        arm.n,
        knots,
        np.einsum("dka,ab->dkb", b, free_map),
        np.einsum("dka,ab->dkb", b, fixed_map),
        w,
        free_map,
        fixed_map,
        rows[keep],
        row_fixed[keep],
        row_kind[keep],
        np.einsum("dka,jl->kdjla", np.einsum("dka,ab->dkb", b, free_map), np.eye(arm.n)).reshape(
            len(t), 3 * arm.n, arm.n * (m - BOUNDARY)
        ),
        qp,
        kernels(arm, getattr(arm, "compiled", False), len(t)),
    )


@functools.lru_cache(maxsize=32)
def cached_problem(
    arm: Any, compiled: bool, duration: float, controls: int, degree: int, quadrature: int, limited: bool
) -> Problem:
    """``build_problem``, once per arm (and path: ``compiled``), grid and ``limited``."""
    return build_problem(arm, duration, controls, degree, quadrature, limited)


def evaluate(arm: Any, pr: Problem, z: np.ndarray, fixed: np.ndarray, order: int) -> tuple[float, Any, Any, Any]:
    """The cost at the free control points ``z`` (n, mz), its gradient, its Hessian and its Gauss-Newton part.

    (The last as a function that forms it: the step needs it only where the Hessian is not positive definite.)

    ``order`` 0: the cost only; 1: and the gradient; 2: all four.

    With ``x_k = (q, dq, ddq)`` at quadrature point ``k``, ``J_k = d x_k / d z`` (``pr.jacobian``) and
    ``G_k = d tau / d x`` there: the gradient is ``sum_k J_k^T G_k^T lam_k`` with ``lam_k = 2 w_k tau_k``, and the
    Hessian ``sum_k J_k^T (2 w_k G_k^T G_k + d^2 (lam_k . tau) / d x^2) J_k`` (``x`` is linear in ``z``).
    """
    n, kern = pr.n, pr.kernels
    x = pr.free_basis @ z.T + pr.fixed_basis @ fixed.T  # (3, K, n)
    q, dq, ddq = x
    if order == 0:
        tau = kern.torque(q, dq, ddq)
        cost = float(pr.weights @ np.sum(tau * tau, axis=1))
        return cost if np.isfinite(cost) else np.inf, None, None, None
    tau, g_k = kern.first_order(q, dq, ddq)  # (K, n), (K, n, 3n): d tau / d x
    cost = float(pr.weights @ np.sum(tau * tau, axis=1))
    if not np.isfinite(cost):
        return np.inf, None, None, None
    lam = 2 * pr.weights[:, None] * tau  # d cost / d tau_k
    r = (lam[:, None, :] @ g_k)[:, 0, :]  # (K, 3n): d cost / d x_k
    k = len(pr.weights)
    jac = pr.jacobian  # (K, 3n, n mz)
    gradient = r.ravel() @ jac.reshape(k * 3 * n, -1)
    if order == 1:
        return cost, gradient.reshape(z.shape), None, None
    flat_jac = jac.reshape(k * 3 * n, -1)
    gauss = 2 * pr.weights[:, None, None] * (g_k.transpose(0, 2, 1) @ g_k)
    h_k = kern.curvature(x.transpose(1, 0, 2).reshape(k, 3 * n), lam) + gauss
    hessian = flat_jac.T @ (h_k @ jac).reshape(k * 3 * n, -1)

    def gauss_newton() -> np.ndarray:  # formed only where the Hessian is not positive definite
        return flat_jac.T @ (gauss @ jac).reshape(k * 3 * n, -1)

    return cost, gradient.reshape(z.shape), hessian, gauss_newton


def _model(
    hessian: np.ndarray, gauss_newton_of: Any, on_bounds: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The quadratic model of a step and its Cholesky factor: the exact Hessian where it is positive definite.

    With limits, the exact Hessian need only be positive definite along the limits the point lies on (the rows
    ``on_bounds``, each ``a.z`` at its bound): ``H + rho A^T A`` for those rows is the same model on every step
    that stays on them (``A d = 0`` there), and positive definite for a large enough ``rho`` when ``H`` is so on
    their null space (Finsler's lemma). Where neither is (far from the optimum the torques' curvature dominates),
    the Gauss-Newton part ``J^T J``, positive semi-definite, shifted by ``1e-12`` of its diagonal where it is
    singular: it was the faster start in trials (the 2-R: 7 steps against 11-13 for the exact Hessian shifted or
    with its eigenvalues' magnitudes).
    """
    try:
        return hessian, np.linalg.cholesky(hessian)
    except np.linalg.LinAlgError:
        pass
    if on_bounds is not None and len(on_bounds):
        gram = on_bounds.T @ on_bounds
        rho = float(np.abs(np.diag(hessian)).max()) / max(float(np.diag(gram).max()), 1e-300)
        for factor in (1e-2, 1.0, 1e2, 1e4):
            model = hessian + factor * rho * gram
            try:
                return model, np.linalg.cholesky(model)
            except np.linalg.LinAlgError:
                pass
    gauss_newton = gauss_newton_of()
    shift = 1e-12 * max(float(np.abs(np.diag(gauss_newton)).max()), 1e-300)
    while True:
        model = gauss_newton + shift * np.eye(len(gauss_newton))
        try:
            return model, np.linalg.cholesky(model)
        except np.linalg.LinAlgError:
            shift *= 100


def least_effort(
    arm: Any,
    ends: np.ndarray,
    duration: float,
    vmax: np.ndarray | None,
    controls: int,
    degree: int,
    quadrature: int,
    start: np.ndarray | None,
    max_iterations: int,
) -> tuple[np.ndarray, Problem, int, str, int]:
    """Newton's least-effort spline: ``(control points (m, n), problem, steps, status, active limits)``.

    ``ends`` is ``(q0, dq0, qf, dqf)`` as (n, 4); ``start`` the control points to start from (a neighbour's), or
    ``None`` for the least-acceleration spline. Raises ``ConvergenceError`` when it fails.
    """
    lo, hi = (np.array(v, dtype=float) for v in zip(*arm.joint_limits))
    limited = vmax is not None or bool(np.isfinite(lo).any() or np.isfinite(hi).any())
    pr = cached_problem(arm, getattr(arm, "compiled", False), duration, controls, degree, quadrature, limited)
    lower, upper = _row_bounds(pr, ends, lo, hi, vmax)
    z = least_acceleration(pr, ends) if start is None else start[2:-2].T.copy()
    if pr.qp is not None:
        z = _feasible(pr, z, ends, lower, upper)
    z, _, iterations, status, active = _newton(arm, pr, z, ends, lower, upper, max_iterations)
    return pr.free_map @ z.T + pr.fixed_map @ ends.T, pr, iterations, status, active


def _newton(
    arm: Any,
    pr: Problem,
    z: np.ndarray,
    fixed: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    max_iterations: int,
) -> tuple[np.ndarray, float, int, str, int]:
    """Newton's method from ``z``: ``(z, cost, accepted steps, status, active limits)``; raises when it fails.

    Without limits a line search on each step; with them a trust region (scaled by the model's diagonal) on each
    QP step, since a step cut short by a line search would stop between the limits the QP put it on, and the set
    of active limits would then be found one limit at a time.
    """
    n, mz = z.shape
    cost, gradient, hessian, gauss_newton = evaluate(arm, pr, z, fixed, 2)
    iterations, trials, status, active, radius = 0, 0, "max_iterations", 0, np.inf
    history = [cost]
    while iterations < max_iterations and trials < 3 * max_iterations:
        trials += 1
        if len(history) > STALL and history[-STALL - 1] - history[-1] <= STALL_TOLERANCE * abs(history[-1]):
            status = "cost converged"
            break
        g = gradient.ravel()
        on_bounds = None if pr.qp is None else _on_bounds(pr, z, lower, upper)
        model, factor = _model(hessian, gauss_newton, on_bounds)
        step = -np.linalg.solve(factor.T, np.linalg.solve(factor, g))
        scale = np.sqrt(np.maximum(np.diag(model), 1e-300))
        if pr.qp is not None:
            # the model's minimiser is the QP's solution when it meets every limit and the trust region
            inside = _length(step, scale) <= radius and _feasible_point(pr, z + step.reshape(n, mz), lower, upper)
            if (on_bounds is not None and len(on_bounds)) or not inside:
                step, active = _qp_step(pr, model, g, z, lower, upper, radius=radius / scale)
            else:
                active = 0
        decrease = -float(g @ step)
        if decrease <= 2 * TOLERANCE * max(abs(cost), 1e-300) and (pr.qp is None or _length(step, scale) < radius):
            status = "converged"
            break
        if pr.qp is None:
            alpha = 1.0
            while True:
                trial = z + alpha * step.reshape(n, mz)
                trial_cost = evaluate(arm, pr, trial, fixed, 0)[0]
                if trial_cost <= cost - 1e-4 * alpha * decrease or alpha < 1e-10:
                    break
                alpha /= 2
            if alpha < 1e-10:
                status = "line search failed"
                break
        else:
            predicted = decrease - 0.5 * float(step @ model @ step)
            trial = z + step.reshape(n, mz)
            trial_cost = evaluate(arm, pr, trial, fixed, 0)[0]
            ratio = (cost - trial_cost) / max(predicted, 1e-300)
            length = _length(step, scale)
            if ratio < 0.25:
                radius = 0.25 * length
            elif ratio > 0.75 and length >= 0.99 * radius:
                radius = 2 * radius
            if ratio <= 1e-4:  # rejected: the same point, a smaller region
                if radius < 1e-12:
                    status = "trust region collapsed"
                    break
                continue
        z = trial
        iterations += 1
        cost, gradient, hessian, gauss_newton = evaluate(arm, pr, z, fixed, 2)
        history.append(cost)
    if status not in ("converged", "cost converged"):
        raise ConvergenceError(
            f"plan_flat: {status} after {iterations} Newton steps (cost {cost:.9g} N^2 m^2 s); raise max_iterations "
            "or give an initial plan"
        )
    return z, cost, iterations, status, active


def _row_bounds(
    pr: Problem, fixed: np.ndarray, lo: np.ndarray, hi: np.ndarray, vmax: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """Per joint, the bounds of ``rows @ z_j``: the limits less what the boundary values contribute, (n, r)."""
    offset = fixed @ pr.row_fixed.T  # (n, r)
    v = np.full(pr.n, np.inf) if vmax is None else vmax
    low = np.where(pr.row_kind[None, :] == 0, lo[:, None], -v[:, None])
    high = np.where(pr.row_kind[None, :] == 0, hi[:, None], v[:, None])
    low, high = tightened(low, high, LIMIT_MARGIN)
    return low - offset, high - offset


def least_acceleration(pr: Problem, fixed: np.ndarray) -> np.ndarray:
    """The free control points of least ``int |ddq|^2`` (the start of a cold solve), without the limits."""
    a = pr.free_basis[2] * np.sqrt(pr.weights)[:, None]
    rhs = -(pr.fixed_basis[2] * np.sqrt(pr.weights)[:, None]) @ fixed.T  # (K, n)
    return np.linalg.lstsq(a, rhs, rcond=None)[0].T


def _feasible(pr: Problem, z: np.ndarray, fixed: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """``z`` if it meets the limits, else the nearest point that does (in the least-acceleration metric)."""
    if _feasible_point(pr, z, lower, upper):
        return z
    n, mz = z.shape
    a = pr.free_basis[2] * np.sqrt(pr.weights)[:, None]
    metric = np.kron(np.eye(n), a.T @ a)
    step, _ = _qp_step(pr, metric, np.zeros(n * mz), z, lower, upper, what="start")
    return z + step.reshape(n, mz)


def _feasible_point(pr: Problem, z: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> bool:
    """Whether the free control points ``z`` (n, mz) meet every limit (to 1e-9 relative)."""
    values = z @ pr.rows.T
    slack = 1e-9 * np.maximum(1.0, np.abs(values))
    return bool(((values >= lower - slack) & (values <= upper + slack)).all())


def _length(step: np.ndarray, scale: np.ndarray) -> float:
    """The step's length in the trust region's norm, ``max |scale_i step_i|``."""
    return float(np.abs(scale * step).max(initial=0.0))


def _on_bounds(pr: Problem, z: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The rows of the limits (on the free control points of every joint) that ``z`` lies on, (count, n mz)."""
    n, mz = z.shape
    values = z @ pr.rows.T  # (n, r)
    tight = 1e-9 * np.maximum(1.0, np.abs(values))
    at = (values <= lower + tight) | (values >= upper - tight)
    joint, row = np.nonzero(at)
    out = np.zeros((len(joint), n * mz))
    for i, (j, r) in enumerate(zip(joint, row)):
        out[i, j * mz : (j + 1) * mz] = pr.rows[r]
    return out


def _qp_step(
    pr: Problem,
    hessian: np.ndarray,
    gradient: np.ndarray,
    z: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    what: str = "step",
    radius: Any = np.inf,
) -> tuple[np.ndarray, int]:
    """The convex QP step under the limits: ``min d.H.d / 2 + g.d`` with ``lower <= rows z_j + d_j <= upper``.

    ``radius`` bounds the step's components (the trust region: one bound, or one per component).
    """
    n, mz = z.shape
    a = np.kron(np.eye(n), pr.rows)
    values = (z @ pr.rows.T).ravel()
    sol = pr.qp(
        h=hessian,
        g=gradient,
        a=a,
        lba=lower.ravel() - values,
        uba=upper.ravel() - values,
        lbx=-radius,
        ubx=radius,
    )
    if not pr.qp.stats()["success"]:
        raise ConvergenceError(
            "plan_flat: no spline of these control points meets the joint and velocity limits from these boundary "
            "states (the QP of the " + what + " is infeasible): lengthen the move, raise dq_max, or add control points"
            if what == "start"
            else f"plan_flat: the QP step failed ({pr.qp.stats()['return_status']})"
        )
    step = np.asarray(sol["x"]).ravel()
    after = values + a @ step
    tight = 1e-9 * np.maximum(1.0, np.abs(after))
    active = int(np.sum((after <= lower.ravel() + tight) | (after >= upper.ravel() - tight)))
    return step, active
