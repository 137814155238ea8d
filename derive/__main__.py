"""``python -m derive``: regenerate ``generated/`` (``make derive``), check it, or derive one description file.

* ``python -m derive``: every shipped model into ``generated/``;
* ``python -m derive --check``: compare instead of writing; exit 1 with a diff and "run make derive" if stale;
* ``python -m derive ARM.toml --out DIR``: the arm of a description file into ``DIR`` (its own tree).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from derive.codegen import REPO, compare_or_update_directory, render_model, render_package
from derive.description import DescriptionError, load_description
from derive.model import shipped_models


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    parser = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    parser.add_argument("description", nargs="?", type=Path, help="a robot description file (TOML); default: shipped")
    parser.add_argument("--out", type=Path, default=None, help="output directory (default: generated/)")
    parser.add_argument("--check", action="store_true", help="compare instead of writing; exit 1 with a diff if stale")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    if args.description is not None:
        if args.out is None:
            parser.error("--out DIR is required with a description file")
        try:
            files = render_model(load_description(args.description))
        except DescriptionError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
    else:
        files = render_package(shipped_models())
    out = args.out if args.out is not None else REPO / "generated"
    diff = compare_or_update_directory(files, out, update=not args.check)
    elapsed = time.perf_counter() - start
    if args.check:
        if diff:
            sys.stdout.write(diff)
            print(f"\n{out} is stale: run make derive", file=sys.stderr)
            return 1
        print(f"{out} is up to date ({len(files)} files, {elapsed:.2f} s)")
        return 0
    print(f"wrote {len(files)} files to {out} in {elapsed:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
