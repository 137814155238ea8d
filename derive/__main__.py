"""``python -m derive``: regenerate ``generated/`` (``make derive``), or check that it is up to date.

A user's description file is derived by ``twor-sym derive ARM.toml --out DIR`` (which also compiles it).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from derive.codegen import REPO, compare_or_update_directory, render_package
from derive.ik_solve import summary as ik_summary
from derive.shipped import shipped_models


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    parser = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    parser.add_argument("--out", type=Path, default=REPO / "generated", help="output directory (default: generated/)")
    parser.add_argument("--check", action="store_true", help="compare instead of writing; exit 1 with a diff if stale")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    models = shipped_models()
    if not args.check:  # the family of each arm's geometry, and whether its closed form is generated
        for model in models:
            print(f"{model.name}: {ik_summary(model)}", file=sys.stderr)
    files = render_package(models)
    diff = compare_or_update_directory(files, args.out, update=not args.check)
    elapsed = time.perf_counter() - start
    if args.check:
        if diff:
            sys.stdout.write(diff)
            print(f"\n{args.out} is stale: run make derive", file=sys.stderr)
            return 1
        print(f"{args.out} is up to date ({len(files)} files, {elapsed:.2f} s)")
        return 0
    if diff:
        print(f"wrote {len(files)} files and their manifest to {args.out} in {elapsed:.2f} s")
    else:
        print(f"{args.out} is up to date ({len(files)} files, {elapsed:.2f} s): nothing written")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
