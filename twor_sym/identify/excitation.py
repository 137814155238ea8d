"""Exciting trajectories: finite Fourier series per joint, optimised for the condition number of ``Y_base``.

A joint moves as (Swevers, Ganseman, Tukel, De Schutter and Van Brussel 1997)

    q_i(t) = q0_i + sum_k  a_ik / (w k) sin(w k t) - b_ik / (w k) cos(w k t),   w = 2 pi / period,

so the motion is periodic (measurements can be averaged over periods) and position, velocity and acceleration are
linear in the coefficients ``x = (q0, a, b)``. The observation matrix ``W(x)`` stacks ``Y_base`` at the sample
times; the optimiser minimises ``log cond W = log sigma_1 - log sigma_r``, whose gradient is ``J^T vec(u_1 v_1^T /
sigma_1 - u_r v_r^T / sigma_r)`` with ``J = dvec(W)/dx``, a reverse-mode product of CasADi (the generated
``base_regressor`` mapped over the samples) and ``u, v`` the singular vectors. Joint and velocity limits are linear
constraints on a grid four times finer than the samples, tightened by the most a band-limited signal can exceed its
grid values by; torque limits are nonlinear constraints on the same grid with CasADi's Jacobian of the generated
inverse dynamics. SciPy's SLSQP solves it (the ``identify`` extra), and the result is certified on a grid twenty
times finer with the runtime's NumPy inverse dynamics before it is returned.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from twor_sym._validate import positive_number
from twor_sym.arm import SerialArm
from twor_sym.errors import ConvergenceError, InvalidArgumentError


@dataclass(frozen=True)
class FourierTrajectory:
    """A periodic joint trajectory: ``offset`` (n,), ``a`` and ``b`` (n, K) (rad/s or m/s), ``period`` (s)."""

    period: float
    offset: np.ndarray
    a: np.ndarray
    b: np.ndarray

    @property
    def harmonics(self) -> int:
        """The number of harmonics K."""
        return int(self.a.shape[1])

    def __call__(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, dq, ddq)`` at the times ``t`` (s), each shape (len(t), n)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        bq, bdq, bddq = _basis(t, self.period, self.harmonics)
        x = self.coefficients
        n = self.offset.size
        return (_apply(bq, x, n), _apply(bdq, x, n), _apply(bddq, x, n))

    @property
    def coefficients(self) -> np.ndarray:
        """``x = (q0, a, b)`` per joint, shape (n, 1 + 2 K)."""
        return np.hstack([self.offset[:, None], self.a, self.b])

    @classmethod
    def from_coefficients(cls, period: float, x: np.ndarray) -> FourierTrajectory:
        """The inverse of ``coefficients``."""
        k = (x.shape[1] - 1) // 2
        return cls(float(period), x[:, 0].copy(), x[:, 1 : 1 + k].copy(), x[:, 1 + k :].copy())


def _basis(t: np.ndarray, period: float, harmonics: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows ``t``, columns ``(1, a_1..a_K, b_1..b_K)``: q, dq and ddq of one joint are ``basis @ x_i``."""
    w = 2 * np.pi / period
    k = np.arange(1, harmonics + 1)
    arg = np.outer(t, w * k)
    s, c = np.sin(arg), np.cos(arg)
    ones, zeros = np.ones((t.size, 1)), np.zeros((t.size, 1))
    bq = np.hstack([ones, s / (w * k), -c / (w * k)])
    bdq = np.hstack([zeros, c, s])
    bddq = np.hstack([zeros, -s * (w * k), c * (w * k)])
    return bq, bdq, bddq


def _starting_point(
    rng: np.random.Generator, centre: np.ndarray, half: np.ndarray, vmax: np.ndarray, fq: np.ndarray, fdq: np.ndarray
) -> np.ndarray:
    """A random start ``(n, 1 + 2K)`` about ``centre``, at 80 % of its tighter limit on the grid of ``fq``.

    The harmonics are scaled so that the tighter of the position (``|q - centre| <= half``) and velocity
    (``|dq| <= vmax``) limits is reached at 80 %.
    """
    n = centre.size
    x0 = np.zeros((n, fq.shape[1]))
    x0[:, 0] = centre
    x0[:, 1:] = rng.normal(size=(n, fq.shape[1] - 1))
    excursion = np.abs(fq @ x0.T - centre).max(axis=0)
    speed = np.abs(fdq @ x0.T).max(axis=0)
    x0[:, 1:] *= 0.8 * min(np.min(half / excursion), np.min(vmax / speed))
    return x0


def _apply(basis: np.ndarray, x: np.ndarray, n: int) -> np.ndarray:
    return basis @ x.reshape(n, -1).T


@dataclass(frozen=True)
class ExcitationResult:
    """An optimised exciting trajectory and how it was found."""

    trajectory: FourierTrajectory
    condition: float  # cond of the stacked Y_base at the samples
    initial_condition: float  # the best of the starting points
    seconds: float
    iterations: int  # over all starts
    samples: int
    status: str


def _limits(arm: SerialArm, q_limits: Any) -> tuple[np.ndarray, np.ndarray]:
    if q_limits is not None:
        lo, hi = (np.asarray(v, dtype=float) for v in np.asarray(q_limits, dtype=float).T)
    else:
        lo, hi = (np.array(v, dtype=float) for v in zip(*arm.joint_limits))
        span = np.where(np.array(arm.joint_types) == "revolute", np.pi, 0.5)
        lo, hi = np.where(np.isfinite(lo), lo, -span), np.where(np.isfinite(hi), hi, span)
    if lo.shape != (arm.n,) or not (lo < hi).all():
        raise InvalidArgumentError(f"q_limits must be {arm.n} (lower, upper) pairs with lower < upper")
    return lo, hi


def optimise_excitation(
    arm: SerialArm,
    *,
    harmonics: int = 5,
    period: float = 10.0,
    samples: int = 101,
    q_limits: Any = None,
    dq_max: Any = 3.0,
    tau_max: Any = None,
    seed: int = 0,
    starts: int = 3,
    max_iterations: int = 100,
) -> ExcitationResult:
    """A Fourier excitation of ``arm`` with a small condition number of its stacked base regressor.

    ``q_limits`` ((n, 2), rad or m; default: the arm's joint limits, or +-pi (revolute) and +-0.5 m (prismatic)
    where it has none, shrunk by 5 %), ``dq_max`` (scalar or (n,), rad/s or m/s) and ``tau_max`` (scalar or (n,),
    N m or N; default none) hold on a grid four times finer than the ``samples`` observation times spread over
    one ``period`` (s). SLSQP runs from ``starts`` random starting points (``seed``), at most ``max_iterations``
    each, and the best certified point is returned. Needs SciPy (``pip install twor-sym[identify]``).
    """
    try:
        from scipy.optimize import minimize
    except ImportError as exc:
        raise ImportError("optimise_excitation needs SciPy: pip install 'twor-sym[identify]'") from exc
    import casadi as ca

    start = time.perf_counter()
    n = arm.n
    if int(harmonics) != harmonics or not 1 <= harmonics <= 20:
        raise InvalidArgumentError(f"harmonics must be an integer in [1, 20], got {harmonics!r}")
    if int(starts) != starts or not 1 <= starts <= 100:
        raise InvalidArgumentError(f"starts must be an integer in [1, 100], got {starts!r}")
    if int(samples) != samples or not 10 <= samples <= 10_000:
        raise InvalidArgumentError(f"samples must be an integer in [10, 10000], got {samples!r}")
    period = positive_number("period", period)
    lo, hi = _limits(arm, q_limits)
    centre, half = (lo + hi) / 2, (hi - lo) / 2 * 0.95
    vmax = np.broadcast_to(np.asarray(dq_max, dtype=float), (n,))
    if not (np.isfinite(vmax).all() and (vmax > 0).all()):
        raise InvalidArgumentError("dq_max must be positive and finite (rad/s or m/s)")
    t_obs = np.linspace(0.0, period, samples, endpoint=False)
    fine = 4 * samples
    t_fine = np.linspace(0.0, period, fine, endpoint=False)
    # Between two grid points a harmonic of order <= K can exceed its grid maximum by at most a factor
    # 1 / cos(pi K / fine); the grid bounds are tightened by that factor (three times the order for the torques,
    # which hold products of the motion), and the result is certified on a grid twenty times finer still.
    tighten = np.cos(np.pi * harmonics / fine)
    tighten_tau = np.cos(min(np.pi / 4, 3 * np.pi * harmonics / fine))
    per = 1 + 2 * harmonics
    bq, bdq, bddq = _basis(t_obs, period, harmonics)
    fq, fdq, fddq = _basis(t_fine, period, harmonics)

    # The observation matrix W(x) and its Jacobian, from the generated CasADi base regressor.
    x = ca.SX.sym("x", n * per)
    xm = ca.reshape(x, per, n)  # column i: the coefficients of joint i
    q, dq, ddq = (ca.mtimes(ca.DM(b), xm).T for b in (bq, bdq, bddq))  # n x samples
    params = ca.DM(arm.params)
    yb = arm.model.casadi_function("base_regressor").map(samples)(q, dq, ddq, ca.repmat(params, 1, samples))
    r = yb.shape[1] // samples
    stacked = ca.vertcat(*ca.horzsplit(yb, r))  # (samples n) x r
    vec = ca.vec(stacked.T)  # row-major: stacked rows one after another
    observe = ca.Function("observe", [x], [vec])
    seed_w = ca.SX.sym("seed", vec.numel())
    pullback = ca.Function("pullback", [x, seed_w], [ca.jtimes(vec, x, seed_w, True)])  # J^T seed, reverse mode
    torque_fn = None
    if tau_max is not None:
        tmax = np.broadcast_to(np.asarray(tau_max, dtype=float), (n,))
        if not (np.isfinite(tmax).all() and (tmax > 0).all()):
            raise InvalidArgumentError("tau_max must be positive and finite (N m or N)")
        qf, dqf, ddqf = (ca.mtimes(ca.DM(b), xm).T for b in (fq, fdq, fddq))
        tau = arm.model.casadi_function("inverse_dynamics").map(fine)(qf, dqf, ddqf, ca.repmat(params, 1, fine))
        tvec = ca.vec(tau)  # samples-major: joint fastest
        torque_fn = ca.Function("torque", [x], [tvec, ca.jacobian(tvec, x)])
        tlim = np.tile(tmax * tighten_tau, fine)

    def unpack(v: np.ndarray) -> np.ndarray:
        return v.reshape(n, per)

    last: dict[bytes, tuple[float, np.ndarray]] = {}

    def cond_and_grad(v: np.ndarray) -> tuple[float, np.ndarray]:
        key = v.tobytes()
        if key not in last:
            w = np.asarray(observe(v)).reshape(samples * n, r)
            u, s, vt = np.linalg.svd(w, full_matrices=False)
            g = np.outer(u[:, 0], vt[0]) / s[0] - np.outer(u[:, -1], vt[-1]) / s[-1]
            last.clear()
            last[key] = (float(np.log(s[0] / s[-1])), np.asarray(pullback(v, g.ravel())).ravel())
        return last[key]

    # Linear constraints: |q - centre| <= half and |dq| <= vmax on the fine grid, per joint.
    a_rows, b_rows = [], []
    for i in range(n):
        for basis, bound, mid in ((fq, half[i] * tighten, centre[i]), (fdq, vmax[i] * tighten, 0.0)):
            block = np.zeros((basis.shape[0], n * per))
            block[:, i * per : (i + 1) * per] = basis
            a_rows += [-block, block]  # -q <= bound - mid and q <= bound + mid
            b_rows += [np.full(basis.shape[0], bound - mid), np.full(basis.shape[0], bound + mid)]
    a_lin, b_lin = np.vstack(a_rows), np.concatenate(b_rows)
    constraints = [{"type": "ineq", "fun": lambda v: b_lin - a_lin @ v, "jac": lambda v: -a_lin}]
    if torque_fn is not None:

        def torque_margin(v: np.ndarray) -> np.ndarray:
            t, _ = torque_fn(v)
            return np.concatenate([tlim - np.asarray(t).ravel(), tlim + np.asarray(t).ravel()])

        def torque_jac(v: np.ndarray) -> np.ndarray:
            _, j = torque_fn(v)
            j = np.asarray(j)
            return np.vstack([-j, j])

        constraints.append({"type": "ineq", "fun": torque_margin, "jac": torque_jac})

    def feasible(v: np.ndarray) -> bool:
        if (b_lin - a_lin @ v).min() < -1e-9:
            return False
        return torque_fn is None or torque_margin(v).min() >= -1e-9

    rng = np.random.default_rng(seed)
    best: dict[str, Any] = {"f": np.inf}

    def remember(v: np.ndarray) -> None:
        """SLSQP's iterates may leave the feasible set on the way: keep the best feasible point it visited."""
        f = cond_and_grad(v)[0]
        if f < best["f"] and feasible(v):
            best.update(x=v.copy(), f=f)

    initial, iterations, status = np.inf, 0, ""
    for _ in range(starts):
        x0 = _starting_point(rng, centre, half, vmax, fq, fdq)
        if torque_fn is not None:
            for _ in range(30):
                if torque_margin(x0.ravel()).min() >= 0:
                    break
                x0[:, 1:] *= 0.7
            else:
                raise InvalidArgumentError(
                    "no excitation within tau_max was found: the arm cannot hold its posture; raise tau_max"
                )
        f0 = cond_and_grad(x0.ravel())[0]
        initial = min(initial, float(np.exp(f0)))
        if f0 < best["f"]:
            best.update(x=x0.ravel().copy(), f=f0)
        res = minimize(
            cond_and_grad,
            x0.ravel(),
            jac=True,
            method="SLSQP",
            constraints=constraints,
            callback=remember,
            options={"maxiter": max_iterations, "ftol": 1e-6},
        )
        remember(res.x)
        iterations += int(res.nit)
        status = str(res.message)
    traj = FourierTrajectory.from_coefficients(period, unpack(best["x"]))
    t_check = np.linspace(0.0, period, 20 * fine, endpoint=False)
    check = _check_limits(arm, traj, t_check, centre - half, centre + half, vmax, tau_max)
    if check:
        raise ConvergenceError(f"the optimised excitation violates its limits ({check}); solver status: {status}")
    condition = float(np.linalg.cond(np.asarray(observe(best["x"])).reshape(samples * n, r)))
    return ExcitationResult(traj, condition, initial, time.perf_counter() - start, iterations, samples, status)


def _check_limits(
    arm: SerialArm,
    traj: FourierTrajectory,
    t: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    vmax: np.ndarray,
    tau_max: Any,
) -> str:
    """Certify the optimum independently (NumPy, the runtime's inverse dynamics): '' or what it violates."""
    q, dq, ddq = traj(t)
    tol = 1e-9
    if (q < lo - tol).any() or (q > hi + tol).any():
        return "joint limits"
    if (np.abs(dq) > vmax * (1 + tol)).any():
        return "velocity limits"
    if tau_max is not None and (np.abs(arm.inverse_dynamics(q, dq, ddq)) > np.asarray(tau_max) * (1 + tol)).any():
        return "torque limits"
    return ""
