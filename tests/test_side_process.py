"""core.side_process: a check run in a forked child gives the serial result, also when the child fails
or stalls (an OCCT boolean in a child forked after parallel booleans waits forever)."""

from __future__ import annotations

import os
import signal
import sys
import time

import build123d as bd
import pytest

from core import side_process
from core.side_process import SideTask


def _pid() -> int:
    return os.getpid()


def _distance(a: bd.Shape, b: bd.Shape) -> float:
    return float(a.distance_to(b))


def _cut_volume(a: bd.Shape, b: bd.Shape) -> float:
    return float((a - b).volume)


def _refuse(x: float) -> float:
    raise ValueError(f"refused {x}")


def test_runs_in_a_child_and_gives_the_parents_answer():
    ran_in = SideTask(_pid).result()
    assert (ran_in != os.getpid()) == ((os.cpu_count() or 1) > 1)  # a child on two cores, the parent on one
    box = bd.Box(10, 10, 10) - bd.Cylinder(2, 20)  # the parent has used OCCT's parallel booleans
    other = bd.Pos(30, 0, 0) * bd.Box(10, 10, 10)
    assert SideTask(_distance, box, other).result() == pytest.approx(20.0, abs=1e-9)


def test_the_childs_exception_is_raised_by_the_parent():
    with pytest.raises(ValueError, match="refused 2.5"):
        SideTask(_refuse, 2.5).result()


def test_a_stalled_child_is_killed_and_the_parent_computes_it(monkeypatch):
    monkeypatch.setattr(side_process, "STALL_SECONDS", 1.0)
    box = bd.Box(10, 10, 10) - bd.Cylinder(2, 20)  # the parent's thread pool is up
    t0 = time.monotonic()
    got = SideTask(_cut_volume, box, bd.Box(5, 5, 20)).result()
    # the 5 x 5 column contains the radius-2 hole: 10 x 10 x 10 less a 5 x 5 x 10 column, by hand
    assert got == pytest.approx(1000.0 - 250.0, rel=1e-9)
    assert time.monotonic() - t0 < 30


def test_a_cancelled_child_is_stopped_and_result_computes_in_the_parent():
    task = SideTask(time.sleep, 60.0)
    proc = task.proc
    t0 = time.monotonic()
    task.cancel()
    assert time.monotonic() - t0 < 10  # killed, not waited for
    assert proc is None or (not proc.is_alive() and proc.exitcode is not None)
    task.cancel()  # a second cancel is harmless
    assert SideTask(_pid).result() != 0
    late = SideTask(_pid)
    late.cancel()
    assert late.result() == os.getpid()  # no child left to ask: the parent computes it


def test_a_child_starts_under_a_stdin_without_close(monkeypatch):
    """FreeCAD's GUI replaces sys.stdin with a stream that has no close(), which multiprocessing's forked
    child calls first (util._close_stdin): every child then died before running anything."""
    console_stdin = object()  # no close(), like FreeCAD's console stream
    monkeypatch.setattr("sys.stdin", console_stdin)
    task = SideTask(_pid)
    ran_in = task.result()
    assert task.from_child == ((os.cpu_count() or 1) > 1)
    assert (ran_in != os.getpid()) == task.from_child
    assert sys.stdin is console_stdin  # the parent's stream is put back


def _host_crash_handler(signum, frame) -> None:  # stands for FreeCAD's SIGSEGV handler
    raise AssertionError("never called")


def test_a_child_does_not_inherit_the_hosts_crash_handler():
    """FreeCAD's SIGSEGV handler, inherited by a forked child, printed "Program received signal SIGSEGV" and a
    60-frame backtrace whenever OCCT crashed in a fillet attempt; a child now crashes quietly."""
    previous = signal.signal(signal.SIGSEGV, _host_crash_handler)
    try:
        task = SideTask(signal.getsignal, signal.SIGSEGV)
        got = task.result()
    finally:
        signal.signal(signal.SIGSEGV, previous if previous is not None else signal.SIG_DFL)
    if task.from_child:
        assert got == signal.SIG_DFL
