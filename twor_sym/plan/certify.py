"""The certificate of a plan: the solution checked by means other than the solver's own.

* Re-simulation: the plan's torques, applied open loop interval by interval to ``twor_sym.simulate`` (adaptive
  Dormand-Prince, ``rtol = 1e-12``), reproduce the planned states; the largest deviation at the substeps is
  reported (rad or m).
* The objective re-evaluated on a 1 ms grid from the re-simulated motion with the exact integrand (trapezoidal
  rule), the torques recomputed there by the runtime's inverse dynamics from the re-simulated ``q, dq, ddq``,
  against the solver's value.
* Energy: the positive work is at least ``max(dE, 0)`` and ``int tau . dq dt`` equals the change of mechanical
  energy ``dE = dK + dV`` (full regeneration), both on the fine grid.
* Limits: torque, velocity and joint limits on the fine grid.

A flat plan (``twor_sym.plan.flat``) is certified the same way, its torque ``ID(q(t), dq(t), ddq(t))`` applied
open loop as a function of time by fixed Dormand-Prince steps (``certify_flat``: the torques computed once on every
stage time, several plans of the same knots in one batch), against the tighter ``FLAT_RESIMULATION_TOLERANCE``
(its motion is exact by construction: only the integrator's error and the arm's instability separate the two).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from twor_sym.errors import InvalidArgumentError, InvalidTypeError
from twor_sym.integrate import simulate, simulate_open_loop
from twor_sym.plan.flat import FlatPlan
from twor_sym.plan.objectives import integrand
from twor_sym.plan.spline import basis
from twor_sym.plan.transcription import Plan, plan_motion

FINE_STEP = 1e-3  # s
# The bounds a certificate must meet (the planning issue's): the re-simulated states within 1e-6 rad of the
# planned ones, the fine-grid cost within 0.5 % of the solver's, and the energy identities within the difference
# of the two quadratures (the 1 ms trapezoidal rule against the Runge-Kutta stages: up to about 1e-5 of the absolute
# work).
RESIMULATION_TOLERANCE = 1e-6
FLAT_RESIMULATION_TOLERANCE = 1e-8  # the planning issue's bound for a plan whose torque is exact
COST_GAP_TOLERANCE = 5e-3
ENERGY_TOLERANCE = 1e-4
ENERGY_OBJECTIVES = ("positive-work", "absolute-work", "regen", "bus", "electrical")  # costs in J


@dataclass(frozen=True)
class Certificate:
    """The figures of a plan's certificate (see the module docstring); J, rad, s."""

    resimulation_error: float  # max |q_sim - q_plan| over the substeps, rad (m)
    cost_solver: float
    cost_fine: float
    positive_work: float
    absolute_work: float
    net_work: float  # int tau . dq dt
    energy_change: float  # dK + dV
    within_limits: bool
    objective: str = ""  # the plan's; its cost is in J for the energy objectives
    resimulation_tolerance: float = RESIMULATION_TOLERANCE  # rad (m): the bound this plan's re-simulation must meet

    @property
    def cost_gap(self) -> float:
        """|fine - solver| / max(|solver|, 1e-12)."""
        return abs(self.cost_fine - self.cost_solver) / max(abs(self.cost_solver), 1e-12)

    @property
    def _energy_scale(self) -> float:
        # the quadrature's error scales with the integrand's magnitude, the absolute work, not with dE (which can
        # be near zero for a move that drives and brakes hard)
        return max(self.absolute_work, abs(self.energy_change), 1e-12)

    @property
    def cost_differs(self) -> bool:
        """The fine grid's cost is more than ``COST_GAP_TOLERANCE`` from the solver's (relative).

        An energy objective's cost near zero (a move downhill costs no positive work) is compared on the scale of
        the move's absolute work instead: 1e-9 J against 4e-11 J is agreement, not a 96 % gap.
        """
        if self.cost_gap <= COST_GAP_TOLERANCE:
            return False
        energy = self.objective in ENERGY_OBJECTIVES
        return not (energy and abs(self.cost_fine - self.cost_solver) <= ENERGY_TOLERANCE * self._energy_scale)

    def failures(self) -> list[str]:
        """The checks this certificate fails (empty when it holds), each with its figure."""
        out = []
        if self.resimulation_error > self.resimulation_tolerance:
            out.append(f"re-simulation {self.resimulation_error:.2g} > {self.resimulation_tolerance:g}")
        if self.cost_differs:
            out.append(f"fine-grid cost {self.cost_fine:.6g} differs from the solver's {self.cost_solver:.6g}")
        scale = self._energy_scale
        if self.positive_work < max(self.energy_change, 0.0) - ENERGY_TOLERANCE * scale:
            out.append(f"positive work {self.positive_work:.6g} below the energy rise {self.energy_change:.6g}")
        if abs(self.net_work - self.energy_change) > ENERGY_TOLERANCE * scale:
            out.append(f"net work {self.net_work:.6g} is not the energy change {self.energy_change:.6g}")
        if not self.within_limits:
            out.append("outside the limits")
        return out

    def to_json(self) -> dict[str, Any]:
        """The figures, the gap, and the checks that fail."""
        return {**vars(self), "cost_gap": self.cost_gap, "failures": self.failures()}


def certify(plan: Plan | FlatPlan, tau_max: Any = None, dq_max: Any = None) -> Certificate:
    """The certificate of ``plan`` (limits as the plan was solved with: by default those it records)."""
    tau_max = plan.tau_max if tau_max is None else tau_max
    dq_max = plan.dq_max if dq_max is None else dq_max
    from twor_sym.arm import SerialArm

    arm = plan.arm
    if not isinstance(arm, SerialArm):
        raise InvalidTypeError(
            "certify needs a plan of a SerialArm (its simulation and its energies); for another model re-evaluate "
            "the motion with plan.cost_under(model)"
        )
    if isinstance(plan, FlatPlan):
        return certify_flat([plan], tau_max, dq_max)[0]
    q, dq = plan.q[0].copy(), plan.dq[0].copy()
    h = plan.duration / plan.intervals
    sub = plan.substeps
    worst = 0.0
    fine_t, fine_q, fine_dq, fine_tau = [np.zeros(1)], [q[None]], [dq[None]], []
    per = max(1, int(np.ceil(h / sub / FINE_STEP - 1e-9)))  # samples per substep: a grid of at most FINE_STEP
    for k in range(plan.intervals):
        run = simulate(arm, q, dq, h, torque=plan.tau[k], dt=h / (sub * per), rtol=1e-12, atol=1e-13)
        worst = max(worst, float(np.abs(run.q[::per] - plan.q[k * sub : (k + 1) * sub + 1]).max()))
        fine_t.append(k * h + run.t[1:])
        fine_q.append(run.q[1:])
        fine_dq.append(run.dq[1:])
        fine_tau.append(np.repeat(plan.tau[k][None], len(run.t) - 1, axis=0))
        q, dq = run.q[-1], run.dq[-1]
    t = np.concatenate(fine_t)
    qs, dqs = np.concatenate(fine_q), np.concatenate(fine_dq)
    # each sample's torque: the held torque of the interval it ends (the first sample: the first interval's)
    held = np.concatenate([plan.tau[:1], *fine_tau])
    ddq = arm.forward_dynamics(qs, dqs, held)
    tau = arm.inverse_dynamics(qs, dqs, ddq)  # the runtime's inverse dynamics of the re-simulated motion

    left_idx = np.arange(plan.intervals) * sub * per

    def integrate(rate: Any) -> float:
        """Trapezoidal rule per interval: at an interval's left end the torque is that interval's own."""
        inside, left = rate(tau, dqs), rate(plan.tau, dqs[left_idx])
        total = 0.0
        for k in range(plan.intervals):
            seg = slice(left_idx[k], left_idx[k] + sub * per + 1)
            values = inside[seg].copy()
            values[0] = left[k]
            total += float(np.sum((values[1:] + values[:-1]) / 2 * np.diff(t[seg])))
        return total

    def cost_of(objective: str) -> float:
        return integrate(lambda tt, vv: _rate(objective, tt, vv, plan))

    cost_fine = plan.duration if plan.objective == "time" else cost_of(plan.objective)
    positive = cost_of("positive-work")
    absolute = cost_of("absolute-work")
    net = cost_of("net")
    energy = float(
        arm.kinetic_energy(qs[-1], dqs[-1])
        + arm.potential_energy(qs[-1])
        - arm.kinetic_energy(qs[0], dqs[0])
        - arm.potential_energy(qs[0])
    )
    ok = True
    lo, hi = (np.array(v, dtype=float) for v in zip(*arm.joint_limits))
    ok &= bool(((qs >= lo - 1e-9) & (qs <= hi + 1e-9)).all())
    if tau_max is not None:
        ok &= bool((np.abs(plan.tau) <= np.asarray(tau_max) * (1 + 1e-6)).all())
    if dq_max is not None:
        ok &= bool((np.abs(dqs) <= np.asarray(dq_max) * (1 + 1e-4)).all())
    return Certificate(worst, plan.cost, cost_fine, positive, absolute, net, energy, ok, plan.objective)


def certify_flat(plans: Sequence[FlatPlan], tau_max: Any = None, dq_max: Any = None) -> list[Certificate]:
    """The certificates of flat plans of one arm, duration, degree and knots, re-simulated together (a batch).

    Each plan's torque ``ID(q(t), dq(t), ddq(t))`` is applied open loop from its initial state by fixed
    Dormand-Prince 5 steps (``simulate_open_loop``) of at most ``FINE_STEP``, an even number per knot span (the
    torque is smooth inside a span, not across one; Simpson's rule takes pairs); where the integrator's own error
    estimate exceeds a tenth of ``FLAT_RESIMULATION_TOLERANCE`` the steps are halved, up to three times. The
    costs come from the re-simulated motion on that grid by Simpson's rule; the limits are checked on the plan
    itself, sampled ten times finer.
    """
    if not plans:
        return []
    first = plans[0]
    arm = first.arm
    for plan in plans[1:]:
        if (
            plan.arm != arm
            or plan.duration != first.duration
            or plan.degree != first.degree
            or not np.array_equal(plan.knots, first.knots)
        ):
            raise InvalidArgumentError("certify_flat certifies plans of one arm, duration, degree and knot vector")
    knots, degree = first.knots, first.degree
    controls = np.stack([p.controls for p in plans], axis=1)  # (m, B, n)

    def spline(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        b = basis(knots, degree, np.minimum(t, first.duration))
        q, dq, ddq = (np.einsum("km,mbn->kbn", b[d], controls) for d in range(3))
        return q, dq, ddq

    def torque(t: np.ndarray) -> np.ndarray:
        return arm.inverse_dynamics(*spline(t))

    spans = np.diff(np.unique(knots))
    steps = int(sum(2 * np.ceil(spans / (2 * FINE_STEP) - 1e-9)))  # even, for Simpson's rule
    q0, dq0, _ = spline(np.zeros(1))
    for _ in range(4):
        run, error = simulate_open_loop(arm, q0[0], dq0[0], first.duration, torque, steps=steps)
        if error <= FLAT_RESIMULATION_TOLERANCE / 10:
            break
        steps *= 2
    t = run.t
    q_plan, _, _ = spline(t)
    tau = arm.inverse_dynamics(run.q, run.dq, run.ddq)  # the runtime's inverse dynamics of the re-simulated motion
    dense = np.linspace(0.0, first.duration, 10 * steps + 1)
    qd, dqd, ddqd = spline(dense)
    lo, hi = (np.array(v, dtype=float) for v in zip(*arm.joint_limits))
    out = []
    for b, plan in enumerate(plans):
        q, dq, taub = run.q[:, b], run.dq[:, b], tau[:, b]

        energy = float(
            arm.kinetic_energy(q[-1], dq[-1])
            + arm.potential_energy(q[-1])
            - arm.kinetic_energy(q[0], dq[0])
            - arm.potential_energy(q[0])
        )
        tmax = plan.tau_max if tau_max is None else tau_max
        vmax = plan.dq_max if dq_max is None else dq_max
        ok = bool(((qd[:, b] >= lo - 1e-9) & (qd[:, b] <= hi + 1e-9)).all())
        if tmax is not None and np.isfinite(tmax).any():
            dense_tau = arm.inverse_dynamics(qd[:, b], dqd[:, b], ddqd[:, b])
            ok &= bool((np.abs(dense_tau) <= np.asarray(tmax) * (1 + 1e-6)).all())
        if vmax is not None:
            ok &= bool((np.abs(dqd[:, b]) <= np.asarray(vmax) * (1 + 1e-9)).all())
        out.append(
            Certificate(
                float(np.abs(q - q_plan[:, b]).max()),
                plan.cost,
                plan.duration if plan.objective == "time" else _sampled_cost(plan.objective, plan, t, taub, dq),
                _sampled_cost("positive-work", plan, t, taub, dq),
                _sampled_cost("absolute-work", plan, t, taub, dq),
                _sampled_cost("net", plan, t, taub, dq),
                energy,
                ok,
                plan.objective,
                FLAT_RESIMULATION_TOLERANCE,
            )
        )
    return out


def _sampled_cost(objective: str, plan: FlatPlan, t: np.ndarray, tau: np.ndarray, dq: np.ndarray) -> float:
    """``objective`` (or ``"net"``, the work) of the samples ``tau, dq`` at the uniform times ``t``.

    Simpson's rule for every objective: at a kink of a positive part its error is the trapezoids' order, and
    elsewhere two orders smaller (a positive work of 711.83 J in 0.354 s: 711.397 J by the trapezoids of the 1 ms
    grid, below the energy rise the certificate checks it against).
    """
    return _simpson(_rate(objective, tau, dq, plan), float(t[1] - t[0]))


def _simpson(f: np.ndarray, h: float) -> float:
    """Composite Simpson's rule of samples ``f`` spaced ``h`` (the last interval by the trapezoid if they are odd).

    A flat plan's torque squared (continuous to its second derivative at the knots) to about 6e-8 of it on a 1 ms
    grid, where the trapezoids are off by 5e-5 on a fast move (the planar 3-R, 1 rad per joint in 1 s): a check of
    the plan's cost that can see a small error.
    """
    count = len(f) - 1
    even = count - count % 2
    total = h / 3 * float(f[0] + f[even] + 4 * f[1:even:2].sum() + 2 * f[2 : even - 1 : 2].sum()) if even else 0.0
    return total + (h / 2 * float(f[-1] + f[-2]) if count % 2 else 0.0)


# How far certified_plan refines the Runge-Kutta grid: substeps double up to this many per interval.
MAX_SUBSTEPS = 32


def certified_plan(arm: Any, q0: Any, qf: Any, **options: Any) -> tuple[Plan, Certificate]:
    """``plan_motion(arm, q0, qf, **options)`` and its certificate, the grid refined until the dynamics hold.

    When the re-simulation misses the planned states by more than ``RESIMULATION_TOLERANCE``, or the fine grid's
    cost differs from the solver's by more than ``COST_GAP_TOLERANCE`` (the Runge-Kutta steps too coarse for the
    motion, or the solver using the power between their stages), the plan is solved again with twice the
    substeps per interval, warm-started from the last one, up to ``MAX_SUBSTEPS``; the last plan and its
    certificate are returned, whether or not it then holds (``Certificate.failures`` says).
    """
    plan = plan_motion(arm, q0, qf, **options)
    cert = certify(plan, options.get("tau_max"), options.get("dq_max"))
    while (cert.resimulation_error > RESIMULATION_TOLERANCE or cert.cost_differs) and plan.substeps * 2 <= MAX_SUBSTEPS:
        options = {**options, "substeps": plan.substeps * 2, "initial": plan}
        plan = plan_motion(arm, q0, qf, **options)
        cert = certify(plan, options.get("tau_max"), options.get("dq_max"))
    return plan, cert


def _rate(objective: str, tau: np.ndarray, dq: np.ndarray, plan: Plan | FlatPlan) -> np.ndarray:
    if objective == "net":
        return np.sum(tau * dq, axis=-1)
    return integrand(objective, tau, dq, plan.eta, plan.motor)
