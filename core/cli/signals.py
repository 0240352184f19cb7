"""SIGINT and SIGTERM end a command quietly: exit 130 / 143 (128 + signal number), one line on stderr.

The handlers raise `Interrupted` (a BaseException, so no `except Exception` in a stage swallows it); the
`finally` blocks on the way out remove staging folders (core.io.outdir), and core.cli.main prints the line.
Forked workers (the fillet attempts) get the default handlers back, so a Ctrl-C that reaches the whole
process group ends them silently instead of printing their tracebacks; `stop_children` ends the rest.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from types import FrameType

_NAMES = {signal.SIGINT: "SIGINT", signal.SIGTERM: "SIGTERM"}


class Interrupted(BaseException):
    """The run was stopped by a signal; `code` is the exit status (128 + signal number)."""

    def __init__(self, signum: int):
        super().__init__(_NAMES.get(signum, f"signal {signum}"))
        self.code = 128 + int(signum)


def _raise(signum: int, frame: FrameType | None) -> None:
    raise Interrupted(signum)


def _default_in_child() -> None:
    for sig in _NAMES:
        signal.signal(sig, signal.SIG_DFL)


_fork_hook = False


def install() -> None:
    """Route SIGINT and SIGTERM to `Interrupted` (main thread only, as Python requires)."""
    global _fork_hook
    for sig in _NAMES:
        signal.signal(sig, _raise)
    if not _fork_hook:
        os.register_at_fork(after_in_child=_default_in_child)
        _fork_hook = True


def stop_children() -> None:
    """End the worker processes this run started (they hold no result anyone will read)."""
    for child in multiprocessing.active_children():
        child.kill()
        child.join()
