"""Which posture costs less: the optimal motion of each elbow of the 2-R, certified, against reference motions.

``compare_postures`` solves the move between two points for both elbows (the inverse kinematics gives the joint
angles at both ends), certifies each solution and evaluates reference motions (the paper's polynomials, a
quintic rest-to-rest move) with the same exact integrand on the same 1 ms grid: a reference is a feasible point
of the same problem (when it has the same boundary states), so the optimum can be no worse.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from twor_sym.errors import InvalidArgumentError, UnreachableTargetError
from twor_sym.motion import JointPolynomials, paper_trajectory, quintic_rest_to_rest
from twor_sym.plan.certify import FINE_STEP, Certificate, certified_plan
from twor_sym.plan.objectives import exact_cost
from twor_sym.plan.transcription import Plan
from twor_sym.twor import TwoR

ELBOWS = ("up", "down")


@dataclass(frozen=True)
class PostureResult:
    """One elbow: its plan, the plan's certificate, and the reference motions' costs (same objective, J)."""

    elbow: str
    plan: Plan
    certificate: Certificate
    references: dict[str, float]
    reference_motions: dict[str, JointPolynomials] = field(default_factory=dict)  # for the report's figure

    def to_json(self) -> dict[str, Any]:
        """``summary.json``'s entry of this posture."""
        return {
            "objective": self.plan.objective,
            "cost": self.plan.cost,
            "positive_work": self.certificate.positive_work,
            "absolute_work": self.certificate.absolute_work,
            "duration": self.plan.duration,
            "solver_status": self.plan.status,
            "iterations": self.plan.iterations,
            "primal_infeasibility": self.plan.primal_infeasibility,
            "dual_infeasibility": self.plan.dual_infeasibility,
            "seconds": self.plan.seconds,
            "certificate": self.certificate.to_json(),
            "references": self.references,
        }


def reference_cost(arm: TwoR, motion: JointPolynomials, objective: str, eta: float = 0.0, motor: Any = None) -> float:
    """The cost of a reference motion: its torques by the runtime's inverse dynamics on the 1 ms grid."""
    t = np.linspace(0.0, motion.duration, int(round(motion.duration / FINE_STEP)) + 1)
    q, dq, ddq = motion.evaluate(t)
    return exact_cost(objective, t, arm.inverse_dynamics(q, dq, ddq), dq, eta, motor)


def compare_postures(
    arm: TwoR,
    start: Any,
    target: Any,
    *,
    duration: float | None = 1.0,
    objective: str = "positive-work",
    end_velocity: str = "rest",
    elbows: tuple[str, ...] = ELBOWS,
    workers: int | None = None,
    **options: Any,
) -> dict[str, PostureResult]:
    """The optimal move from ``start`` to ``target`` (m) for each elbow, certified, with its references.

    ``end_velocity="paper"`` (the paper's own case only: its start and target) ends each posture with the state
    of the paper's polynomial for it at 1 s, starting from its state at 0 s; ``"rest"`` starts and ends at rest.
    The postures are solved in parallel, one local process each (``workers``: at most that many; default the
    machine's cores; 1 solves them in this process). ``options`` go to ``plan_motion`` (``tau_max``, ``dq_max``,
    ``intervals``, ...).
    """
    if end_velocity not in ("rest", "paper"):
        raise InvalidArgumentError(f"end_velocity must be 'rest' or 'paper', got {end_velocity!r}")
    for elbow in elbows:
        if elbow not in ELBOWS:
            raise InvalidArgumentError(f"unknown elbow {elbow!r}; allowed: 'up', 'down'")
    if end_velocity == "rest":  # an unreachable point is refused here, before any process starts
        for name, point in (("start", start), ("target", target)):
            for elbow in elbows:
                try:
                    arm.ik(point, elbow)
                except UnreachableTargetError as exc:
                    raise UnreachableTargetError(f"the {name} point {str(exc).removeprefix('target ')}") from None
    count = min(len(elbows), workers if workers is not None else (os.cpu_count() or 1))
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise InvalidArgumentError(f"workers must be a positive integer, got {workers!r}")
    jobs = [(arm, start, target, elbow, duration, objective, end_velocity, options) for elbow in elbows]
    if count == 1:
        return {job[3]: _posture(*job) for job in jobs}
    with ProcessPoolExecutor(max_workers=count) as pool:
        futures = [pool.submit(_posture, *job) for job in jobs]
        return {job[3]: f.result() for job, f in zip(jobs, futures)}


def _posture(
    arm: TwoR,
    start: Any,
    target: Any,
    elbow: str,
    duration: float | None,
    objective: str,
    end_velocity: str,
    options: dict[str, Any],
) -> PostureResult:
    """One elbow of ``compare_postures``: its plan, certificate and references."""
    references: dict[str, float] = {}
    motions: dict[str, JointPolynomials] = {}
    if end_velocity == "paper":
        poly = paper_trajectory("section_5_1", f"elbow_{elbow}")
        (q0, qf), (dq0, dqf), _ = poly.evaluate(np.array([0.0, poly.duration]))
        plan, certificate = certified_plan(
            arm, q0, qf, dq0=dq0, dqf=dqf, duration=duration, objective=objective, **options
        )
        if duration is None or abs(duration - poly.duration) < 1e-12:
            references["paper_polynomial"] = reference_cost(arm, poly, objective, plan.eta, plan.motor)
            motions["paper_polynomial"] = poly
    else:
        q0, qf = arm.ik(start, elbow), arm.ik(target, elbow)
        plan, certificate = certified_plan(arm, q0, qf, duration=duration, objective=objective, **options)
        quintic = quintic_rest_to_rest(q0, qf, plan.duration, f"quintic, elbow {elbow}")
        references["quintic"] = reference_cost(arm, quintic, objective, plan.eta, plan.motor)
        motions["quintic"] = quintic
    return PostureResult(elbow, plan, certificate, references, motions)
