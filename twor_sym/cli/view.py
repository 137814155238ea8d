"""``twor-sym view``: one self-contained HTML page showing an arm in 3-D, and the motions of a plan."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from twor_sym._io import claim_file, write_atomic
from twor_sym.errors import InvalidArgumentError
from twor_sym.models import SHIPPED, by_name, load


def add_parser(sub: Any) -> None:
    """Add ``view`` to the subcommands ``sub`` of the ``twor-sym`` parser."""
    view = sub.add_parser("view", help="write a self-contained HTML page showing the arm in 3-D (and a plan's motion)")
    view.add_argument(
        "arm", nargs="?", default="twor", metavar="ARM", help=f"a shipped arm ({', '.join(SHIPPED)}) or a generated DIR"
    )
    view.add_argument("--plan", type=Path, metavar="DIR", help="play the motions of a `twor-sym plan --out DIR`")
    view.add_argument(
        "--motion",
        type=Path,
        action="append",
        default=[],
        metavar="FILE",
        help="play a motion from a CSV file with columns t and q1..qn by name (a simulation's); repeatable",
    )
    view.add_argument(
        "--out", type=Path, required=True, metavar="FILE", help="the HTML file (new, or a view twor-sym wrote)"
    )
    view.set_defaults(func=_cmd_view)


def _cmd_view(args: argparse.Namespace) -> int:
    from twor_sym.view import GENERATOR, plan_motions, read_motion_csv, view_html

    if not str(args.out).strip():
        raise InvalidArgumentError("--out must name a file")
    claim_file(args.out, GENERATOR.encode())
    if args.arm in SHIPPED:
        arm = by_name(args.arm)
    elif Path(args.arm).is_dir():
        arm = load(args.arm)
    else:
        raise InvalidArgumentError(f"ARM {args.arm!r} is neither a shipped arm ({', '.join(SHIPPED)}) nor a directory")
    motions = plan_motions(args.plan, arm.n) if args.plan is not None else {}
    for path in args.motion:
        if not path.is_file():
            raise InvalidArgumentError(f"--motion {path}: no such file")
        motions[path.stem] = read_motion_csv(path, arm.n)
    write_atomic(args.out, view_html(arm, motions).encode())
    print(f"wrote {args.out} (open it in a browser: no server, no network)", file=sys.stderr)
    return 0
