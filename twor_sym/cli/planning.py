"""``twor-sym plan`` and ``twor-sym map``: the planner's subcommands (parsing, then one call each)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from twor_sym._validate import positive_number
from twor_sym.cli.options import add_arm_options, bounded_count, paper_arm


def add_parsers(sub: Any) -> None:
    """Add ``plan`` and ``map`` to the subcommands ``sub`` of the ``twor-sym`` parser."""
    plan = sub.add_parser("plan", help="the optimal move of each posture of the paper's 2-R, certified")
    plan.add_argument("--target", type=float, nargs=2, required=True, metavar=("X", "Y"), help="target point, m")
    plan.add_argument("--start", type=float, nargs=2, metavar=("X", "Y"), help="start point, m (default: home 2 0)")
    plan.add_argument("--duration", type=float, metavar="S", help="duration of the move, s (default 1)")
    plan.add_argument("--free-time", action="store_true", help="let the duration be optimised too (at most 10 s)")
    plan.add_argument(
        "--objective",
        default="positive-work",
        metavar="NAME",
        help="positive-work (default), absolute-work, regen, bus, effort, time",
    )
    plan.add_argument("--tau-max", type=float, nargs=2, metavar=("T1", "T2"), help="torque limits, N m")
    plan.add_argument("--elbow", choices=("up", "down", "all"), default="all", help="which posture (default: all)")
    plan.add_argument(
        "--end-velocity", choices=("paper", "rest"), default="rest", help="boundary states: at rest, or the paper's"
    )
    plan.add_argument(
        "--intervals", type=bounded_count, default=100, metavar="N", help="intervals of the transcription (default 100)"
    )
    plan.add_argument(
        "--workers",
        type=bounded_count,
        metavar="N",
        help="local processes for the postures (default: the machine's cores)",
    )
    plan.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory (replaced whole)")
    add_arm_options(plan, other_models=False)
    plan.set_defaults(func=_cmd_plan)

    wmap = sub.add_parser("map", help="which posture of the 2-R costs less, over a grid of targets (a picture)")
    wmap.add_argument("--start", type=float, nargs=2, metavar=("X", "Y"), help="start point, m (default: home 2 0)")
    wmap.add_argument(
        "--points", type=bounded_count, default=20, metavar="N", help="targets per side of the grid (default 20: 400)"
    )
    wmap.add_argument("--duration", type=float, metavar="S", help="duration of every move, s (default 1)")
    wmap.add_argument(
        "--objective", default="effort", metavar="NAME", help="effort (default), positive-work, absolute-work, ..."
    )
    wmap.add_argument("--tau-max", type=float, nargs=2, metavar=("T1", "T2"), help="torque limits, N m")
    wmap.add_argument(
        "--intervals",
        type=bounded_count,
        default=100,
        metavar="N",
        help="intervals of each transcription (default 100)",
    )
    wmap.add_argument("--quintic-only", action="store_true", help="cost the quintic moves only (no solves)")
    wmap.add_argument("--workers", type=int, metavar="N", help="local processes (default: the machine's cores)")
    wmap.add_argument("--scheduler", metavar="ADDRESS", help="a Dask distributed scheduler, e.g. tcp://host:8786")
    wmap.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory (replaced whole)")
    add_arm_options(wmap, other_models=False)
    wmap.set_defaults(func=_cmd_map)


def _cmd_plan(args: argparse.Namespace) -> int:
    from twor_sym.paper.data import HOME
    from twor_sym.plan import OBJECTIVES
    from twor_sym.plan.postures import ELBOWS, compare_postures

    if args.objective not in OBJECTIVES:
        raise ValueError(f"--objective {args.objective!r}; allowed: {', '.join(OBJECTIVES)}")
    if args.free_time and args.duration is not None:
        raise ValueError("give --duration T or --free-time, not both")
    duration = (
        None
        if args.free_time
        else (1.0 if args.duration is None else positive_number("--duration", args.duration, 100.0))
    )
    start = tuple(HOME) if args.start is None else tuple(args.start)
    if not (np.isfinite(start).all() and np.isfinite(args.target).all()):
        raise ValueError("--start and --target must be finite numbers (m)")
    if np.allclose(start, args.target, rtol=0.0, atol=1e-12):
        raise ValueError(f"--target {args.target} is the start point: there is no move to plan")
    if args.out.exists() and not args.out.is_dir():
        raise ValueError(f"--out {args.out} exists and is not a directory")
    if args.end_velocity == "paper":
        from twor_sym.paper.data import TARGET

        exact = (3**0.5 / 2, TARGET[1])
        if not (
            np.allclose(start, HOME)
            and (np.allclose(args.target, exact, atol=1e-3) or np.allclose(args.target, TARGET))
        ):
            raise ValueError("--end-velocity paper is the paper's own case: --start 2 0 --target 0.866 1.5")
    arm = paper_arm(args)
    elbows = ELBOWS if args.elbow == "all" else (args.elbow,)
    options = {"intervals": args.intervals}
    if args.tau_max is not None:
        options["tau_max"] = [positive_number("--tau-max", v) for v in args.tau_max]
    results = compare_postures(
        arm,
        start,
        tuple(args.target),
        duration=duration,
        objective=args.objective,
        end_velocity=args.end_velocity,
        elbows=elbows,
        workers=args.workers,
        **options,
    )
    summary = {
        "start": list(start),
        "target": list(args.target),
        "objective": args.objective,
        "end_velocity": args.end_velocity,
        "postures": {f"elbow_{e}": r.to_json() for e, r in results.items()},
    }
    from twor_sym._io import write_directory
    from twor_sym.plan.report import plan_files

    files = plan_files(summary, results, arm)
    write_directory(files, args.out)
    ranked = sorted(results.values(), key=lambda r: r.plan.cost)
    text = "; ".join(f"elbow {r.elbow}: {r.plan.cost:.1f}" for r in ranked)
    print(f"wrote {len(files)} files to {args.out}/: {args.objective} {text} (cheapest first)")
    return 0


def _cmd_map(args: argparse.Namespace) -> int:
    """``twor-sym map``: which elbow costs less over a grid of targets, quintic and optimal; map.json/csv/png."""
    import time

    from twor_sym.plan.report import map_files
    from twor_sym.plan.workspace import posture_map

    arm = paper_arm(args)
    duration = positive_number("--duration", 1.0 if args.duration is None else args.duration, 1e4)
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be at least 1, got {args.workers}")
    begun = time.perf_counter()

    def progress(done: int, total: int) -> None:
        print(f"twor-sym map: {done}/{total} rows of targets ({time.perf_counter() - begun:.0f} s)", file=sys.stderr)

    options = {"intervals": args.intervals}
    if args.tau_max is not None:
        options["tau_max"] = tuple(args.tau_max)
    result = posture_map(
        arm,
        **({"start": tuple(args.start)} if args.start else {}),
        points=args.points,
        duration=duration,
        objective=args.objective,
        optimal=not args.quintic_only,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=progress,
        **options,
    )
    summary = result.summary()
    from twor_sym._io import write_directory

    files = map_files(result)
    write_directory(files, args.out)
    kind = "quintic" if args.quintic_only else "optimal"
    print(
        f"wrote {len(files)} files to {args.out}/: {kind} moves, elbow down cheaper at "
        f"{summary[kind]['elbow_down_cheaper']} of {summary[kind]['costed']} targets; {result.seconds:.1f} s on "
        f"{result.engine}"
    )
    return 0
