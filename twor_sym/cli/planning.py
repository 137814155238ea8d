"""``twor-sym plan`` and ``twor-sym map``: the planner's subcommands (parsing, then one call each)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from twor_sym._progress import Progress
from twor_sym._validate import positive_number
from twor_sym.cli.options import add_arm_options, bounded_count, claim_output, paper_arm
from twor_sym.errors import InvalidArgumentError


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
        help="positive-work (default), absolute-work, regen and bus (with --eta), electrical (with --motor-r and "
        "--motor-k), effort, time",
    )
    plan.add_argument("--tau-max", type=float, nargs=2, metavar=("T1", "T2"), help="torque limits, N m")
    plan.add_argument(
        "--eta", type=float, metavar="ETA", help="regen and bus: the fraction of braking energy returned, 0 to 1"
    )
    plan.add_argument(
        "--motor-r", type=float, nargs=2, metavar=("R1", "R2"), help="electrical: each motor's resistance, ohm"
    )
    plan.add_argument(
        "--motor-k",
        type=float,
        nargs=2,
        metavar=("K1", "K2"),
        help="electrical: each motor's torque constant at the joint (gear ratio included), N m/A",
    )
    plan.add_argument("--elbow", choices=("up", "down", "all"), default="all", help="which posture (default: all)")
    plan.add_argument(
        "--end-velocity", choices=("paper", "rest"), default="rest", help="boundary states: at rest, or the paper's"
    )
    _add_spline_options(plan)
    plan.add_argument(
        "--transcription",
        choices=("flat", "rk4"),
        default="flat",
        help="flat: B-splines, exact torques (default; under a second for least positive work); rk4: multiple "
        "shooting, closer to a kick-coast-catch optimum of the positive work (tens of seconds)",
    )
    plan.add_argument(
        "--intervals",
        type=bounded_count,
        metavar="N",
        help="intervals of the rk4 transcription (default 100; --transcription rk4 only)",
    )
    plan.add_argument(
        "--workers",
        type=bounded_count,
        metavar="N",
        help="local processes for the postures (default: the machine's cores)",
    )
    plan.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory (replaced whole)")
    plan.add_argument("--quiet", action="store_true", help="print no progress, only the result and errors")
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
    _add_spline_options(wmap)
    wmap.add_argument("--quintic-only", action="store_true", help="cost the quintic moves only (no solves)")
    wmap.add_argument("--workers", type=int, metavar="N", help="local processes (default: the machine's cores)")
    wmap.add_argument("--scheduler", metavar="ADDRESS", help="a Dask distributed scheduler, e.g. tcp://host:8786")
    wmap.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory (replaced whole)")
    wmap.add_argument("--quiet", action="store_true", help="print no progress, only the result and errors")
    add_arm_options(wmap, other_models=False)
    wmap.set_defaults(func=_cmd_map)


def _add_spline_options(parser: Any) -> None:
    """``--controls`` and ``--degree``: the B-spline of each joint in the flat planner (``plan_flat``)."""
    parser.add_argument(
        "--controls",
        type=bounded_count,
        metavar="N",
        help="control points of each joint's B-spline (default 20; at least degree + 5, at most 500)",
    )
    parser.add_argument("--degree", type=bounded_count, metavar="N", help="degree of the B-splines, 3 to 9 (default 5)")


def _spline_options(args: argparse.Namespace) -> dict[str, Any]:
    """``--controls`` and ``--degree``, the flat planner's defaults where not given."""
    from twor_sym.plan.flat import DEFAULT_CONTROLS, DEFAULT_DEGREE

    controls = DEFAULT_CONTROLS if args.controls is None else args.controls
    return {"controls": controls, "degree": DEFAULT_DEGREE if args.degree is None else args.degree}


def _cmd_plan(args: argparse.Namespace) -> int:
    from twor_sym.paper.data import HOME
    from twor_sym.plan import OBJECTIVES
    from twor_sym.plan.postures import ELBOWS, compare_postures

    if args.objective not in OBJECTIVES:
        raise InvalidArgumentError(f"--objective {args.objective!r}; allowed: {', '.join(OBJECTIVES)}")
    if args.free_time and args.duration is not None:
        raise InvalidArgumentError("give --duration T or --free-time, not both")
    duration = (
        None
        if args.free_time
        else (1.0 if args.duration is None else positive_number("--duration", args.duration, 100.0))
    )
    start = tuple(HOME) if args.start is None else tuple(args.start)
    if not (np.isfinite(start).all() and np.isfinite(args.target).all()):
        raise InvalidArgumentError("--start and --target must be finite numbers (m)")
    if np.allclose(start, args.target, rtol=0.0, atol=1e-12):
        raise InvalidArgumentError(f"--target {args.target} is the start point: there is no move to plan")
    claim_output(args.out)
    if args.end_velocity == "paper":
        from twor_sym.paper.data import TARGET

        exact = (3**0.5 / 2, TARGET[1])
        if not (
            np.allclose(start, HOME)
            and (np.allclose(args.target, exact, atol=1e-3) or np.allclose(args.target, TARGET))
        ):
            raise InvalidArgumentError("--end-velocity paper is the paper's own case: --start 2 0 --target 0.866 1.5")
    arm = paper_arm(args)
    elbows = ELBOWS if args.elbow == "all" else (args.elbow,)
    if args.transcription == "rk4":
        if args.controls is not None or args.degree is not None:
            raise InvalidArgumentError("--controls and --degree shape the flat transcription's B-splines, not rk4's")
        options: dict[str, Any] = {"intervals": 100 if args.intervals is None else args.intervals}
        shape = f"RK4, {options['intervals']} intervals"
    else:
        if args.intervals is not None:
            raise InvalidArgumentError("--intervals applies to --transcription rk4 (the flat one takes --controls)")
        options = _spline_options(args)
        shape = f"B-splines of degree {options['degree']}, {options['controls']} control points a joint"
    if args.tau_max is not None:
        options["tau_max"] = [positive_number("--tau-max", v) for v in args.tau_max]
    if args.eta is not None:
        if args.objective not in ("regen", "bus"):
            raise InvalidArgumentError(f"--eta applies to the regen and bus objectives, not {args.objective}")
        if not 0.0 <= args.eta <= 1.0:
            raise InvalidArgumentError(
                f"--eta {args.eta:g} must be from 0 to 1 (the fraction of braking energy returned)"
            )
        options["eta"] = args.eta
    if (args.motor_r is None) != (args.motor_k is None):
        raise InvalidArgumentError("give both --motor-r and --motor-k (the electrical objective's motors), or neither")
    if args.motor_r is not None:
        if args.objective != "electrical":
            raise InvalidArgumentError(
                f"--motor-r and --motor-k apply to the electrical objective, not {args.objective}"
            )
        r = [positive_number("--motor-r", v, 1e6) for v in args.motor_r]
        k = [positive_number("--motor-k", v, 1e6) for v in args.motor_k]
        options["motor"] = (tuple(r), tuple(k))
    elif args.objective == "electrical":
        raise InvalidArgumentError("--objective electrical needs --motor-r R1 R2 (ohm) and --motor-k K1 K2 (N m/A)")
    progress = Progress("twor-sym plan", quiet=args.quiet)
    progress.step(
        f"solving the {args.objective} move of {', '.join('elbow ' + e for e in elbows)} "
        f"({shape}; the solver's iteration budget bounds each solve), then certifying each"
    )
    results = compare_postures(
        arm,
        start,
        tuple(args.target),
        duration=duration,
        objective=args.objective,
        end_velocity=args.end_velocity,
        elbows=elbows,
        workers=args.workers,
        transcription=args.transcription,
        **options,
    )
    summary = {
        "start": list(start),
        "target": list(args.target),
        "objective": args.objective,
        "end_velocity": args.end_velocity,
        "transcription": args.transcription,
        "postures": {f"elbow_{e}": r.to_json() for e, r in results.items()},
    }
    from twor_sym._io import write_directory
    from twor_sym.plan.report import plan_files

    progress.step(f"writing {args.out}")
    files = plan_files(summary, results, arm)
    write_directory(files, args.out)
    ranked = sorted(results.values(), key=lambda r: r.plan.cost)
    text = "; ".join(f"elbow {r.elbow}: {r.plan.cost:.1f}" for r in ranked)
    print(f"wrote {len(files)} files to {args.out}/: {args.objective} {text} (cheapest first)")
    return 0


def _cmd_map(args: argparse.Namespace) -> int:
    """``twor-sym map``: which elbow costs less over a grid of targets, quintic and optimal; map.json/csv/png."""
    from twor_sym.plan.report import map_files
    from twor_sym.plan.workspace import posture_map

    claim_output(args.out)
    arm = paper_arm(args)
    duration = positive_number("--duration", 1.0 if args.duration is None else args.duration, 1e4)
    if args.workers is not None and args.workers < 1:
        raise InvalidArgumentError(f"--workers must be at least 1, got {args.workers}")
    lines = Progress("twor-sym map", quiet=args.quiet)

    def progress(done: int, total: int) -> None:
        lines.advance(done, total, "rows of targets")

    options: dict[str, Any] = _spline_options(args)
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
