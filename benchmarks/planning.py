"""``make bench`` (fourth part): the planner on the 2-R, against the issue's targets, medians within this run.

The issue's case: rest to rest from (1.2, 0.6) to (-0.5, 1.4), T = 1 s, 100 intervals, elbow down.

* Least effort ``∫τᵀτ``, cold: the first solve of a new problem (the transcription built, then solved), after
  the first import; warm: the same problem solved again from a neighbouring solution (the goal moved by 1 cm),
  primal and dual values given.
* Positive work (exact positive parts, a slack per Runge-Kutta stage) from the least-effort motion; free final
  time for positive work; IPOPT's iterations and the seconds of the solve, the least-effort start excluded.
* The PUMA 560 (``puma_case``): least effort and least positive work of one move, against its quintic.

Every reported solve is certified (``twor_sym.plan.certify``; the row says when its certificate fails), so a
fast wrong answer cannot pass as a figure. ``paper_case`` solves the paper's move in all its variants by
``compare_postures`` (which refines a plan's grid until its certificate holds).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

START, GOAL = (1.2, 0.6), (-0.5, 1.4)


def _median(values: list[float]) -> float:
    return float(np.median(values))


def run(quick: bool = False) -> dict[str, Any]:
    """The planner's figures on the 2-R (see the module docstring)."""
    from twor_sym import TwoR
    from twor_sym.plan import certify, plan_motion
    from twor_sym.plan.transcription import _problem

    arm = TwoR()
    q0, qf = arm.ik(np.array(START), elbow="down"), arm.ik(np.array(GOAL), elbow="down")
    near = arm.ik(np.array(GOAL) + [0.01, 0.0], elbow="down")
    repeats = 3 if quick else 7
    cold, warm = [], []
    for _ in range(repeats):
        _problem.cache_clear()
        start = time.perf_counter()
        effort = plan_motion(arm, q0, qf, objective="effort")
        cold.append(time.perf_counter() - start)
        neighbour = plan_motion(arm, q0, near, objective="effort")
        start = time.perf_counter()
        again = plan_motion(arm, q0, qf, objective="effort", initial=neighbour)
        warm.append(time.perf_counter() - start)
    if certify(again).failures():
        raise AssertionError("the warm-started least-effort plan fails its certificate")
    out: dict[str, Any] = {
        "effort": {
            "cold_s": _median(cold),
            "warm_s": _median(warm),
            "cold_iterations": effort.iterations,
            "warm_iterations": again.iterations,
        }
    }
    for key, duration in (("positive_work", 1.0), ("positive_work_free_time", None)):
        seconds, plan = [], None
        for _ in range(1 if quick else 3):
            start = time.perf_counter()
            plan = plan_motion(arm, q0, qf, duration=duration, objective="positive-work", initial=effort)
            seconds.append(time.perf_counter() - start)
        assert plan is not None
        cert = certify(plan)
        out[key] = {
            "seconds": _median(seconds),
            "iterations": plan.iterations,
            "cost_J": plan.cost,
            "duration_s": plan.duration,
            "resimulation_error_rad": cert.resimulation_error,
            "cost_gap": cert.cost_gap,
            "certified": not cert.failures(),
        }
    out["paper_case"] = paper_case()
    out["puma560"] = puma_case(quick)
    return out


# The PUMA 560's move: every joint turns, inside its limits, rest to rest in 1 s (rad).
PUMA_START = (0.0, -0.3, 0.2, 0.0, 0.4, 0.0)
PUMA_GOAL = (0.8, -0.6, 0.6, 0.5, -0.4, 0.7)
PUMA_INTERVALS = 20


def puma_case(quick: bool = False) -> list[dict[str, Any]]:
    """The PUMA 560 (the any-arm issue's model): least effort, then least positive work from it, certified.

    Rest to rest from ``PUMA_START`` to ``PUMA_GOAL`` in 1 s, ``PUMA_INTERVALS`` intervals of 4 Runge-Kutta steps,
    each plan certified as the 2-R's are and costed against the quintic move between the same states (the same
    exact integrand on the same 1 ms grid). One solve of each (they take tens of seconds).
    """
    from twor_sym import models
    from twor_sym.motion import quintic_rest_to_rest
    from twor_sym.plan import certify, plan_motion
    from twor_sym.plan.postures import reference_cost

    arm = models.puma560()
    q0, qf = np.array(PUMA_START), np.array(PUMA_GOAL)
    quintic = quintic_rest_to_rest(q0, qf, 1.0, "quintic")
    rows, previous = [], None
    for objective in ("effort",) if quick else ("effort", "positive-work"):
        start = time.perf_counter()
        plan = plan_motion(arm, q0, qf, objective=objective, intervals=PUMA_INTERVALS, initial=previous)
        seconds = time.perf_counter() - start
        cert = certify(plan)
        rows.append(
            {
                "objective": objective,
                "seconds": seconds,
                "iterations": plan.iterations,
                "cost": plan.cost,
                "quintic_cost": reference_cost(arm, quintic, objective),
                "resimulation_error_rad": cert.resimulation_error,
                "cost_gap": cert.cost_gap,
                "failures": cert.failures(),
            }
        )
        previous = plan
    return rows


def paper_case() -> list[dict[str, Any]]:
    """The paper's move, (2, 0) to (√3/2, 1.5): the least positive work of each elbow, certified.

    With the paper's boundary states (against its polynomials) and at rest (against the quintic), in 1 s and with
    a free duration, on the paper's point-mass arm and on the SolidWorks link of its Figure 5.
    """
    from twor_sym import TwoR
    from twor_sym.paper.run import solidworks_arm
    from twor_sym.plan.postures import compare_postures

    rows = []
    for arm_name, arm in (("point masses", TwoR()), ("SolidWorks link", solidworks_arm(TwoR()))):
        for ends in ("paper", "rest"):
            for duration in (1.0, None):
                results = compare_postures(
                    arm, (2.0, 0.0), (3**0.5 / 2, 1.5), duration=duration, objective="positive-work", end_velocity=ends
                )
                for elbow, r in results.items():
                    c = r.certificate
                    rows.append(
                        {
                            "arm": arm_name,
                            "ends": ends,
                            "duration": "1 s" if duration else "free",
                            "elbow": elbow,
                            "optimum_J": r.plan.cost,
                            "T_s": r.plan.duration,
                            "reference": next(iter(r.references), None),
                            "reference_J": next(iter(r.references.values()), None),
                            "energy_rise_J": c.energy_change,
                            "resimulation_error_rad": c.resimulation_error,
                            "iterations": r.plan.iterations,
                            "certified": not c.failures(),
                        }
                    )
    return rows
