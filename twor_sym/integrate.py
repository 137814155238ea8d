"""Simulation: integrate the generated forward dynamics under a torque law.

Two standard integrators: Dormand-Prince 5(4) with adaptive steps (``"dopri5"``, the default, the method of
MATLAB's ``ode45`` and SciPy's ``RK45``), and the classical fixed-step Runge-Kutta 4 (``"rk4"``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from twor_sym._validate import as_array, batch_shape, positive_number
from twor_sym.errors import BudgetExceededError, InvalidArgumentError


class Dynamics(Protocol):
    """What ``simulate`` needs of an arm: its number of joints and its forward dynamics on validated arrays."""

    @property
    def n(self) -> int:  # noqa: D102
        ...

    def unchecked_forward_dynamics(self) -> Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:  # noqa: D102
        ...


TorqueLaw = Callable[[float, np.ndarray, np.ndarray], Any]
METHODS = ("dopri5", "rk4")

# Dormand-Prince 5(4) tableau.
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
]
_B5 = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0])
_B4 = np.array([5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])
_E = _B5 - _B4


@dataclass(frozen=True)
class Trajectory:
    """A simulated motion, sampled at the times ``t``.

    t : ndarray, shape (N,), s
    q, dq, ddq : ndarray, shape (N, ..., n), rad (or m), per s, per s^2
    tau : ndarray, shape (N, ..., n), N m (or N), the torque applied at each sample
    steps : int, integrator steps taken (accepted)
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    steps: int


def _torque_function(torque: TorqueLaw | Any | None, shape: tuple[int, ...], n: int) -> Callable[..., np.ndarray]:
    if torque is None:
        zero = np.zeros((*shape, n))
        return lambda t, q, dq: zero
    if callable(torque):

        def law(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
            tau = as_array("torque(t, q, dq)", torque(t, q.copy(), dq.copy()), n)
            return np.broadcast_to(tau, (*shape, n)) if tau.shape != (*shape, n) else tau

        return law
    constant = np.broadcast_to(as_array("torque", torque, n), (*shape, n))
    return lambda t, q, dq: constant


MAX_STEPS = 100_000  # integrator steps a simulate call may take by default
MAX_SAMPLES = 10_000_000  # output samples (times the batch) a simulate call may hold by default


def simulate(
    arm: Dynamics,
    q0: Any,
    dq0: Any = None,
    duration: float = 1.0,
    *,
    torque: TorqueLaw | Any | None = None,
    dt: float = 0.01,
    method: str = "dopri5",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_steps: int | None = None,
    max_samples: int | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> Trajectory:
    """Integrate ``ddq = forward_dynamics(q, dq, tau(t, q, dq))`` from ``(q0, dq0)`` for ``duration`` seconds.

    Parameters
    ----------
    arm : SerialArm (any object with ``n`` and ``unchecked_forward_dynamics``)
    q0, dq0 : array_like, shape (..., n)
        Initial joint positions (rad or m) and velocities (default zero); a leading batch shape simulates many
        arms at once.
    duration : float
        Length of the simulation, s, > 0.
    torque : None, array_like (..., n), or callable ``torque(t, q, dq) -> tau``
        The applied joint torques, N m: zero, constant, or a law of time and state.
    dt : float
        Output sample spacing, s (and the fixed step of ``"rk4"``).
    method : "dopri5" or "rk4"
    rtol, atol : float
        Error tolerances of ``"dopri5"`` (relative, and absolute in rad and rad/s).
    max_steps : int, optional
        The budget of integrator steps, tried ones included (default ``MAX_STEPS``, 10^5: seconds of work on
        the compiled path): a motion that needs more (huge torques, a stiff arm) is refused with a
        ``BudgetExceededError`` at the time it reached, instead of running on for minutes.
    max_samples : int, optional
        The budget of output samples, times the batch (default ``MAX_SAMPLES``, 10^7, about 2.3 GB for a 7-joint
        arm): a ``duration / dt`` past it is refused before any memory is taken.
    progress : callable ``progress(t, duration)``, optional
        Called after each output sample, to show how far the integration got.

    Returns
    -------
    Trajectory
    """
    if method not in METHODS:
        raise InvalidArgumentError(f"unknown method {method!r}; allowed: {', '.join(repr(m) for m in METHODS)}")
    duration, dt, rtol, atol = (
        positive_number(name, value)
        for name, value in (("duration", duration), ("dt", dt), ("rtol", rtol), ("atol", atol))
    )
    n = arm.n
    q0a = as_array("q0", q0, n)
    dq0a = np.zeros(n) if dq0 is None else as_array("dq0", dq0, n)
    shape = batch_shape([("q0", q0a), ("dq0", dq0a)])
    y = np.concatenate([np.broadcast_to(q0a, (*shape, n)), np.broadcast_to(dq0a, (*shape, n))], axis=-1)
    law = _torque_function(torque, shape, n)
    # Inputs are validated above; the inner loop calls the generated functions directly (compiled when built).
    forward = arm.unchecked_forward_dynamics()

    def rhs(t: float, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q, dq = y[..., :n], y[..., n:]
        tau = law(t, q, dq)
        return np.concatenate([dq, forward(q, dq, tau)], axis=-1), tau

    max_steps = MAX_STEPS if max_steps is None else max_steps
    max_samples = MAX_SAMPLES if max_samples is None else max_samples
    for name, value in (("max_steps", max_steps), ("max_samples", max_samples)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise InvalidArgumentError(f"{name} must be a positive integer, got {value!r}")
    ratio = duration / dt
    batch = int(np.prod(shape, dtype=np.int64)) if shape else 1
    if ratio * batch > max_samples:
        raise BudgetExceededError(
            f"duration {duration:g} s at dt = {dt:g} s is {ratio:.4g} output samples x {batch} in the batch, over "
            f"the budget max_samples = {max_samples} (about {max_samples * 8 * (4 * n + 1) / 1e9:.2g} GB); raise "
            "max_samples, or use a larger dt"
        )
    count = int(round(ratio))
    if abs(count * dt - duration) > 1e-9 * duration:
        raise InvalidArgumentError(f"duration {duration} s is not a whole number of output steps dt = {dt} s")
    times = np.linspace(0.0, duration, count + 1)
    ys = np.empty((count + 1, *shape, 2 * n))
    taus = np.empty((count + 1, *shape, n))
    ddqs = np.empty((count + 1, *shape, n))
    ys[0] = y
    f, taus[0] = rhs(0.0, y)
    ddqs[0] = f[..., n:]
    steps = 0
    t = 0.0
    h = dt if method == "rk4" else min(dt, 1e-3)
    for i in range(1, count + 1):
        t_out = float(times[i])
        if method == "rk4":
            with np.errstate(all="ignore"):  # a diverging step is reported below, not as NumPy warnings
                k1 = rhs(t, y)[0]
                k2 = rhs(t + dt / 2, y + dt / 2 * k1)[0]
                k3 = rhs(t + dt / 2, y + dt / 2 * k2)[0]
                k4 = rhs(t + dt, y + dt * k3)[0]
                y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            if not np.isfinite(y).all():
                raise FloatingPointError(
                    f"the RK4 integration diverged at t = {t_out:.6g} s (fixed step dt = {dt:g} s): use a smaller dt "
                    "or method='dopri5', which adapts its step"
                )
            t = t_out
            steps += 1
            ys[i] = y
            f, taus[i] = rhs(t, y)
        else:
            t, y, h, taken, (f, taus[i]) = _dopri5_to(
                rhs, t, y, t_out, h, rtol, atol, (f, taus[i - 1]), max_steps - steps
            )
            steps += taken
            ys[i] = y
        ddqs[i] = f[..., n:]
        if progress is not None:
            progress(t_out, duration)
    return Trajectory(t=times, q=ys[..., :n], dq=ys[..., n:], ddq=ddqs, tau=taus, steps=steps)


def _dopri5_to(
    rhs: Callable[[float, np.ndarray], tuple[np.ndarray, np.ndarray]],
    t: float,
    y: np.ndarray,
    t_end: float,
    h: float,
    rtol: float,
    atol: float,
    first: tuple[np.ndarray, np.ndarray],
    budget: int = 10**18,
) -> tuple[float, np.ndarray, float, int, tuple[np.ndarray, np.ndarray]]:
    """Adaptive Dormand-Prince steps from ``t`` to exactly ``t_end``; returns ``(t_end, y, next h, steps, rhs)``.

    ``first`` is ``rhs(t, y)``; the returned ``rhs`` is ``rhs(t_end, y)``: the method's last stage is evaluated at
    the new state (first same as last), so an accepted step's seventh evaluation starts the next step.
    """
    taken = 0
    tried = 0
    while t_end - t > 1e-15 * max(1.0, abs(t_end)):
        tried += 1
        if tried > budget:
            raise BudgetExceededError(
                f"the integration used its budget of max_steps steps by t = {t:.6g} s (step {h:.3g} s): the motion "
                "is too fast or too stiff for the tolerances (huge torques?); raise max_steps, or loosen rtol and atol"
            )
        step = min(h, t_end - t)
        k = [first[0]]
        for stage in range(1, 6):
            yi = y + step * sum(a * kj for a, kj in zip(_A[stage], k) if a != 0.0)
            k.append(rhs(t + _C[stage] * step, yi)[0])
        y_new = y + step * sum(b * kj for b, kj in zip(_B5, k) if b != 0.0)
        last = rhs(t + step, y_new)  # the seventh stage: _A[6] is _B5
        k.append(last[0])
        err_vec = step * sum(e * kj for e, kj in zip(_E, k) if e != 0.0)
        scale = atol + rtol * np.maximum(np.abs(y), np.abs(y_new))
        err = float(np.sqrt(np.mean((err_vec / scale) ** 2)))
        if not np.isfinite(err):
            raise FloatingPointError(f"the integration diverged at t = {t:.6g} s (step {step:.3g} s)")
        if err <= 1.0:
            t, y, first = t + step, y_new, last
            taken += 1
            grow = 5.0 if err == 0 else min(5.0, max(0.2, 0.9 * err**-0.2))
            if step == h or grow < 1.0:
                h = step * grow
        else:
            h = step * max(0.2, 0.9 * err**-0.2)
            if h < 1e-14 * max(1.0, abs(t)):
                raise FloatingPointError(f"step size underflow at t = {t:.6g} s; the motion is too stiff or singular")
    return t_end, y, h, taken, first


def simulate_open_loop(
    arm: Dynamics,
    q0: Any,
    dq0: Any,
    duration: float,
    torque: Callable[[np.ndarray], Any],
    *,
    steps: int,
) -> tuple[Trajectory, float]:
    """Integrate under a torque that is a function of time alone, given for many times at once.

    ``torque(t)`` takes an array of times ``t`` (shape (K,), s) and returns the torques there, shape
    ``(K, ..., n)`` (the batch shape of ``q0``). It is called once, on every stage time of ``steps`` fixed
    Dormand-Prince 5 steps of ``duration / steps``, so that the loop only evaluates the forward dynamics: an
    open-loop re-simulation of a planned torque (``twor_sym.plan.certify``) costs milliseconds, not the seconds of
    a Python torque law called at every stage of ``simulate``. Returns the trajectory at the step times and the
    sum over the steps of the embedded error estimate's largest component (rad or m, and per s): the integration
    error, before the dynamics amplify it.
    """
    duration = positive_number("duration", duration)
    steps = int(steps)
    if not 1 <= steps <= MAX_STEPS:
        raise InvalidArgumentError(f"steps must be an integer in [1, {MAX_STEPS}], got {steps!r}")
    n = arm.n
    q0a, dq0a = as_array("q0", q0, n), as_array("dq0", dq0, n)
    shape = batch_shape([("q0", q0a), ("dq0", dq0a)])
    h = duration / steps
    times = np.linspace(0.0, duration, steps + 1)
    stages = (times[:-1, None] + _C[None, :6] * h).ravel()  # the six distinct stage times of every step
    all_times = np.concatenate([stages, times[-1:]])
    taus = np.asarray(torque(all_times), dtype=float)
    if taus.shape != (len(all_times), *shape, n) or not np.isfinite(taus).all():
        raise InvalidArgumentError(
            f"torque(t) must return finite torques of shape {(len(all_times), *shape, n)} for {len(all_times)} times, "
            f"got shape {taus.shape}"
        )
    forward = arm.unchecked_forward_dynamics()
    ys = np.empty((steps + 1, *shape, 2 * n))
    ddqs = np.empty((steps + 1, *shape, n))
    y = np.concatenate([np.broadcast_to(q0a, (*shape, n)), np.broadcast_to(dq0a, (*shape, n))], axis=-1)
    ys[0] = y

    def rhs(y: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return np.concatenate([y[..., n:], forward(y[..., :n], y[..., n:], tau)], axis=-1)

    f = rhs(y, taus[0])
    ddqs[0] = f[..., n:]
    error = 0.0
    with np.errstate(all="ignore"):  # a diverging step is reported below, not as NumPy warnings
        for k in range(steps):
            stage_tau = taus[6 * k : 6 * k + 6]
            kk = [f]
            for stage in range(1, 6):
                yi = y + h * sum(a * kj for a, kj in zip(_A[stage], kk) if a != 0.0)
                kk.append(rhs(yi, stage_tau[stage]))
            y = y + h * sum(b * kj for b, kj in zip(_B5, kk) if b != 0.0)
            f = rhs(y, taus[6 * k + 6])  # the seventh stage, at the next step's time
            kk.append(f)
            error += float(np.abs(h * sum(e * kj for e, kj in zip(_E, kk) if e != 0.0)).max())
            if not np.isfinite(y).all():
                raise FloatingPointError(f"the open-loop integration diverged at t = {times[k + 1]:.6g} s")
            ys[k + 1] = y
            ddqs[k + 1] = f[..., n:]
    tau_out = np.concatenate([taus[:-1:6], taus[-1:]])
    trajectory = Trajectory(t=times, q=ys[..., :n], dq=ys[..., n:], ddq=ddqs, tau=tau_out, steps=steps)
    return trajectory, error
