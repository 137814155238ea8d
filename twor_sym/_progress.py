"""Progress of long work, on standard error: one line a stage, with the seconds since the start; silent when quiet.

Loops of many similar steps (the workspace map's rows of targets) report through ``Progress.advance``, which draws
a tqdm bar on a terminal when tqdm is installed and prints a line every ``every`` seconds otherwise.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO


class Progress:
    """Stage lines (``step``) and loop progress (``advance``) for one command, prefixed with its name."""

    def __init__(self, prefix: str, quiet: bool = False, stream: TextIO | None = None, every: float = 5.0) -> None:
        self.prefix = prefix
        self.quiet = quiet
        self.stream = stream
        self.every = every
        self.start = time.perf_counter()
        self._last = -float("inf")
        self._bar: Any = None

    def _out(self) -> TextIO:
        return self.stream if self.stream is not None else sys.stderr

    def elapsed(self) -> float:
        """Seconds since this progress started."""
        return time.perf_counter() - self.start

    def step(self, message: str) -> None:
        """Say which stage starts (or ended), with the time so far."""
        if not self.quiet:
            print(f"{self.prefix}: [{self.elapsed():6.1f} s] {message}", file=self._out(), flush=True)

    def advance(self, done: int, total: int, what: str) -> None:
        """Say that ``done`` of ``total`` steps of ``what`` are done.

        On a terminal with tqdm installed (the ``plan`` extra) this draws one bar; elsewhere (a log, a pipe) it
        prints a stage line at most every ``every`` seconds, and the last one.
        """
        if self.quiet:
            return
        out = self._out()
        if self._bar is None and out.isatty():
            try:
                from tqdm import tqdm
            except ImportError:
                self._bar = False
            else:
                self._bar = tqdm(total=total, desc=f"{self.prefix}: {what}", file=out, leave=False)
        if self._bar:
            self._bar.update(done - self._bar.n)
            if done >= total:
                self._bar.close()
                self._bar = None
                self.step(f"{what}: {done} of {total}")
            return
        now = time.perf_counter()
        if done >= total or now - self._last >= self.every:
            self._last = now
            self.step(f"{what}: {done} of {total}")
