"""Timing shared by the benchmark modules: calibrated repeats of a call, and what machine a run ran on."""

from __future__ import annotations

import os
import platform
import statistics
import timeit
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


def _stats(samples: list[float]) -> dict[str, float]:
    q = statistics.quantiles(samples, n=4) if len(samples) > 1 else [samples[0]] * 3
    return {"median": statistics.median(samples), "p25": q[0], "p75": q[2], "repeats": len(samples)}


def time_call(fn: Callable[[], Any], repeats: int = 15, target: float = 0.02) -> dict[str, float]:
    """Seconds per call of ``fn``: ``repeats`` timings of a loop calibrated to about ``target`` seconds."""
    number = 1
    while True:
        t = timeit.timeit(fn, number=number)
        if t >= target / 5 or number >= 1 << 22:
            break
        number *= 4
    number = max(1, int(number * target / max(t, 1e-9)))
    return _stats([t / number for t in timeit.repeat(fn, number=number, repeat=repeats)])


def machine() -> dict[str, Any]:
    """What this run ran on."""
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import casadi
    import pinocchio

    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "casadi": casadi.__version__,
        "pinocchio": pinocchio.__version__,
        "platform": platform.platform(),
    }
