"""Pairwise common volume of parts: parts of an assembly may touch but must not overlap."""

from __future__ import annotations

from typing import Any

import numpy as np
from OCP.Bnd import Bnd_Box
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
from OCP.ShapeFix import ShapeFix_Wireframe
from OCP.TopLoc import TopLoc_Location
from OCP.TopTools import TopTools_ListOfShape
from OCP.gp import gp_Trsf, gp_Vec

from core.geometry.mass import volume
from core.geometry.tessellation import MeshingError, closed_manifold, merge_vertices, triangulate


def _volume(shape) -> float:
    return abs(volume(shape))


def _bbox(shape) -> np.ndarray:
    box = Bnd_Box()
    BRepBndLib.Add_s(shape, box, False)
    return np.array(box.Get())


def _common_volume(a, b, box_a: np.ndarray, box_b: np.ndarray) -> float | None:
    """Volume of a & b, computed with both moved next to the origin (booleans on parts far from
    the origin failed after a STEP round trip); a fuzzy retry if the exact boolean fails."""
    lo = np.minimum(box_a[:3], box_b[:3])
    hi = np.maximum(box_a[3:], box_b[3:])
    centre = 0.5 * (lo + hi)
    trsf = gp_Trsf()
    trsf.SetTranslation(gp_Vec(*(-centre)))
    loc = TopLoc_Location(trsf)
    a0, b0 = a.Moved(loc), b.Moved(loc)
    size = float(np.linalg.norm(hi - lo))
    for fuzzy in (0.0, 1e-7 * size, 1e-5 * size):
        args, tools = TopTools_ListOfShape(), TopTools_ListOfShape()
        args.Append(a0)
        tools.Append(b0)
        common = BRepAlgoAPI_Common()
        common.SetArguments(args)
        common.SetTools(tools)
        if fuzzy:
            common.SetFuzzyValue(fuzzy)
        common.Build()
        if common.IsDone():
            return _volume(common.Shape())
    return None


def overlap_volumes(solids, rel_tol: float = 1e-6, gap: float = 0.0) -> list[tuple[int, int, float]]:
    """Pairs of parts whose common volume is more than rel_tol times the smaller part's volume.

    solids: one solid per part (build123d Solid or OCP TopoDS_Shape).
    gap: mm, the clearance the parts are meant to keep (0: they may touch); the mesh screen is then
    made finer than half of it, so a concave face's chords, which bulge into the gap by at most the
    deflection, do not reach its mate and send the pair to the exact boolean.
    Returns [(i, j, volume_mm3)] with i < j, in pair order.  Pairs whose bounding boxes do not
    overlap are skipped without a boolean.  A failed boolean raises RuntimeError (never guessed).
    """
    shapes = [getattr(s, "wrapped", s) for s in solids]
    boxes = np.array([_bbox(s) for s in shapes]).reshape(-1, 6)
    vols = [_volume(s) for s in shapes]
    lo, hi = boxes[:, :3].min(axis=0), boxes[:, 3:].max(axis=0)
    centre, size = 0.5 * (lo + hi), float(np.linalg.norm(hi - lo))
    deflection = min(1e-3 * size, 0.5 * gap) if gap > 0 else 1e-3 * size
    meshes: dict[int, Any] = {}

    def mesh(k: int):
        if k not in meshes:
            meshes[k] = _manifold(shapes[k], centre, deflection)
        return meshes[k]

    out: list[tuple[int, int, float]] = []
    for i in range(len(shapes)):
        for j in range(i + 1, len(shapes)):
            # strictly overlapping boxes only: boxes that merely touch cannot hold common volume
            if np.any(boxes[i, :3] >= boxes[j, 3:]) or np.any(boxes[j, :3] >= boxes[i, 3:]):
                continue
            limit = rel_tol * min(vols[i], vols[j])
            mi, mj = mesh(i), mesh(j)
            if mi is not None and mj is not None and (mi ^ mj).volume() <= limit:
                # the meshes are inscribed in convex and planar faces: touching parts give ~0.  Only
                # concave curved faces (a hole's wall) can make meshes overlap where solids do not,
                # and those go on to the exact boolean below.
                continue
            vol = _common_volume(shapes[i], shapes[j], boxes[i], boxes[j])
            if vol is None:
                raise RuntimeError(f"could not intersect parts {i + 1} and {j + 1} to check for overlap")
            if vol > limit:
                out.append((i, j, vol))
    return out


def _manifold(shape, centre: np.ndarray, deflection: float):
    """The solid's triangulation as a manifold3d mesh (coordinates relative to centre), or None
    when it is not a closed oriented 2-manifold.

    BRepMesh keeps a face's mesh when it is fine enough, so a face meshed earlier (another deflection
    or angle) can keep edge nodes its re-meshed neighbour no longer has: an open mesh (the lock-mitre
    cabinet's nominal parts, whose 45 degree faces kept the nodes the cylinders beside them lost).  Then
    a copy of the topology without meshes is meshed afresh: the same surfaces, one mesh made at once.
    The shape's own meshes stay as the first attempt left them (later checks sample on them).
    Last, a copy without its edges shorter than a tenth of the deflection: a round's ends can leave
    1-3 um edges that make BRepMesh give a plane no triangles at all (docs/design.md 17.22); the mesh
    moves by less than that tenth, well inside the deflection the screen already allows for."""
    found = _closed_mesh(shape, centre, deflection)
    if found is None:
        found = _closed_mesh(BRepBuilderAPI_Copy(shape, False, False).Shape(), centre, deflection)
    if found is None:
        found = _closed_mesh(_without_small_edges(shape, 0.1 * deflection), centre, deflection)
    return found


def _without_small_edges(shape, length: float):
    """A copy of shape (no meshes) with its edges shorter than `length` (mm) merged into their neighbours."""
    fix = ShapeFix_Wireframe(BRepBuilderAPI_Copy(shape, False, False).Shape())
    fix.SetPrecision(length)
    fix.ModeDropSmallEdges = True
    fix.FixSmallEdges()
    return fix.Shape()


def _closed_mesh(shape, centre: np.ndarray, deflection: float):
    try:
        v, t, _ = triangulate(shape, deflection, angle=0.5, parallel=False, strict=True)
        if not len(v):
            return None
        # each face has its own copies of its edges' nodes, equal only to round-off on curved edges
        # (rounded teeth): merge positions equal to 1e-4 of the deflection, as the tessellation does
        v, t, _ = merge_vertices(v - centre, t, 1e-4 * deflection)
        m = closed_manifold(v, t)
    except MeshingError:
        return None
    return None if m.is_empty() else m
