"""One OCCT fillet attempt in a forked child, bounded by CPU time, and the CPU budget of a stage.

A failing OCCT fillet can run for ~30 s (docs/design.md section 8, "Fillets"), so every attempt runs
in a forked child that the kernel stops at its CPU-time limit (RLIMIT_CPU: SIGXCPU at the limit,
SIGKILL one second later).  CPU time, not wall time: on a loaded machine a child waits for a core
far longer than it computes, and a wall-clock limit then cut off attempts that a quiet machine
finishes, so the rounded parts changed with the load (docs/design.md section 17.3).  The one wall
clock left is a stall guard: a child that used no CPU for STALL_SECONDS is stuck (e.g. a lock held
at fork time), never merely slow, and is killed.  Times in seconds, lengths in mm.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import resource
import tempfile
import time

import build123d as bd
import numpy as np
from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
from OCP.TopoDS import TopoDS

from core.geometry.mass import volume
from core.realize.tiling import one_solid

CPU_LIMIT_STATUS = "cpu limit"  # the attempt used its CPU-time limit and was stopped
STALL_SECONDS = 120.0  # wall seconds without any CPU progress that mark a child as stuck
_TICK = os.sysconf("SC_CLK_TCK")


def fillet_shape(part: bd.Shape, edge_ids: list[int], radius) -> bd.Shape:
    """The OCCT fillet of part.edges()[k] for k in edge_ids; radius: one value for all edges, or one
    per edge (mm).  RuntimeError when OCCT does not finish it."""
    mk = BRepFilletAPI_MakeFillet(part.wrapped)
    edges = part.edges()
    radii = list(radius) if np.ndim(radius) else [radius] * len(edge_ids)
    for k, r in zip(edge_ids, radii):
        mk.Add(float(r), TopoDS.Edge_s(edges[k].wrapped))
    mk.Build()
    if not mk.IsDone():
        raise RuntimeError("fillet not done")
    return bd.Compound(mk.Shape())


def _child(part: bd.Shape, edge_ids: list[int], radius, cpu_limit: int, path: str, conn) -> None:
    resource.setrlimit(resource.RLIMIT_CPU, (cpu_limit, cpu_limit + 1))
    try:
        res = fillet_shape(part, edge_ids, radius)
        bd.export_brep(res, path)
        conn.send(("ok", time.process_time()))
    except Exception as exc:  # reported to the parent as a failed attempt
        conn.send(("fail", time.process_time(), repr(exc)))
    finally:
        conn.close()


def _cpu_of(pid: int) -> float | None:
    """CPU seconds (user + system) process pid has used so far, None once it is gone (Linux /proc)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / _TICK


class Attempt:
    """A fillet running in a forked child under a CPU-time limit; finish() collects it."""

    def __init__(self, part: bd.Shape, edge_ids: list[int], radius, cpu_limit: float, adds_material: bool = False):
        ctx = mp.get_context("fork")
        self.adds_material = adds_material  # concave rounds grow the part, convex ones shrink it
        self.part, self.edge_ids, self.radius = part, list(edge_ids), radius
        # RLIMIT_CPU counts whole seconds; at least one, so a limit below a second still lets it start
        self.cpu_limit = max(1, math.ceil(cpu_limit))
        self.conn, child = ctx.Pipe(duplex=False)
        fd, self.path = tempfile.mkstemp(suffix=".brep")
        os.close(fd)
        self.proc = ctx.Process(target=_child, args=(part, self.edge_ids, radius, self.cpu_limit, self.path, child))
        self.proc.start()
        child.close()

    def _wait(self) -> tuple | None:
        """The child's message, or None when it ended without one (stopped at its limit) or stalled."""
        used, still = 0.0, time.monotonic()
        while not self.conn.poll(1.0):
            if not self.proc.is_alive():
                return None
            now = _cpu_of(self.proc.pid)
            if now is not None and now > used:
                used, still = now, time.monotonic()
            elif time.monotonic() - still > STALL_SECONDS:
                return None
        try:
            return self.conn.recv()
        except EOFError:  # the pipe closed with nothing in it: the kernel stopped the child
            return None

    def finish(self, max_loss: float = 0.05) -> tuple[bd.Shape | None, str, float]:
        """(result or None, status, CPU seconds charged).  status: "ok", CPU_LIMIT_STATUS, "occt
        failed", "result not one valid solid" or a volume change beyond max_loss (a share)."""
        msg = self._wait()
        self.proc.join(0.5)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()
        try:
            if msg is None:
                return None, CPU_LIMIT_STATUS, float(self.cpu_limit)
            if msg[0] != "ok":
                return None, "occt failed", msg[1]
            res = bd.import_brep(self.path)
        finally:
            os.unlink(self.path)
        return (*self._judge(res, max_loss), msg[1])

    def _judge(self, res: bd.Shape, max_loss: float) -> tuple[bd.Shape | None, str]:
        solids = res.solids()
        if len(solids) != 1 or not one_solid(solids[0]):
            return None, "result not one valid solid"
        before = volume(self.part)
        loss = (before - volume(solids[0])) / before
        if self.adds_material:
            loss = -loss
        if not (0.0 <= loss <= max_loss):
            return None, f"volume changed by {-loss:.3%}"
        return solids[0], "ok"


class CpuBudget:
    """The CPU seconds a stage's attempts may use.  A round of attempts run side by side is charged
    its largest CPU time (what it costs on a machine with a core each), so the budget means the
    same as the stage's run time on a quiet machine, whatever the load."""

    def __init__(self, seconds: float):
        self.seconds, self.spent = float(seconds), 0.0

    def left(self) -> float:
        return self.seconds - self.spent

    def charge(self, cpu_seconds: list[float]) -> None:
        self.spent += max(cpu_seconds, default=0.0)
