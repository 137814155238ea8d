"""``make bench`` (fourth part): the planner on the 2-R, against the issue's targets, medians within this run.

The issue's case: rest to rest from (1.2, 0.6) to (-0.5, 1.4), T = 1 s, 100 intervals, elbow down.

* Least effort ``∫τᵀτ``, cold: the first solve of a new problem (the transcription built, then solved), after
  the first import; warm: the same problem solved again from a neighbouring solution (the goal moved by 1 cm),
  primal and dual values given.
* Positive work (exact positive parts, a slack per Runge-Kutta stage) from the least-effort motion; free final
  time for positive work; IPOPT's iterations and the seconds of the solve, the least-effort start excluded.
* The PUMA 560 (``puma_case``): least effort and least positive work of one move, against its quintic.
* The flat planner (``flat_case``): the same least-effort moves as B-splines solved by Newton on the generated
  derivatives (``twor_sym.plan.flat``), cold (its kernels built: the first solve after ``import``) and warm (the
  goal moved by 1 cm, the neighbour's control points given), beside ``plan_motion`` in the same run; the PUMA 560
  and the Panda too.
* Where the time goes (``solver_floor``): the warm least-effort solve split into the evaluation of the problem's
  functions, IPOPT's own work and the Python around them; the same problem compiled; IPOPT alone on a problem of
  the same size; positive work's iterations under other IPOPT options and from another start.

Every reported solve is certified (``twor_sym.plan.certify``; the row says when its certificate fails), so a
fast wrong answer cannot pass as a figure. ``paper_case`` solves the paper's move in all its variants by
``compare_postures``, with each transcription (flat; rk4, whose grid is refined until its certificate holds).
``crocoddyl_case``: the anchor, Crocoddyl's FDDP on the 2-R's least-effort move (its own process and environment).
``map_case``: the 20 x 20 least-effort workspace map (``posture_map``, flat, two local processes), beside the
RK4 transcription's certified plans of one row of its targets in the same run (their median, times the map's
moves: what the map took when it planned with them).
"""

from __future__ import annotations

import time
from pathlib import Path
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
    out["flat"] = flat_case(quick)
    out["solver_floor"] = solver_floor(quick)
    out["paper_case"] = paper_case()
    out["puma560"] = puma_case(quick)
    out["map"] = map_case(quick)
    out["crocoddyl"] = crocoddyl_case(quick)
    return out


CROCODDYL_PYTHON = Path(__file__).resolve().parent.parent / ".venv-crocoddyl" / "bin" / "python"


def crocoddyl_case(quick: bool = False) -> dict[str, Any]:
    """Crocoddyl's FDDP (``crocoddyl_fddp.py``, in ``.venv-crocoddyl``) on the 2-R's least-effort move, beside ours.

    The same move as ``flat_case`` (cold, and warm from the move to the goal moved by 1 cm), on the exported URDF;
    Crocoddyl's Euler and RK4 steps of 10 ms (and Euler of 1 ms unless quick). Its controls, held over each step,
    are re-simulated by ``simulate`` (Dormand-Prince, rtol 1e-12): how far its states are from the motion its
    torques make, and how far that motion ends from the goal. ``TWOR_SYM_CROCODDYL_PYTHON`` names another
    interpreter with Crocoddyl; without one the case says so.
    """
    import json
    import os
    import subprocess
    import tempfile

    from twor_sym import TwoR, simulate
    from twor_sym.export import chain, export_urdf

    python = Path(os.environ.get("TWOR_SYM_CROCODDYL_PYTHON", CROCODDYL_PYTHON))
    if not python.exists():
        return {"skipped": f"no Crocoddyl at {python}: make .venv-crocoddyl/.stamp (make bench makes it)"}
    arm = TwoR()
    q0, qf = arm.ik(np.array(START), elbow="down"), arm.ik(np.array(GOAL), elbow="down")
    near = arm.ik(np.array(GOAL) + [0.01, 0.0], elbow="down")
    ours = _flat_row(arm, q0, qf, near, 3 if quick else 7)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        urdf = Path(tmp) / "twor.urdf"
        urdf.write_text(export_urdf(arm), encoding="utf-8")
        for integrator, knots in [("euler", 100), ("rk4", 100)] + ([] if quick else [("euler", 1000)]):
            spec = {
                "urdf": str(urdf),
                "gravity": chain(arm)["gravity"].tolist(),
                "q0": q0.tolist(),
                "qf": qf.tolist(),
                "neighbour": near.tolist(),
                "duration": 1.0,
                "knots": knots,
                "integrator": integrator,
                "terminal_weight": 1e10,
                "repeats": 3 if quick else 7,
            }
            script = Path(__file__).with_name("crocoddyl_fddp.py")
            done = subprocess.run(
                [str(python), str(script), json.dumps(spec)], capture_output=True, text=True, timeout=900, check=False
            )
            if done.returncode != 0:
                rows.append({"integrator": integrator, "knots": knots, "error": done.stderr.strip()[-500:]})
                continue
            out = json.loads(done.stdout)
            us, xs = np.array(out.pop("us")), np.array(out.pop("xs"))
            q, dq, worst = q0.copy(), np.zeros(arm.n), 0.0
            for k in range(knots):
                run = simulate(arm, q, dq, out["dt"], torque=us[k], dt=out["dt"], rtol=1e-12, atol=1e-13)
                q, dq = run.q[-1], run.dq[-1]
                worst = max(worst, float(np.abs(q - xs[k + 1, : arm.n]).max()))
            rows.append(
                {
                    "integrator": integrator,
                    "knots": knots,
                    **out,
                    "resimulation_error_rad": worst,
                    "resimulated_end_error_rad": float(np.abs(q - qf).max()),
                    "ours_over_its_cold": ours["cold_s"] / out["cold_s"],
                    "ours_over_its_warm": ours["warm_s"] / out["warm_s"],
                }
            )
    return {"ours": ours, "crocoddyl": rows}


def map_case(quick: bool = False) -> dict[str, Any]:
    """The 20 x 20 least-effort map from home (flat, two local processes) and the RK4 plans of one of its rows."""
    from twor_sym import TwoR
    from twor_sym.errors import UnreachableTargetError
    from twor_sym.plan.certify import certified_plan
    from twor_sym.plan.workspace import posture_map, target_grid

    arm = TwoR()
    points = 6 if quick else 20
    result = posture_map(arm, points=points, workers=2)
    summary = result.summary()
    moves = sum(1 for row in result.status for s in row if s == "ok")
    seconds = []
    row = target_grid(arm, points)[points * (points // 2 - 2) : points * (points // 2 - 1)]  # a row crossing the disc
    for target in row[:: 4 if quick else 1]:
        for elbow in ("up", "down"):
            try:
                q0, qf = arm.ik([2.0, 0.0], elbow), arm.ik(target, elbow)
            except UnreachableTargetError:
                continue
            start = time.perf_counter()
            certified_plan(arm, q0, qf, objective="effort")
            seconds.append(time.perf_counter() - start)
    rk4 = _median(seconds)
    return {
        "points": points,
        "flat_map_s": result.seconds,
        "certified_moves": moves,
        "not_ok": summary["not_ok"],
        "elbow_down_cheaper": summary["optimal"]["elbow_down_cheaper"],
        "rk4_move_median_s": rk4,
        "rk4_moves_timed": len(seconds),
        "rk4_map_estimate_s": rk4 * moves / 2,  # the same moves on two processes
    }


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


# The Panda's move for the flat planner: inside its joint limits, rest to rest in 1 s (rad), under its
# description's velocity and effort limits (Franka's datasheet).
PANDA_START = (0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8)
PANDA_GOAL = (1.0, 0.3, -0.5, -1.2, 0.6, 1.6, -0.3)
FLAT_PUMA_DQ_MAX = 5.0  # rad/s: the PUMA 560's description has no velocity limits, and its least effort needs one


def _flat_row(arm: Any, q0: Any, qf: Any, near: Any, repeats: int, **options: Any) -> dict[str, Any]:
    """Cold and warm flat solves of one move (medians), their iterations, the plan's cost and its certificate."""
    from twor_sym.plan import certify, flat, flat_ipopt, flat_newton

    cold, warm = [], []
    plan = again = None
    for _ in range(repeats):
        flat_newton.cached_problem.cache_clear()
        flat_newton.kernels.cache_clear()
        flat_ipopt.build_nlp.cache_clear()
        start = time.perf_counter()
        plan = flat.plan_flat(arm, q0, qf, **options)
        cold.append(time.perf_counter() - start)
        neighbour = flat.plan_flat(arm, q0, near, **options)
        start = time.perf_counter()
        again = flat.plan_flat(arm, q0, qf, initial=neighbour, **options)
        warm.append(time.perf_counter() - start)
    assert plan is not None and again is not None
    cert = certify(again)
    return {
        "cold_s": _median(cold),
        "warm_s": _median(warm),
        "cold_iterations": plan.iterations,
        "warm_iterations": again.iterations,
        "active_limits": again.active,
        "cost": again.cost,
        "resimulation_error_rad": cert.resimulation_error,
        "cost_gap": cert.cost_gap,
        "failures": cert.failures(),
    }


def flat_case(quick: bool = False) -> dict[str, Any]:
    """The flat planner on the 2-R's move, the PUMA 560's and the Panda's, beside ``plan_motion`` (same run)."""
    from twor_sym import TwoR, models
    from twor_sym.plan import certify, plan_motion
    from twor_sym.plan.transcription import _problem

    repeats = 3 if quick else 7
    arm = TwoR()
    q0, qf = arm.ik(np.array(START), elbow="down"), arm.ik(np.array(GOAL), elbow="down")
    near = arm.ik(np.array(GOAL) + [0.01, 0.0], elbow="down")
    out: dict[str, Any] = {"twor": _flat_row(arm, q0, qf, near, repeats)}
    cold, warm = [], []
    plan = None
    for _ in range(repeats):
        _problem.cache_clear()
        start = time.perf_counter()
        plan_motion(arm, q0, qf, objective="effort")
        cold.append(time.perf_counter() - start)
        neighbour = plan_motion(arm, q0, near, objective="effort")
        start = time.perf_counter()
        plan = plan_motion(arm, q0, qf, objective="effort", initial=neighbour)
        warm.append(time.perf_counter() - start)
    assert plan is not None
    cert = certify(plan)
    out["twor_multiple_shooting"] = {
        "cold_s": _median(cold),
        "warm_s": _median(warm),
        "warm_iterations": plan.iterations,
        "cost": plan.cost,
        "resimulation_error_rad": cert.resimulation_error,
        "failures": cert.failures(),
    }
    puma = models.puma560()
    shift = np.full(6, 0.01)
    out["puma560"] = _flat_row(
        puma, PUMA_START, PUMA_GOAL, np.array(PUMA_GOAL) + shift, repeats, dq_max=FLAT_PUMA_DQ_MAX
    )
    if not quick:  # the same problem by multiple shooting, once (tens of seconds)
        start = time.perf_counter()
        rk4 = plan_motion(
            puma, PUMA_START, PUMA_GOAL, objective="effort", intervals=PUMA_INTERVALS, dq_max=FLAT_PUMA_DQ_MAX
        )
        seconds = time.perf_counter() - start
        cert = certify(rk4)
        out["puma560_multiple_shooting"] = {
            "cold_s": seconds,
            "iterations": rk4.iterations,
            "cost": rk4.cost,
            "resimulation_error_rad": cert.resimulation_error,
            "failures": cert.failures(),
        }
    panda = models.panda()
    out["panda"] = _flat_row(panda, PANDA_START, PANDA_GOAL, np.array(PANDA_GOAL) + np.full(7, 0.01), repeats)
    out["objectives"] = _flat_objectives(arm, q0, qf, near, quick)
    return out


TIME_TAU_MAX = (600.0, 300.0)  # N m: the least-time case's torque limits (the 2-R)
# The best optima known of the paper's move, rest to rest in 1 s, least positive work (J): the multiple-shooting
# transcription refined until its certificate holds (the planning issue's figures).
BEST_KNOWN_J = {"down": 331.97, "up": 426.14}


def _flat_objectives(arm: Any, q0: Any, qf: Any, near: Any, quick: bool) -> list[dict[str, Any]]:
    """The flat planner's IPOPT path on the 2-R beside ``plan_motion`` (one solve each, cold), and the paper's move."""
    from twor_sym.paper.data import HOME, TARGET
    from twor_sym.plan import certify, flat_ipopt, flat_newton, plan_flat, plan_motion

    rows = []
    cases = [
        ("positive work, T = 1 s", {"objective": "positive-work"}),
        ("positive work, free T", {"objective": "positive-work", "duration": None}),
        ("least time", {"objective": "time", "duration": None, "tau_max": TIME_TAU_MAX}),
    ]
    for label, options in cases:
        flat_newton.cached_problem.cache_clear()
        flat_ipopt.build_nlp.cache_clear()
        start = time.perf_counter()
        plan = plan_flat(arm, q0, qf, **options)
        cold = time.perf_counter() - start
        neighbour = plan_flat(arm, q0, near, **options)
        start = time.perf_counter()
        again = plan_flat(arm, q0, qf, initial=neighbour, **options)
        warm = time.perf_counter() - start
        cert = certify(again)
        row: dict[str, Any] = {
            "case": label,
            "cold_s": cold,
            "warm_s": warm,
            "iterations": plan.iterations,
            "warm_iterations": again.iterations,
            "cost": again.cost,
            "duration_s": again.duration,
            "resimulation_error_rad": cert.resimulation_error,
            "failures": cert.failures(),
        }
        if not quick:
            start = time.perf_counter()
            reference = plan_motion(arm, q0, qf, **options)
            row["multiple_shooting"] = {
                "seconds": time.perf_counter() - start,
                "iterations": reference.iterations,
                "cost": reference.cost,
                "duration_s": reference.duration,
            }
        rows.append(row)
    for elbow, best in BEST_KNOWN_J.items():
        start_q, goal_q = arm.ik(np.array(HOME), elbow=elbow), arm.ik(np.array(TARGET), elbow=elbow)
        start = time.perf_counter()
        plan = plan_flat(arm, start_q, goal_q, objective="positive-work")
        seconds = time.perf_counter() - start
        cert = certify(plan)
        rows.append(
            {
                "case": f"the paper's move, elbow {elbow}, positive work (best known {best} J)",
                "cold_s": seconds,
                "iterations": plan.iterations,
                "cost": plan.cost,
                "duration_s": plan.duration,
                "above_best": (plan.cost - best) / best,
                "resimulation_error_rad": cert.resimulation_error,
                "failures": cert.failures(),
            }
        )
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
    cases = [
        (arm_name, arm, ends, duration, transcription)
        for arm_name, arm in (("point masses", TwoR()), ("SolidWorks link", solidworks_arm(TwoR())))
        for ends in ("paper", "rest")
        for duration in (1.0, None)
        for transcription in ("flat", "rk4")
    ]
    for arm_name, arm, ends, duration, transcription in cases:
        start = time.perf_counter()
        results = compare_postures(
            arm,
            (2.0, 0.0),
            (3**0.5 / 2, 1.5),
            duration=duration,
            objective="positive-work",
            end_velocity=ends,
            transcription=transcription,
        )
        seconds = time.perf_counter() - start
        for elbow, r in results.items():
            c = r.certificate
            rows.append(
                {
                    "transcription": transcription,
                    "both_elbows_s": seconds,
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


JIT = {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O1"]}}  # CasADi compiles with gcc
# Positive work's iterations under IPOPT options other than the planner's (its mu oracle, its globalisation, no
# scaling of the problem, a monotone barrier): none brings them near the target of 60.
POSITIVE_WORK_OPTIONS: tuple[dict[str, Any], ...] = (
    {"ipopt.mu_oracle": "loqo"},
    {"ipopt.nlp_scaling_method": "none"},
    {"ipopt.adaptive_mu_globalization": "never-monotone-mode"},
    {"ipopt.mu_strategy": "monotone", "ipopt.mu_init": 1e-3},
)


def _evaluation_seconds(stats: dict[str, Any]) -> float:
    """The seconds IPOPT spent in CasADi's evaluation of the problem's functions (its callbacks)."""
    return float(sum(v for k, v in stats.items() if k.startswith("t_wall_nlp_")))


def _linear_quadratic_floor(repeats: int) -> dict[str, Any]:
    """IPOPT alone: the least-effort problem with linear dynamics, nothing left to evaluate.

    A double integrator per joint (exact over each interval), the planner's variables (2 x 2 states at 101 nodes,
    2 torques on 100 intervals) and its equalities, solved from its own optimum and from a neighbour's (goal moved
    by 1 cm): the cost of IPOPT's iterations and of CasADi's call.
    """
    import casadi as ca

    n, intervals, h = 2, 100, 0.01
    x, u = ca.SX.sym("x", 2 * n, intervals + 1), ca.SX.sym("u", n, intervals)
    goal = ca.SX.sym("goal", n)
    a = np.block([[np.eye(n), h * np.eye(n)], [np.zeros((n, n)), np.eye(n)]])
    b = np.vstack([h**2 / 2 * np.eye(n), h * np.eye(n)])
    g = ca.vertcat(
        x[:, 0] - ca.DM([1.0, 0.5, 0.0, 0.0]),
        x[:, -1] - ca.vertcat(goal, ca.DM.zeros(n)),
        ca.vec(x[:, 1:] - (ca.mtimes(ca.DM(a), x[:, :-1]) + ca.mtimes(ca.DM(b), u))),
    )
    nlp = {"x": ca.vertcat(ca.vec(x), ca.vec(u)), "p": goal, "f": h * ca.sumsqr(u), "g": g}
    options = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-9}
    solver = ca.nlpsol("floor", "ipopt", nlp, options)
    best = solver(p=[0.2, 1.0], lbg=0, ubg=0)
    near = solver(p=[0.21, 1.0], lbg=0, ubg=0)
    out: dict[str, Any] = {}
    for key, start in (("from_optimum", best), ("from_neighbour", near)):
        seconds = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            solver(x0=start["x"], lam_g0=start["lam_g"], p=[0.2, 1.0], lbg=0, ubg=0)
            seconds.append(time.perf_counter() - t0)
        out[key] = {"seconds": _median(seconds), "iterations": int(solver.stats()["iter_count"])}
    return out


def _interval_instructions(arm: Any, substeps: int = 4) -> dict[str, int]:
    """CasADi's instructions for one interval of the dynamics, its Jacobian and its share of the Lagrangian's Hessian.

    The interval is the transcription's own (``interval_function``, least effort: ``substeps`` RK4 steps of the
    generated forward dynamics under a held torque); the Jacobian and the Hessian of ``lambda . x_end`` are in
    (x, u). IPOPT evaluates all three for every interval at every iteration.
    """
    import casadi as ca

    from twor_sym.plan.transcription import interval_function

    step = interval_function(arm, "effort", substeps, 0.0, None)
    n = arm.n
    x, u, lam, h = ca.SX.sym("x", 2 * n), ca.SX.sym("u", n), ca.SX.sym("lam", 2 * n), ca.SX.sym("h")
    end = step(x, u, h)[0]
    z = ca.vertcat(x, u)
    hessian = ca.tril(ca.hessian(ca.dot(lam, end), z)[0])
    return {
        "interval": ca.Function("f", [x, u, h], [end]).n_instructions(),
        "jacobian": ca.Function("j", [x, u, h], [ca.jacobian(end, z)]).n_instructions(),
        "lagrangian_hessian": ca.Function("hl", [x, u, h, lam], [hessian]).n_instructions(),
    }


def solver_floor(quick: bool = False) -> dict[str, Any]:
    """Where the seconds of the issue's least-effort solve go, and what IPOPT costs by itself.

    See the module docstring; with gcc, the same problem with its functions compiled by CasADi (``JIT``).
    """
    import shutil

    from twor_sym import TwoR
    from twor_sym.plan import certify, plan_motion
    from twor_sym.plan.options import freeze_options
    from twor_sym.plan.transcription import _problem

    arm = TwoR()
    q0, qf = arm.ik(np.array(START), elbow="down"), arm.ik(np.array(GOAL), elbow="down")
    near = arm.ik(np.array(GOAL) + [0.01, 0.0], elbow="down")
    repeats = 3 if quick else 7
    out: dict[str, Any] = {
        "linear_quadratic": _linear_quadratic_floor(repeats),
        "interval_instructions": _interval_instructions(arm),
    }
    variants = [("interpreted", {})] + ([("compiled", JIT)] if shutil.which("gcc") else [])
    for name, options in variants:
        _problem.cache_clear()
        t0 = time.perf_counter()
        effort = plan_motion(arm, q0, qf, objective="effort", ipopt_options=options)
        first = time.perf_counter() - t0
        neighbour = plan_motion(arm, q0, near, objective="effort", ipopt_options=options)
        totals, solves, evaluations = [], [], []
        for _ in range(repeats):
            again = plan_motion(arm, q0, qf, objective="effort", initial=neighbour, ipopt_options=options)
            # the cached transcription, its initial values still those of that warm start: solved once more to
            # time the Opti solve alone (IPOPT's work and CasADi's evaluations)
            problem = _problem(
                arm, "effort", 100, 4, False, 0.0, None, None, None, 10.0, freeze_options(options), True
            )  # the warm-start problem (the duals' own, warm_start_init_point)
            t0 = time.perf_counter()
            problem.opti.solve()
            solves.append(time.perf_counter() - t0)
            if problem.opti.stats()["iter_count"] != again.iterations:
                raise AssertionError("the timed Opti solve is not the warm start plan_motion solved")
            evaluations.append(_evaluation_seconds(problem.opti.stats()))
            totals.append(again.seconds)
        if certify(again).failures():
            raise AssertionError(f"the {name} warm-started least-effort plan fails its certificate")
        row: dict[str, Any] = {
            "first_solve_s": first,
            "warm_s": _median(totals),
            "warm_iterations": again.iterations,
            "evaluations_s": _median(evaluations),
            "ipopt_s": _median(solves) - _median(evaluations),
            "python_s": _median(totals) - _median(solves),
        }
        if not quick:  # solved twice: the second solve's seconds, its problem built (and compiled) by the first
            for _ in range(2):
                t0 = time.perf_counter()
                plan = plan_motion(arm, q0, qf, objective="positive-work", initial=effort, ipopt_options=options)
                seconds = time.perf_counter() - t0
            row["positive_work"] = {
                "seconds": seconds,
                "iterations": plan.iterations,
                "certified": not certify(plan).failures(),
            }
        out[name] = row
    if not quick:
        effort = plan_motion(arm, q0, qf, objective="effort")
        rows = []
        for options in POSITIVE_WORK_OPTIONS:
            plan = plan_motion(arm, q0, qf, objective="positive-work", initial=effort, ipopt_options=options)
            rows.append(
                {
                    "start": "least effort",
                    "options": options,
                    "iterations": plan.iterations,
                    "cost_J": plan.cost,
                    "certified": not certify(plan).failures(),
                }
            )
        absolute = plan_motion(arm, q0, qf, objective="absolute-work", initial=effort)
        plan = plan_motion(arm, q0, qf, objective="positive-work", initial=absolute)
        rows.append(
            {
                "start": f"least absolute work ({absolute.iterations} iterations from least effort)",
                "options": {},
                "iterations": plan.iterations,
                "cost_J": plan.cost,
                "certified": not certify(plan).failures(),
            }
        )
        out["positive_work_variants"] = rows
    return out
