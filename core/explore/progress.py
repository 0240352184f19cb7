"""The progress line of an exploration on stderr: done / failed / running, and the best so far."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """Redraws one line in place on a terminal; elsewhere (a log, a pipe) prints a line per change."""

    def __init__(self, total: int, skipped: int = 0, stream: TextIO | None = None, enabled: bool = True):
        self.total, self.skipped = total, skipped
        self.done = self.failed = self.running = 0
        self.best = "-"
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()

    def line(self) -> str:
        n = self.done + self.failed
        width = 24
        fill = int(width * n / self.total) if self.total else width
        return (
            f"explore [{'#' * fill}{'.' * (width - fill)}] {n}/{self.total} done {self.done}, failed "
            f"{self.failed}, running {self.running}"
            + (f", resumed {self.skipped}" if self.skipped else "")
            + f" | best: {self.best} | {time.perf_counter() - self.t0:.0f} s"
        )

    def update(self, **state) -> None:
        for k, v in state.items():
            setattr(self, k, v)
        if not self.enabled:
            return
        if self.tty:
            self.stream.write("\r\x1b[2K" + self.line())
        else:
            self.stream.write(self.line() + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()
