"""The workspace map: for a grid of targets from one start, which elbow of the 2-R costs less, and by how much.

For every target of the grid, both elbows are moved from the start (the inverse kinematics at both ends) in the
same duration, and costed twice with the same exact integrand on the same 1 ms grid: the quintic rest-to-rest
move (``reference_cost``) and, unless ``optimal=False``, the optimal move (``plan_flat``), certified
(``certify_flat``: re-simulated open loop, re-evaluated on the fine grid, positive work against the energy rise,
the limits) and checked against the quintic, a feasible point of the same problem.

The solves run in parallel through an existing engine: local processes (``concurrent.futures``) by default, or
a Dask distributed cluster when ``scheduler`` gives its address. A task is one row of the grid, its plans
certified together. Each move is solved cold: least effort is not convex, and a neighbour's plan started Newton
in a costlier local optimum (the 2-R from home to (-0.5, 1.4), elbow up: 511 520 from the plan of (1.2, 0.6), 270 498
cold), for no gain in time (the 20 x 20 map: 2.5 s either way). ``progress(done, total)`` is called as rows
complete.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

import numpy as np

from twor_sym.errors import ConvergenceError, InvalidArgumentError, UnreachableTargetError
from twor_sym.motion import quintic_rest_to_rest
from twor_sym.paper.data import HOME
from twor_sym.plan.certify import COST_GAP_TOLERANCE, Certificate, certify_flat
from twor_sym.plan.flat import DEFAULT_CONTROLS, DEFAULT_DEGREE, FlatPlan, plan_flat
from twor_sym.plan.objectives import OBJECTIVES
from twor_sym.plan.postures import ELBOWS, no_costlier_than, reference_cost
from twor_sym.plan.spline import clamped_knots
from twor_sym.twor import TwoR


@dataclass(frozen=True)
class PostureMap:
    """The costs of both elbows at every target (J, or the objective's unit); NaN where a move was not costed.

    ``quintic`` and ``optimal`` have shape (K, 2), columns ``ELBOWS`` (up, down); ``status`` holds, per target and
    elbow, ``"ok"``, ``"unreachable"``, ``"start"`` (the target is the start), ``"failed: ..."`` or
    ``"uncertified: ..."`` (the certificate's check that failed; its cost is then NaN); ``"failed: ..."`` is the
    planner's error.
    """

    start: tuple[float, float]
    targets: np.ndarray
    objective: str
    duration: float
    quintic: np.ndarray
    optimal: np.ndarray
    status: tuple[tuple[str, str], ...]
    seconds: float
    engine: str

    def saving(self, kind: str = "optimal") -> np.ndarray:
        """``(cost_up - cost_down) / min(cost_up, cost_down)`` per target: > 0 where elbow down is cheaper."""
        costs = self.quintic if kind == "quintic" else self.optimal
        with np.errstate(invalid="ignore", divide="ignore"):
            return (costs[:, 0] - costs[:, 1]) / np.minimum(costs[:, 0], costs[:, 1])

    def summary(self) -> dict[str, Any]:
        """Counts: targets where each elbow is cheaper, for the quintic and the optimal moves, and where they differ."""
        out: dict[str, Any] = {
            "start": list(self.start),
            "objective": self.objective,
            "duration": self.duration,
            "targets": len(self.targets),
            "seconds": self.seconds,
            "engine": self.engine,
        }
        for kind in ("quintic", "optimal"):
            s = self.saving(kind)
            known = np.isfinite(s)
            out[kind] = {
                "costed": int(known.sum()),
                "elbow_down_cheaper": int((s[known] > 0).sum()),
                "elbow_up_cheaper": int((s[known] < 0).sum()),
            }
        both = np.isfinite(self.saving("quintic")) & np.isfinite(self.saving("optimal"))
        flips = np.sign(self.saving("quintic")[both]) != np.sign(self.saving("optimal")[both])
        out["ranking_reversed_by_optimisation"] = int(flips.sum())
        out["not_ok"] = sum(1 for row in self.status for s in row if s not in ("ok", "unreachable", "start"))
        return out

    def csv(self) -> str:
        """One row per target: ``x,y,quintic_up,quintic_down,optimal_up,optimal_down,status_up,status_down``."""
        lines = ["x,y,quintic_up,quintic_down,optimal_up,optimal_down,status_up,status_down"]
        for p, qc, oc, st in zip(self.targets, self.quintic, self.optimal, self.status):
            cells = [*p, *qc, *oc]
            lines.append(",".join(repr(float(v)) for v in cells) + "," + ",".join(s.replace(",", ";") for s in st))
        return "\n".join(lines) + "\n"


def target_grid(arm: TwoR, points: int) -> np.ndarray:
    """``points`` x ``points`` targets on the square around the reachable disc, shape (points^2, 2), row by row."""
    if isinstance(points, bool) or not isinstance(points, int) or not 2 <= points <= 200:
        raise InvalidArgumentError(f"points must be an integer in [2, 200], got {points!r}")
    reach = arm.l1 + arm.l2
    axis = np.linspace(-reach, reach, points)
    return np.array([(x, y) for y in axis[::-1] for x in axis])


def _certified(plan: FlatPlan, cert: Certificate, quintic: float) -> str:
    """``"ok"``, or which of the certificate's checks failed (and the optimum against the quintic)."""
    failures = cert.failures()
    if failures:
        return "uncertified: " + "; ".join(failures)
    if math.isfinite(quintic) and plan.cost > quintic * (1 + COST_GAP_TOLERANCE) + 1e-9:
        return "uncertified: costlier than the quintic (a local optimum)"
    return "ok"


def _move(
    arm: TwoR,
    start: tuple[float, float],
    target: np.ndarray,
    elbow: str,
    duration: float,
    objective: str,
    optimal: bool,
    options: dict[str, Any],
) -> tuple[float, FlatPlan | None, str]:
    """One elbow's move: ``(quintic cost, plan or None, status)``."""
    if np.hypot(*(np.asarray(target) - start)) < 1e-9:
        return math.nan, None, "start"
    try:
        q0, qf = arm.ik(start, elbow), arm.ik(target, elbow)
    except UnreachableTargetError:
        return math.nan, None, "unreachable"
    motion = quintic_rest_to_rest(q0, qf, duration, f"quintic, elbow {elbow}")
    quintic = reference_cost(arm, motion, objective)
    if not optimal:
        return quintic, None, "ok"
    try:
        plan = plan_flat(arm, q0, qf, duration=duration, objective=objective, **options)
    except ConvergenceError as exc:
        return quintic, None, f"failed: {exc}"
    plan = no_costlier_than(plan, motion, quintic, arm, q0, qf, duration=duration, objective=objective, **options)
    return quintic, plan, "solved"


def _row(
    arm: TwoR,
    start: tuple[float, float],
    targets: np.ndarray,
    duration: float,
    objective: str,
    optimal: bool,
    options: dict[str, Any],
) -> list[tuple[list[float], list[float], list[str]]]:
    """One row of the map, its plans then certified together (one batched re-simulation: ``certify_flat``)."""
    moves = [
        [_move(arm, start, target, elbow, duration, objective, optimal, options) for elbow in ELBOWS]
        for target in targets
    ]
    groups: dict[tuple[Any, ...], list[tuple[FlatPlan, float]]] = {}
    for quintic, plan, _ in (move for row in moves for move in row):
        if plan is not None:  # plans of the same knots re-simulate together
            groups.setdefault((plan.duration, plan.degree, plan.knots.tobytes()), []).append((plan, quintic))
    verdicts: dict[int, tuple[float, str]] = {}  # id(plan) -> (its cost, or NaN when uncertified; its status)
    for group in groups.values():
        for (plan, quintic), cert in zip(group, certify_flat([p for p, _ in group])):
            state = _certified(plan, cert, quintic)
            verdicts[id(plan)] = (plan.cost if state == "ok" else math.nan, state)
    out = []
    for row in moves:
        cells = [verdicts[id(plan)] if plan is not None else (math.nan, state) for _, plan, state in row]
        out.append(([m[0] for m in row], [c[0] for c in cells], [c[1] for c in cells]))
    return out


def posture_map(
    arm: TwoR,
    *,
    start: Sequence[float] = HOME,
    points: int = 20,
    targets: Any = None,
    duration: float = 1.0,
    objective: str = "effort",
    optimal: bool = True,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    **options: Any,
) -> PostureMap:
    """The workspace map of ``arm`` from ``start`` (m; the paper's home by default); see the module docstring.

    ``targets`` (shape (K, 2), m) replaces the ``points`` x ``points`` grid (``target_grid``); a row of tasks is
    then ``points`` targets long. ``workers`` local processes (default: the machine's cores; 1 runs in this
    process), or ``scheduler``, the address of a Dask distributed scheduler (``tcp://host:port``). ``options``
    go to ``plan_flat`` (``controls``, ``degree``, ``tau_max``, ...).
    """
    begun = time.perf_counter()
    if objective not in OBJECTIVES or objective in ("time", "electrical"):
        allowed = ", ".join(o for o in OBJECTIVES if o not in ("time", "electrical"))
        raise InvalidArgumentError(f"objective {objective!r} is not one the map compares; allowed: {allowed}")
    start_xy = (float(start[0]), float(start[1]))
    try:
        arm.ik(np.array(start_xy), "up")
    except UnreachableTargetError as exc:
        raise UnreachableTargetError(f"the start of the map: {exc}") from None
    grid = target_grid(arm, points) if targets is None else np.asarray(targets, dtype=float)
    if grid.ndim != 2 or grid.shape[1] != 2 or not np.isfinite(grid).all() or len(grid) == 0:
        raise InvalidArgumentError(f"targets must be a finite array of shape (K, 2), m; got shape {grid.shape}")
    duration = float(duration)
    if not math.isfinite(duration) or duration <= 0:
        raise InvalidArgumentError(f"duration must be a finite number > 0 s, got {duration!r}")
    if optimal:  # the spline's options refused here, before any process starts
        clamped_knots(duration, options.get("controls", DEFAULT_CONTROLS), options.get("degree", DEFAULT_DEGREE))
    row = points if targets is None else max(1, int(math.sqrt(len(grid))))
    rows = [grid[i : i + row] for i in range(0, len(grid), row)]
    jobs = [(arm, start_xy, r, duration, objective, optimal, options) for r in rows]
    results: list[Any] = [None] * len(rows)

    def done(k: int) -> None:
        if progress is not None:
            progress(k, len(rows))

    if scheduler is not None:
        engine = f"dask {scheduler}"
        try:
            from distributed import Client
            from distributed import as_completed as dask_completed
        except ImportError:
            raise ImportError("a Dask scheduler needs dask.distributed: pip install 'twor-sym[plan]'") from None
        with Client(scheduler) as client:
            futures = {client.submit(_row, *job, pure=False): i for i, job in enumerate(jobs)}
            for k, future in enumerate(dask_completed(list(futures)), start=1):
                results[futures[future]] = future.result()
                done(k)
    elif workers == 1:
        engine = "this process"
        for k, job in enumerate(jobs, start=1):
            results[k - 1] = _row(*job)
            done(k)
    else:
        count = workers if workers is not None else (os.cpu_count() or 1)
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise InvalidArgumentError(f"workers must be a positive integer, got {workers!r}")
        engine = f"{count} local processes"
        with ProcessPoolExecutor(max_workers=count) as pool:
            pending = {pool.submit(_row, *job): i for i, job in enumerate(jobs)}
            for k, future in enumerate(as_completed(pending), start=1):
                results[pending[future]] = future.result()
                done(k)
    cells = [cell for part in results for cell in part]
    return PostureMap(
        start_xy,
        grid,
        objective,
        duration,
        np.array([c[0] for c in cells]),
        np.array([c[1] for c in cells]),
        tuple((c[2][0], c[2][1]) for c in cells),
        time.perf_counter() - begun,
        engine,
    )
