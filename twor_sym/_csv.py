"""Comma-separated tables of a user's samples, read by column name.

The one reader of ``identify``'s measurements and of the motions ``twor-sym view`` plays.

Columns are found by their header names, in any order; a column of a joint the arm does not have (``q3`` for a
2-joint arm) is refused; other unknown columns (a motor current, a label) are ignored. A UTF-8 byte-order mark and
blank lines are skipped; a file separated by semicolons, tabs or spaces is named as such. Every value must be a
finite number of a supported magnitude.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from twor_sym.errors import InvalidArgumentError

MAX_ROWS = 5_000_000
MAX_VALUE = 1e9  # the largest |value| read for q, dq, ddq, tau (SI units): past it a square overflows the estimate
MAX_TIME = 1e12  # the largest |t|, s (time stamps since an epoch fit)
JOINT_COLUMN = re.compile(r"^(q|dq|ddq|tau)\d+$")


def read_columns(
    path: str | Path, n: int, need: Sequence[str], optional: Sequence[str], expected: str, min_rows: int
) -> tuple[dict[str, np.ndarray], list[int]]:
    """The columns ``need`` (and those of ``optional`` present) of ``path`` by name, and each row's line number.

    ``expected`` describes the header in the errors; at least ``min_rows`` rows are required.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidArgumentError(f"{path}: cannot be read as text ({exc.__class__.__name__}: {exc})") from None
    numbered = [(i, row) for i, row in enumerate(csv.reader(io.StringIO(text)), start=1) if any(f.strip() for f in row)]
    if not numbered:
        raise InvalidArgumentError(f"{path}: empty; expected a header {expected}")
    _, raw_header = numbered[0]
    header = [h.strip() for h in raw_header]
    rows = numbered[1:]
    if len(header) == 1:
        for name, sep in (("semicolons", ";"), ("tabs", "\t"), ("spaces", " ")):
            if sep in raw_header[0].strip():
                raise InvalidArgumentError(
                    f"{path}: the header is separated by {name}, not commas; twor-sym reads comma-separated CSV "
                    f"({expected}): convert the file, e.g. replace {sep!r} by ','"
                )
    if len(rows) > MAX_ROWS:
        raise InvalidArgumentError(f"{path}: {len(rows)} rows; at most {MAX_ROWS} are read")
    if len(set(header)) != len(header):
        repeated = sorted({h for h in header if header.count(h) > 1})
        raise InvalidArgumentError(f"{path}: column {repeated[0]!r} repeats in the header")
    joint = [h for h in header if h not in need and h not in optional and JOINT_COLUMN.match(h)]
    if joint:
        raise InvalidArgumentError(
            f"{path}: column {joint[0]!r} is for a joint this {n}-joint arm does not have; give the file of "
            f"this arm, or choose the arm it was measured on"
        )
    missing = [c for c in need if c not in header]
    if missing:
        raise InvalidArgumentError(
            f"{path}: missing columns {', '.join(missing)}; the header must hold {','.join(need)}"
        )
    values = np.empty((len(rows), len(header)))
    for k_row, (i, row) in enumerate(rows):
        if len(row) != len(header):
            raise InvalidArgumentError(f"{path}, line {i}: {len(row)} fields; the header has {len(header)}")
        for k, field in enumerate(row):
            try:
                v = float(field)
            except ValueError:
                raise InvalidArgumentError(f"{path}, line {i}, column {header[k]}: {field!r} is not a number") from None
            if not math.isfinite(v):
                raise InvalidArgumentError(f"{path}, line {i}, column {header[k]}: {field!r} is not finite")
            limit = MAX_TIME if header[k] == "t" else MAX_VALUE
            if abs(v) > limit:
                raise InvalidArgumentError(
                    f"{path}, line {i}, column {header[k]}: {v:g} is outside the supported magnitudes "
                    f"(|value| <= {limit:g}, SI units)"
                )
            values[k_row, k] = v
    if values.shape[0] < min_rows:
        raise InvalidArgumentError(f"{path}: {values.shape[0]} samples; at least {min_rows} are needed")
    return {h: values[:, k] for k, h in enumerate(header)}, [i for i, _ in rows]
