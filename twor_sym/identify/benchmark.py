"""The synthetic identification benchmark: known parameters in, estimates out, errors measured.

1. An exciting trajectory is optimised for the arm (``optimise_excitation``).
2. The arm with its known parameters, and drives added to its joints, is measured along it
   (``synthetic_measurements``: six periods at 1 kHz, a robot controller's servo rate; 1 % torque noise, encoder
   quantisation; velocities and accelerations differentiated from the positions over 0.25 s). The drives are
   scaled to the motion: per joint, rotor inertia worth 2 %, viscous friction 5 % and Coulomb friction 5 % of the
   joint's RMS torque. At 200 Hz the weakest significant parameter (the PUMA 560's MY2, 1 % of the torque) had a
   standard deviation of 0.4-0.5 %, and its error passed 1 % for one seed in five; five times the samples bring
   it to 0.16-0.25 %, depending on where the excitation's optimisation ends.
3. The parameters are estimated (``identify``), and validated on a different motion (another Fourier
   trajectory, not optimised).
4. Errors: each base parameter that carries at least 1 % of the RMS torque on the validation motion, relative
   to its true value; every other base parameter (those that are zero for this arm included) by the torque its
   error makes, relative to the RMS torque; the validation torque error; the physically consistent estimate's
   constraints; and the absolute work ``sum_i int |tau_i dq_i| dt`` of a quintic rest-to-rest move across the
   validation range, predicted by the identified model against the true one; and the least positive work of a
   rest-to-rest move across the same range in 1 s, planned by ``twor_sym.plan.plan_motion`` with the identified
   model (``IdentifiedArm``), against the same motion's positive work under the true model (its torques by the
   true base parameters, each interval integrated on its own) and the true model's own optimum (arms of up to
   three joints).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from twor_sym.arm import SerialArm
from twor_sym.identify.data import Measurements
from twor_sym.identify.excitation import FourierTrajectory, optimise_excitation
from twor_sym.identify.run import Identification, identify, observations
from twor_sym.identify.synthetic import synthetic_measurements


@dataclass(frozen=True)
class BenchmarkResult:
    """The figures of one benchmark run (see the module docstring); times in s."""

    arm: str
    condition: float
    initial_condition: float
    excitation_seconds: float
    identify_seconds: float
    samples: int
    significant: tuple[str, ...]
    significant_max_relative_error: float
    other_max_torque_error: float
    validation_relative_rms: float
    validation_per_joint: tuple[float, ...]
    consistent_min_eigenvalue: float
    consistent_base_max_relative_error: float
    work_true: float
    work_identified: float
    # the planned move (arms of up to three joints; None beyond: the identified model's CasADi dynamics, a 6 x 6
    # solve of regressor columns, makes the transcription too large for a benchmark)
    planned_work_identified: float | None  # the planner's optimum with the identified model, J
    planned_work_true_same_motion: float | None  # that motion's positive work under the true model, J
    planned_work_true_optimum: float | None  # the planner's optimum with the true model, J
    true_base_parameters: dict[str, float]
    measurements_drives: np.ndarray  # (n, 3): the drives (Ia, Fv, Fc) the synthetic arm was given
    identification: Identification
    measurements: Measurements  # the synthetic measurements as recorded (t, quantised q, noisy tau)
    validation_measurements: Measurements

    def to_json(self) -> dict[str, Any]:
        """Every figure, without the identification and the measurements."""
        skip = ("identification", "measurements", "validation_measurements", "measurements_drives")
        out = {k: v for k, v in vars(self).items() if k not in skip}
        out["drives"] = {"Ia": self.measurements_drives[:, 0].tolist(), "Fv": self.measurements_drives[:, 1].tolist()}
        out["drives"]["Fc"] = self.measurements_drives[:, 2].tolist()
        return out


def _quintic_work(arm: SerialArm, params: np.ndarray, start: np.ndarray, goal: np.ndarray, duration: float) -> float:
    """``sum_i int |tau_i dq_i| dt`` of a quintic rest-to-rest move with torques ``Y_base(q, dq, ddq) params``."""
    t = np.linspace(0.0, duration, 2001)
    s = t / duration
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    dshape = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    ddshape = (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    delta = goal - start
    q = start + np.outer(shape, delta)
    dq, ddq = np.outer(dshape, delta), np.outer(ddshape, delta)
    tau = arm.base_regressor(q, dq, ddq) @ params
    power = np.abs(tau * dq).sum(axis=1)  # the drives' friction included
    return float(np.sum((power[1:] + power[:-1]) / 2 * np.diff(t)))


def _planned_work(
    arm: SerialArm, est: np.ndarray, true: np.ndarray, start: np.ndarray, goal: np.ndarray
) -> tuple[float, float, float]:
    """The least positive work of a 1 s rest-to-rest move, J.

    Planned with the identified model; that motion under the true model; the true model's own optimum.
    """
    from twor_sym.identify.model import IdentifiedArm
    from twor_sym.plan import plan_motion

    identified, reference = IdentifiedArm(arm, est), IdentifiedArm(arm, true)
    plan = plan_motion(identified, start, goal, objective="positive-work", intervals=50)
    same = plan.cost_under(reference)
    best = plan_motion(reference, start, goal, objective="positive-work", intervals=50)
    return plan.cost, same, best.cost


def _drives(arm: SerialArm, traj: FourierTrajectory) -> np.ndarray:
    """Per joint ``(Ia, Fv, Fc)`` worth 2 %, 5 % and 5 % of the joint's RMS torque along ``traj``."""
    q, dq, ddq = traj(np.linspace(0.0, traj.period, 1000, endpoint=False))
    rms = np.sqrt(np.mean(arm.inverse_dynamics(q, dq, ddq) ** 2, axis=0))
    rms_dq, rms_ddq = np.sqrt(np.mean(dq**2, axis=0)), np.sqrt(np.mean(ddq**2, axis=0))
    return np.stack([0.02 * rms / rms_ddq, 0.05 * rms / rms_dq, 0.05 * rms], axis=1)


def synthetic_benchmark(
    arm: SerialArm,
    *,
    seed: int = 0,
    periods: int = 6,
    rate: float = 1000.0,
    max_iterations: int = 100,
    progress: Callable[[str], None] | None = None,
) -> BenchmarkResult:
    """Run the benchmark on ``arm`` (see the module docstring); ``progress(message)`` hears of each stage.

    Its budget: ``max_iterations`` of the excitation's optimiser, and ``simulate``'s step budget for the motion.
    """
    say = progress if progress is not None else (lambda message: None)
    say(f"optimising the excitation of {arm.name} (SLSQP, at most {max_iterations} iterations)")
    excitation = optimise_excitation(arm, seed=seed, max_iterations=max_iterations)
    traj = excitation.trajectory
    drives = _drives(arm, traj)
    say(f"simulating the measured motion: {periods} periods of {traj.period:g} s at {rate:g} Hz")
    data = synthetic_measurements(arm, traj, duration=periods * traj.period, rate=rate, drives=drives, seed=seed + 1)
    # a different motion for the validation: the same offsets, other harmonics, smaller amplitudes
    other = FourierTrajectory(traj.period, traj.offset, traj.a[:, ::-1] * 0.7, traj.b * 0.5)
    check = synthetic_measurements(arm, other, duration=traj.period, rate=rate, drives=drives, seed=seed + 2)
    say(f"identifying {arm.n * 13} standard parameters from {data.t.size} samples (least squares, consistent)")
    start = time.perf_counter()
    result = identify(arm, data, check)
    say("checking the estimate against the true parameters")
    seconds = time.perf_counter() - start
    pi = arm.inertial_parameters().reshape(arm.n, -1).copy()
    pi[:, 10:] = drives
    true = arm.base_grouping() @ pi.ravel()
    est = result.wls.values
    w, y = observations(arm, result.validation.data)
    scale = np.linalg.norm(y)
    share = np.linalg.norm(w * true, axis=0) / scale
    significant = share >= 0.01
    rel = np.abs(est - true)[significant] / np.abs(true[significant])
    others = np.linalg.norm(w[:, ~significant] * (est - true)[~significant], axis=0) / scale
    consistent_base = result.consistent_base
    assert consistent_base is not None
    eig = result.pseudo_inertia_eigenvalues()
    assert eig is not None
    cons_rel = np.abs(consistent_base - true)[significant] / np.abs(true[significant])
    q_val = check.q
    a, b = q_val.min(axis=0), q_val.max(axis=0)
    work_true = _quintic_work(arm, true, a, b, 1.0)
    work_identified = _quintic_work(arm, est, a, b, 1.0)
    planned: tuple[float | None, float | None, float | None] = (
        _planned_work(arm, est, true, a, b) if arm.n <= 3 else (None, None, None)
    )
    return BenchmarkResult(
        arm.name,
        excitation.condition,
        excitation.initial_condition,
        excitation.seconds,
        seconds,
        result.samples,
        tuple(n for n, s in zip(result.wls.names, significant) if s),
        float(rel.max()),
        float(others.max()) if others.size else 0.0,
        result.validation.total_relative_rms,
        tuple(float(v) for v in result.validation.relative_rms),
        float(eig.min()),
        float(cons_rel.max()),
        work_true,
        work_identified,
        planned[0],
        planned[1],
        planned[2],
        dict(zip(result.wls.names, map(float, true))),
        drives,
        result,
        data,
        check,
    )
