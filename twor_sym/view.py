"""A 3-D view of any arm as one self-contained HTML file.

It shows the arm's links and frames, has a slider per joint, and plays motions (a plan's, a simulation's).

The page needs no server and no network: its JavaScript (``templates/view.js``, shipped in the package, drawing
on a 2-D canvas with no library) and its data are inside it. The data are the numbers the URDF export is built
from (``export.chain``: each joint's placement in its parent link, the joint types, the tool frame, gravity), so
the view shows the arm that ``export_urdf`` writes and Pinocchio reads. Text from a user's file (the arm's title,
a motion's name) reaches the page only through HTML escaping, and the data only as JSON with ``<``, ``>`` and ``&``
escaped, so no string can close the script that holds it.
"""

from __future__ import annotations

import html
import json
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from twor_sym._csv import read_columns
from twor_sym.arm import SerialArm
from twor_sym.errors import InvalidArgumentError

# The marker of a page this module wrote: `twor-sym view --out FILE` replaces FILE only if it carries it.
GENERATOR = '<meta name="generator" content="twor-sym view">'
# The most samples of one motion a page holds (a 10 s motion at 1 kHz); longer ones are thinned evenly.
MAX_SAMPLES = 10_001


def _json_for_script(value: Any) -> str:
    """JSON that cannot end the <script> element holding it, nor open a comment or a CDATA section."""
    text = json.dumps(value, allow_nan=False, separators=(",", ":"))
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _range(arm: SerialArm, i: int) -> list[float]:
    lo, hi = (float(v) for v in arm.joint_limits[i])
    if arm.joint_types[i] == "prismatic":
        return [lo if np.isfinite(lo) else -1.0, hi if np.isfinite(hi) else 1.0]
    return [max(lo, -np.pi) if np.isfinite(lo) else -np.pi, min(hi, np.pi) if np.isfinite(hi) else np.pi]


def view_data(arm: SerialArm, motions: Mapping[str, tuple[Any, Any]] | None = None, q0: Any = None) -> dict[str, Any]:
    """The numbers the page is drawn from: the chain, the joint ranges, the initial q and the motions.

    ``motions`` maps a name to ``(t, q)``: times in s, increasing, shape (m,); joint values (m, n) in rad or m.
    """
    from twor_sym.export import chain

    c = chain(arm)
    ranges = [_range(arm, i) for i in range(arm.n)]
    start = np.zeros(arm.n) if q0 is None else np.asarray(q0, dtype=float)
    if start.shape != (arm.n,) or not np.isfinite(start).all():
        raise InvalidArgumentError(f"q0 must be {arm.n} finite joint values, not {np.asarray(q0).tolist()!r}")
    if q0 is None:  # a joint whose range excludes 0 starts mid-range
        start = np.array([0.0 if lo <= 0.0 <= hi else 0.5 * (lo + hi) for lo, hi in ranges])
    entries = []
    for name, (t, q) in (motions or {}).items():
        t, q = np.asarray(t, dtype=float), np.asarray(q, dtype=float)
        if t.ndim != 1 or q.shape != (t.size, arm.n) or t.size < 2:
            raise InvalidArgumentError(
                f"motion {name!r}: t must have shape (m,) with m >= 2 and q shape (m, {arm.n}); "
                f"got {t.shape} and {q.shape}"
            )
        if not (np.isfinite(t).all() and np.isfinite(q).all() and (np.diff(t) > 0).all()):
            raise InvalidArgumentError(f"motion {name!r}: the times must increase and every value be finite")
        if t.size > MAX_SAMPLES:
            keep = np.unique(np.linspace(0, t.size - 1, MAX_SAMPLES).round().astype(int))
            t, q = t[keep], q[keep]
        entries.append({"name": str(name), "t": t.tolist(), "q": q.tolist()})
    kinds = arm.joint_types
    prismatic_reach = sum(max(abs(lo), abs(hi)) for (lo, hi), kind in zip(ranges, kinds) if kind == "prismatic")
    return {
        "placements": [p.ravel().tolist() for p in c["placements"]],
        "tool": np.asarray(c["tool"]).ravel().tolist(),
        "gravity": np.asarray(c["gravity"], dtype=float).tolist(),
        "joint_types": list(arm.joint_types),
        "ranges": ranges,
        "q0": start.tolist(),
        "planar": bool(arm.model.planar),
        "prismatic_reach": float(prismatic_reach),
        "motions": entries,
    }


def view_html(arm: SerialArm, motions: Mapping[str, tuple[Any, Any]] | None = None, q0: Any = None) -> str:
    """The self-contained HTML page of ``arm`` (see the module's docstring)."""
    script = resources.files("twor_sym").joinpath("templates", "view.js").read_text(encoding="utf-8")
    if "</script" in script.lower():  # our own file: a guard against an edit that would break the page
        raise AssertionError("view.js must not contain '</script'")
    title = html.escape(f"{arm.model.title}: twor-sym view", quote=True)
    data = _json_for_script(view_data(arm, motions, q0))
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
{GENERATOR}
<title>{title}</title>
<style>
body {{ font: 14px sans-serif; margin: 0; display: flex; }}
#panel {{ padding: 12px; width: 290px; }}
#panel label {{ display: block; margin: 6px 0; white-space: nowrap; }}
#panel input[type=range] {{ width: 170px; vertical-align: middle; }}
canvas {{ border-left: 1px solid #ccc; cursor: grab; }}
#errors {{ color: #b00; white-space: pre-wrap; }}
</style>
</head>
<body data-frames="0">
<div id="panel">
<h3>{html.escape(arm.model.title)}</h3>
<div id="joints"></div>
<div id="player"><select id="motion"></select> <button id="play">play</button> <span id="clock"></span></div>
<p>Drag to turn the view, scroll to zoom. Tool position (m): <span id="tool"></span></p>
<pre id="errors"></pre>
</div>
<canvas id="view" width="760" height="600"></canvas>
<script id="arm-data" type="application/json">{data}</script>
<script>
{script}
</script>
</body>
</html>
"""


def read_motion_csv(path: Path, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``t`` and ``q1 .. qn`` of a CSV file by their header names (a plan's ``plan_elbow_<e>.csv``), in s and rad.

    Read as ``identify`` reads its measurements (``twor_sym._csv``); a plan's other columns are allowed.
    """
    need = ["t", *(f"q{j}" for j in range(1, n + 1))]
    optional = [f"{p}{j}" for p in ("dq", "ddq", "tau") for j in range(1, n + 1)]
    col, _ = read_columns(path, n, need, optional, f"t,q1..q{n}", min_rows=2)
    return col["t"], np.stack([col[f"q{j}"] for j in range(1, n + 1)], axis=1)


def plan_motions(directory: Path, n: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The motions of a ``twor-sym plan`` output directory: each ``plan_elbow_<e>.csv``, named after its elbow."""
    directory = Path(directory)
    if not directory.is_dir():
        raise InvalidArgumentError(f"--plan {directory}: not a directory; give the --out directory of twor-sym plan")
    files = sorted(directory.glob("plan_elbow_*.csv"))
    if not files:
        raise InvalidArgumentError(f"--plan {directory}: no plan_elbow_<e>.csv in it (the files twor-sym plan writes)")
    return {f"elbow {p.stem.removeprefix('plan_elbow_')}": read_motion_csv(p, n) for p in files}
