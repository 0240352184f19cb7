"""One computation in a forked child, side by side with the parent's own work (docs/design.md section 17.7).

The machine the issue times has two cores, and a design's final checks are independent of each other, so
one of them can run in a child while the parent runs the rest.  Only work that uses no OCCT thread pool
may go there: a child forked after the parent's parallel booleans or meshes inherits the pool without its
threads, and a boolean or a parallel BRepMesh in it waits forever (measured: BRepExtrema distances and
solid classification finish; a boolean and a parallel BRepMesh hang).  So a child that makes no CPU
progress for STALL_SECONDS is killed, and every failure of the child (an exception, a stall, no fork)
falls back to computing in the parent: the result, or the exception, is the serial one.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import pickle
import signal
import sys
import time
from collections.abc import Callable
from typing import Any, Generic, TypeVar

T = TypeVar("T")
STALL_SECONDS = 20.0  # wall seconds without CPU progress that mark a child as stuck
_TICK = os.sysconf("SC_CLK_TCK")


def cpu_seconds_of(pid: int) -> float | None:
    """CPU seconds (user + system) process pid has used so far, None once it is gone (Linux /proc)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / _TICK


def message_ready(proc, conn, poll_seconds: float, stall_seconds: float) -> bool:
    """Wait for a forked child's message on conn: True when one is ready, False when the child ended
    without one or made no CPU progress for stall_seconds (stuck, never merely slow)."""
    used, still = 0.0, time.monotonic()
    while not conn.poll(poll_seconds):
        if not proc.is_alive() and not conn.poll(0):
            return False
        now = cpu_seconds_of(proc.pid)
        if now is not None and now > used:
            used, still = now, time.monotonic()
        elif time.monotonic() - still > stall_seconds:
            return False
    return True


def _can_fork() -> bool:
    """A fork is possible and useful: Linux /proc for the stall guard, more than one core, and not a
    daemonic process (multiprocessing forbids those children)."""
    return (
        "fork" in mp.get_all_start_methods()
        and os.path.exists(f"/proc/{os.getpid()}/stat")
        and (os.cpu_count() or 1) > 1
        and not mp.current_process().daemon
    )


def start_forked(proc) -> None:
    """proc.start() for a fork-context process.  multiprocessing's child first calls sys.stdin.close(),
    and FreeCAD's GUI console stream has none: the child died before running anything (every check fell
    back to the parent, every fillet counted as stopped at its limit).  A child forked while sys.stdin is
    None skips that step; the parent's stream is put back at once."""
    stdin = sys.stdin
    if stdin is None or callable(getattr(stdin, "close", None)):
        proc.start()
        return
    sys.stdin = None  # type: ignore[assignment]
    try:
        proc.start()
    finally:
        sys.stdin = stdin


def in_child() -> None:
    """First step of every forked child: a crash in OCCT ends it quietly.  The host's crash handler is
    inherited by the fork (FreeCAD's prints "Program received signal SIGSEGV" and a backtrace); the
    parent only needs the child gone (it then computes the call itself, or counts a failed attempt)."""
    signal.signal(signal.SIGSEGV, signal.SIG_DFL)


def _child(fn: Callable[..., Any], args: tuple, conn) -> None:
    in_child()
    try:
        payload = pickle.dumps(("ok", fn(*args)))
    except Exception:  # the parent computes it again and raises it with its own traceback
        payload = pickle.dumps(("failed", None))
    conn.send_bytes(payload)
    conn.close()


class SideTask(Generic[T]):
    """fn(*args) started in a forked child; result() returns it (computed in the parent when the child
    could not give it).  fn's result must pickle; fn must not use OCCT's thread pool (module docstring)."""

    def __init__(self, fn: Callable[..., T], *args: Any):
        self.fn, self.args = fn, args
        self.proc = None
        self.from_child = False  # result() gave the child's answer (not the parent's fallback)
        if _can_fork():
            ctx = mp.get_context("fork")
            self.conn, child = ctx.Pipe(duplex=False)
            self.proc = ctx.Process(target=_child, args=(fn, args, child), daemon=True)
            start_forked(self.proc)
            child.close()

    def _message(self) -> tuple | None:
        """The child's (status, value), or None when it ended without one or stalled."""
        if not message_ready(self.proc, self.conn, 0.05, STALL_SECONDS):
            return None
        try:
            return pickle.loads(self.conn.recv_bytes())
        except EOFError:
            return None

    def cancel(self) -> None:
        """Stop the child without its result (the caller no longer needs it); result() would then compute
        in the parent."""
        if self.proc is None:
            return
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join()
        self.conn.close()
        self.proc = None

    def result(self) -> T:
        if self.proc is None:
            return self.fn(*self.args)
        msg = self._message()
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join()
        self.conn.close()
        if msg is None or msg[0] != "ok":
            return self.fn(*self.args)
        self.from_child = True
        return msg[1]
