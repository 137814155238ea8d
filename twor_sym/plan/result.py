"""``Plan``: a solved motion, with the torques per interval, the states of every substep and how it was solved."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from twor_sym.errors import InvalidArgumentError
from twor_sym.plan.objectives import exact_cost


@dataclass(frozen=True)
class Plan:
    """A solved motion: the torques per interval and the states of every Runge-Kutta substep."""

    arm: Any = field(repr=False)  # the model it was solved for (a SerialArm, or an IdentifiedArm)
    objective: str
    duration: float
    intervals: int
    substeps: int
    t: np.ndarray  # (intervals * substeps + 1,), s: the substep grid
    q: np.ndarray  # (len(t), n), rad or m
    dq: np.ndarray  # (len(t), n)
    tau: np.ndarray  # (intervals, n), N m or N, held over each interval
    cost: float  # the solver's value of the objective (exact integrand, the same quadrature), J or N^2 m^2 s or s
    status: str
    iterations: int
    primal_infeasibility: float
    dual_infeasibility: float
    seconds: float
    eta: float = 0.0
    motor: tuple[np.ndarray, np.ndarray] | None = None
    solution: Any = field(default=None, repr=False)  # primal and dual values, to warm-start a neighbour
    tau_max: tuple[float, ...] | None = None  # the torque limits it was solved under (inf: none on that joint)
    dq_max: tuple[float, ...] | None = None  # the velocity limits it was solved under

    def torque(self, t: Any) -> np.ndarray:
        """The held torque at the times ``t`` (s), shape (len(t), n)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.clip((t / self.duration * self.intervals).astype(int), 0, self.intervals - 1)
        return self.tau[k]

    def cost_under(self, model: Any, objective: str | None = None, per_interval: int = 40) -> float:
        """The objective of this motion with the torques of ``model`` (its ``inverse_dynamics``) on it.

        Each interval is integrated on its own (``per_interval`` trapezoids between its ends, where the held torque
        jumps), so the jumps of the power at the interval ends cost no accuracy.
        """
        objective = self.objective if objective is None else objective
        if objective == "time":
            return self.duration
        h = self.duration / self.intervals
        total = 0.0
        for k in range(self.intervals):
            t = np.linspace(k * h, (k + 1) * h, per_interval + 1)
            t[-1] = np.nextafter(t[-1], t[0])  # the right end as the limit from inside the interval
            q, dq, ddq, _ = self(t)
            total += exact_cost(objective, t, model.inverse_dynamics(q, dq, ddq), dq, self.eta, self.motor)
        return total

    def __call__(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(q, dq, ddq, tau)`` at the times ``t`` in [0, duration], each (len(t), n).

        Between two substeps ``q`` is the cubic Hermite interpolant of ``(q, dq)`` and ``dq`` that of
        ``(dq, ddq)`` (the accelerations from the forward dynamics under the held torque); ``ddq`` is the forward
        dynamics at the interpolated state.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.ndim != 1 or not np.isfinite(t).all() or (t < 0).any() or (t > self.duration * (1 + 1e-12)).any():
            raise InvalidArgumentError(f"t must be finite times in [0, {self.duration:g}] s")
        h = self.t[1] - self.t[0]
        k = np.clip((t / h).astype(int), 0, len(self.t) - 2)
        tau = self.tau[k // self.substeps]
        s = ((t - self.t[k]) / h)[:, None]
        fd = self.arm.forward_dynamics
        a0, a1 = fd(self.q[k], self.dq[k], tau), fd(self.q[k + 1], self.dq[k + 1], tau)

        def hermite(y0: np.ndarray, d0: np.ndarray, y1: np.ndarray, d1: np.ndarray) -> np.ndarray:
            return (
                (2 * s**3 - 3 * s**2 + 1) * y0
                + (s**3 - 2 * s**2 + s) * h * d0
                + (-2 * s**3 + 3 * s**2) * y1
                + (s**3 - s**2) * h * d1
            )

        q = hermite(self.q[k], self.dq[k], self.q[k + 1], self.dq[k + 1])
        dq = hermite(self.dq[k], a0, self.dq[k + 1], a1)
        return q, dq, fd(q, dq, tau), tau
