"""The paper's comparison of the two postures along given joint trajectories, as typed results.

``compare_postures(arm, trajectories, step)`` samples both postures' motions, evaluates kinematics, energies and
inverse dynamics, and returns a ``Comparison``: for each posture a ``PostureSummary`` (end and peak torques,
energies, work, energy consumed), the differences, the cheaper posture, and a check of the sampling.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from twor_sym.errors import InvalidArgumentError, UnreachableTargetError
from twor_sym.motion import JointPolynomials, quintic_rest_to_rest
from twor_sym.paper.data import POSTURES
from twor_sym.twor import TwoR


@dataclass(frozen=True)
class PostureRun:
    """One posture's motion sampled at ``t`` (N,): states (N, 2), ``p`` (N, 2), ``com`` (N, 2, 2), energies (N,)."""

    posture: str
    trajectory: JointPolynomials
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    p: np.ndarray
    com: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray
    tau: np.ndarray

    @property
    def power(self) -> np.ndarray:
        """Joint powers ``tau_i dq_i``, shape (N, 2), W."""
        return self.tau * self.dq


@dataclass(frozen=True)
class PostureSummary:
    """The figures of merit of one posture, SI units.

    ``work`` is the integral of ``tau . dq`` (regeneration counted); ``energy_consumed`` the integral of
    ``sum_i |tau_i dq_i|`` (braking costs as much as driving), both by the trapezoidal rule on the samples.
    """

    tau_end: tuple[float, float]
    tau_max_abs: tuple[float, float]
    kinetic_energy_end: float
    potential_energy_change: float
    work: float
    energy_consumed: float
    q_end: tuple[float, float]
    p_end: tuple[float, float]


@dataclass(frozen=True)
class Sampling:
    """How the motions were sampled, and the largest relative change of any figure at twice the step."""

    step_s: float
    samples: int
    integration: str
    relative_change_at_double_step: float


@dataclass(frozen=True)
class Comparison:
    """Both postures along one pair of trajectories."""

    elbow_up: PostureSummary
    elbow_down: PostureSummary
    delta_kinetic: float
    delta_potential: float
    lower_energy_posture: str
    model: dict[str, float]
    trajectory: dict[str, dict[str, Any]]
    sampling: Sampling

    def posture(self, name: str) -> PostureSummary:
        """The summary of posture ``name`` ("elbow_up" or "elbow_down")."""
        if name not in POSTURES:
            raise InvalidArgumentError(f"unknown posture {name!r}; allowed: {', '.join(POSTURES)}")
        summary: PostureSummary = getattr(self, name)
        return summary

    def value(self, where: tuple[str | int, ...]) -> float:
        """A number of the comparison by its path, e.g. ``("elbow_up", "tau_end", 0)``."""
        node: Any = self
        for part in where:
            node = node[part] if isinstance(part, int) else getattr(node, part)
        return float(node)

    def to_json(self) -> dict[str, Any]:
        """The comparison as JSON-ready data (lists for tuples)."""
        return asdict(self)


def run_posture(arm: TwoR, posture: str, trajectory: JointPolynomials, step: float) -> PostureRun:
    """Sample ``trajectory`` every ``step`` s and evaluate kinematics, energies and inverse dynamics."""
    if trajectory.n != arm.n:
        raise InvalidArgumentError(f"the {posture} trajectory moves {trajectory.n} joints; the paper's arm has {arm.n}")
    count = int(round(trajectory.duration / step))
    t = np.linspace(0.0, trajectory.duration, count + 1)
    q, dq, ddq = trajectory.evaluate(t)
    return PostureRun(
        posture,
        trajectory,
        t,
        q,
        dq,
        ddq,
        arm.fk(q),
        arm.com_positions(q),
        arm.kinetic_energy(q, dq),
        arm.potential_energy(q),
        arm.inverse_dynamics(q, dq, ddq),
    )


def _pair(values: np.ndarray) -> tuple[float, float]:
    return (float(values[0]), float(values[1]))


def summarize(run: PostureRun) -> PostureSummary:
    """The figures of merit of one posture."""
    return PostureSummary(
        tau_end=_pair(run.tau[-1]),
        tau_max_abs=_pair(np.abs(run.tau).max(axis=0)),
        kinetic_energy_end=float(run.kinetic[-1]),
        potential_energy_change=float(run.potential[-1] - run.potential[0]),
        work=float(np.trapezoid(run.power.sum(axis=1), run.t)),
        energy_consumed=float(np.trapezoid(np.abs(run.power).sum(axis=1), run.t)),
        q_end=_pair(run.q[-1]),
        p_end=_pair(run.p[-1]),
    )


def compare_postures(
    arm: TwoR, trajectories: dict[str, JointPolynomials], step: float
) -> tuple[Comparison, dict[str, PostureRun]]:
    """Both postures: the ``Comparison`` and the sampled runs behind it.

    The sampling is checked: every integral and maximum is recomputed at twice the step, and the largest
    relative change is reported as ``sampling.relative_change_at_double_step``.
    """
    runs = {p: run_posture(arm, p, trajectories[p], step) for p in POSTURES}
    fine = {p: summarize(runs[p]) for p in POSTURES}
    coarse = {p: summarize(run_posture(arm, p, trajectories[p], 2 * step)) for p in POSTURES}
    change = 0.0
    for p in POSTURES:
        for key in ("work", "energy_consumed", "kinetic_energy_end", "tau_max_abs"):
            a, b = np.atleast_1d(getattr(fine[p], key)), np.atleast_1d(getattr(coarse[p], key))
            change = max(change, float(np.max(np.abs(a - b) / np.maximum(np.abs(a), 1e-12))))
    comparison = Comparison(
        elbow_up=fine["elbow_up"],
        elbow_down=fine["elbow_down"],
        delta_kinetic=fine["elbow_up"].kinetic_energy_end - fine["elbow_down"].kinetic_energy_end,
        delta_potential=float(runs["elbow_up"].potential[-1]) - float(runs["elbow_down"].potential[-1]),
        lower_energy_posture=min(POSTURES, key=lambda p: fine[p].energy_consumed),
        model=arm.named_params(),
        trajectory={
            p: {
                "label": trajectories[p].label,
                "duration_s": trajectories[p].duration,
                "coeffs_rad": trajectories[p].coeffs.tolist(),
                "text": trajectories[p].describe(),
            }
            for p in POSTURES
        },
        sampling=Sampling(
            step_s=step,
            samples=len(runs["elbow_up"].t),
            integration="trapezoidal rule on the sampled torques and velocities",
            relative_change_at_double_step=change,
        ),
    )
    return comparison, runs


def target_trajectories(arm: TwoR, start: Any, target: Any, duration: float) -> dict[str, JointPolynomials]:
    """Quintic rest-to-rest moves between two points for each elbow (inverse kinematics at both ends)."""
    out = {}
    for posture in POSTURES:
        elbow = elbow_of(posture)
        try:
            q0 = arm.ik(start, elbow)
        except UnreachableTargetError as exc:
            raise UnreachableTargetError(f"the start point: {exc}") from None
        q1 = arm.ik(target, elbow)
        out[posture] = quintic_rest_to_rest(q0, q1, duration, f"quintic {tuple(start)} -> {tuple(target)} m, {elbow}")
    return out


def elbow_of(posture: str) -> str:
    """The ``TwoR.ik`` elbow of a posture: "elbow_up" -> "up"."""
    return {"elbow_up": "up", "elbow_down": "down"}[posture]
