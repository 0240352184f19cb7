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
from OCP.BinTools import BinTools, BinTools_FormatVersion
from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
from OCP.TopoDS import TopoDS, TopoDS_Shape

from core.geometry.mass import mass_properties, remember, volume
from core.geometry.tessellation import ROUNDED_ANGLE, MeshingError, PartMesh, closed_manifold, merged_tessellation
from core.realize.tiling import mesh_self_crossings, one_solid
from core.side_process import in_child, message_ready, start_forked

CPU_LIMIT_STATUS = "cpu limit"  # the attempt used its CPU-time limit and was stopped
INVALID_STATUS = "result not one valid solid"  # OCCT built a result that BRepCheck rejects (or not one solid)
STALL_SECONDS = 120.0  # wall seconds without any CPU progress that mark a child as stuck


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


def judged(part: bd.Shape, res: bd.Shape, max_loss: float, adds_material: bool) -> tuple[bd.Solid | None, str]:
    """The fillet result res of part as one valid solid, or None and why not: "result not one valid
    solid" (INVALID_STATUS) or a volume change beyond max_loss (a share; adds_material: concave rounds grow the part)."""
    solids = res.solids()
    if len(solids) != 1 or not one_solid(solids[0]):
        return None, INVALID_STATUS
    before = volume(part)
    loss = (before - volume(solids[0])) / before
    if adds_material:
        loss = -loss
    if not (0.0 <= loss <= max_loss):
        return None, f"volume changed by {-loss:.3%}"
    return solids[0], "ok"


def _meshed(solid: bd.Solid, deflection: float, path: str) -> dict:
    """In the child: the accepted solid written as a binary B-rep with the triangulation made here, its
    volume and centre of mass, its mesh at `deflection` (mm) as arrays and that mesh's self-crossing
    screen.  No manifold3d here (the parent tells whether the mesh is watertight): its TBB pool,
    inherited from the parent without its threads, can wait forever in a forked child (docs/design.md
    17.13)."""
    vol, centre = mass_properties(solid)
    verts, tris, owner = merged_tessellation(solid, deflection, parallel=False, interior_angle=ROUNDED_ANGLE)
    BinTools.Write_s(solid.wrapped, path, True, False, BinTools_FormatVersion.BinTools_FormatVersion_CURRENT)
    return {
        "volume": vol,
        "centre": centre,
        "mesh": (verts, tris, owner),
        "screen": mesh_self_crossings(PartMesh(verts, tris, owner), None),
    }


def _child(att: "Attempt", conn) -> None:
    in_child()
    resource.setrlimit(resource.RLIMIT_CPU, (att.cpu_limit, att.cpu_limit + 1))
    try:
        res = fillet_shape(att.part, att.edge_ids, att.radius)
        spent = time.process_time()  # the fillet's own CPU, what the stage's budget is charged
        solid, status = judged(att.part, res, att.max_loss, att.adds_material)
        if solid is None:
            conn.send(("bad", spent, status))
        elif att.mesh_deflection is None:
            bd.export_brep(res, att.path)
            conn.send(("ok", spent, None))
        else:
            conn.send(("ok", spent, _meshed(solid, att.mesh_deflection, att.path)))
    except Exception as exc:  # reported to the parent as a failed attempt
        conn.send(("fail", time.process_time(), repr(exc)))
    finally:
        conn.close()


class Attempt:
    """A fillet running in a forked child under a CPU-time limit; finish() collects it.

    The child also judges the result (`judged`: one valid solid, volume change within max_loss), so
    the checks of parts filleted side by side run side by side.  mesh_deflection (mm): the child
    also meshes an accepted result and screens that mesh for crossing triangles, and hands the solid
    over as a binary B-rep (raw doubles; a few come back one unit in the last place off) that
    carries this triangulation: `mesh`, `screen` and the remembered volume are the result's own,
    and meshing the parent's solid at that deflection returns the same mesh.  Without it the solid
    comes back as a text B-rep (rounded in the last digits), as milling's rounds always have."""

    def __init__(
        self,
        part: bd.Shape,
        edge_ids: list[int],
        radius,
        cpu_limit: float,
        adds_material: bool = False,
        max_loss: float = 0.05,
        mesh_deflection: float | None = None,
    ):
        ctx = mp.get_context("fork")
        self.adds_material = adds_material  # concave rounds grow the part, convex ones shrink it
        self.part, self.edge_ids, self.radius, self.max_loss = part, list(edge_ids), radius, max_loss
        self.mesh_deflection = mesh_deflection
        self.mesh: PartMesh | None = None
        self.screen: dict | None = None
        # RLIMIT_CPU counts whole seconds; at least one, so a limit below a second still lets it start
        self.cpu_limit = max(1, math.ceil(cpu_limit))
        volume(part)  # judged() needs it: measured once here, every child (and later round) inherits it
        self.conn, child = ctx.Pipe(duplex=False)
        fd, self.path = tempfile.mkstemp(suffix=".brep")
        os.close(fd)
        self.proc = ctx.Process(target=_child, args=(self, child))
        start_forked(self.proc)
        child.close()

    def _wait(self) -> tuple | None:
        """The child's message, or None when it ended without one (stopped at its limit) or stalled."""
        if not message_ready(self.proc, self.conn, 1.0, STALL_SECONDS):
            return None
        try:
            return self.conn.recv()
        except EOFError:  # the pipe closed with nothing in it: the kernel stopped the child
            return None

    def finish(self) -> tuple[bd.Shape | None, str, float]:
        """(result or None, status, CPU seconds charged).  status: "ok", CPU_LIMIT_STATUS, "occt
        failed", or judged's reason."""
        msg = self._wait()
        self.proc.join(0.5)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()
        try:
            if msg is None:
                return None, CPU_LIMIT_STATUS, float(self.cpu_limit)
            if msg[0] == "fail":
                return None, "occt failed", msg[1]
            if msg[0] == "bad":
                return None, msg[2], msg[1]
            return self._received(msg[2]), "ok", msg[1]
        finally:
            os.unlink(self.path)

    def _received(self, extras: dict | None) -> bd.Solid:
        """The accepted solid from the child's file; with extras (the exact hand-over) its volume and
        centre remembered, its mesh and screen kept."""
        if extras is None:
            return bd.import_brep(self.path).solids()[0]
        topo = TopoDS_Shape()
        BinTools.Read_s(topo, self.path)
        solid = bd.Solid(topo)
        remember(solid, extras["volume"], extras["centre"])
        verts, tris, owner = extras["mesh"]
        try:
            self.mesh = PartMesh(verts, tris, owner, closed_manifold(verts, tris))
            self.screen = extras["screen"]
        except MeshingError:  # not watertight: no mesh or screen handed over, the checks decide without them
            self.mesh = self.screen = None
        return solid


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
