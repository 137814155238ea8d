"""The ``twor-sym`` command: ``paper`` (the paper's study), ``export`` (URDF/MJCF), ``verify`` (engines)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from twor_sym._io import write_atomic
from twor_sym.twor import TwoR
from twor_sym.backends import DEFAULT_PARAMS


def _add_arm_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("arm parameters (SI units; default: the paper's arm)")
    defaults = DEFAULT_PARAMS
    for name, unit, doc in (
        ("l1", "m", "length of link 1"),
        ("l2", "m", "length of link 2"),
        ("m1", "kg", "mass of link 1"),
        ("m2", "kg", "mass of link 2"),
        ("lc1", "m", "distance of link 1's centre of mass from joint 1 (default: l1, at the link end)"),
        ("lc2", "m", "distance of link 2's centre of mass from joint 2 (default: l2, at the link end)"),
        ("I1", "kg m^2", "inertia of link 1 about its centre of mass, about z"),
        ("I2", "kg m^2", "inertia of link 2 about its centre of mass, about z"),
        ("g", "m/s^2", "gravity along the base -y axis"),
    ):
        default = None if name.startswith("lc") else defaults[name]
        shown = "" if default is None else f" (default {default:g})"
        group.add_argument(f"--{name}", type=float, default=default, metavar=unit, help=f"{doc}{shown}")


def _arm(args: argparse.Namespace) -> TwoR:
    names = ("l1", "l2", "m1", "m2", "lc1", "lc2", "I1", "I2", "g")
    return TwoR(**{k: getattr(args, k) for k in names})


def _cmd_export(args: argparse.Namespace) -> int:
    from twor_sym.export import export_mjcf, export_urdf

    text = export_urdf(_arm(args)) if args.format == "urdf" else export_mjcf(_arm(args))
    if args.output is None:
        sys.stdout.write(text)
    else:
        write_atomic(Path(args.output), text.encode())
        print(f"wrote {args.output}", file=sys.stderr)
    return 0


def _cmd_verify(args: argparse.Namespace) -> int:
    from twor_sym.verify import format_table, run_all

    arm = _arm(args)
    checks = run_all(arm, samples=args.samples, seed=args.seed)
    table = format_table(arm, checks)
    print(table)
    if args.output:
        write_atomic(Path(args.output), (table + "\n").encode())
    return 0 if all(c.passed for c in checks) else 1


def _cmd_paper(args: argparse.Namespace) -> int:
    from twor_sym.study import run_paper_study

    run_paper_study(args)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``twor-sym``."""
    parser = argparse.ArgumentParser(
        prog="twor-sym",
        description="Kinematics and dynamics of the planar 2-R arm: the paper's study, export, verification.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    paper = sub.add_parser("paper", help="reproduce the paper's elbow-up/elbow-down study and write a report")
    from twor_sym.study import add_paper_options

    add_paper_options(paper)
    _add_arm_options(paper)
    paper.set_defaults(func=_cmd_paper)

    export = sub.add_parser("export", help="write the arm as URDF or MuJoCo MJCF")
    export.add_argument("--format", choices=("urdf", "mjcf"), required=True, help="output format")
    export.add_argument("-o", "--output", metavar="FILE", help="output file (default: standard output)")
    _add_arm_options(export)
    export.set_defaults(func=_cmd_export)

    verify = sub.add_parser("verify", help="check the model against Pinocchio and MuJoCo and print a table")
    verify.add_argument("--samples", type=int, default=100, help="random states per check (default 100)")
    verify.add_argument("--seed", type=int, default=0, help="seed of the random states (default 0)")
    verify.add_argument("-o", "--output", metavar="FILE", help="also write the table to FILE (Markdown)")
    _add_arm_options(verify)
    verify.set_defaults(func=_cmd_verify)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except (ValueError, TypeError, ImportError) as exc:  # TworSymError is a ValueError
        print(f"twor-sym {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
