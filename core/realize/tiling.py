"""Tiling checks on realized parts: volumes add up, parts do not overlap, each is one sound solid.

OCCT booleans can fail silently (docs/design.md section 8, "Booleans": empty Commons that still pass BRepCheck,
merged parts), so these run after every split.  Volumes in mm^3.
"""

from __future__ import annotations

import itertools

import build123d as bd
import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAlgoAPI import BRepAlgoAPI_BuilderAlgo
from OCP.TopTools import TopTools_ListOfShape
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.TopAbs import TopAbs_SHELL
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS

from core.geometry.self_intersection import self_intersecting_pairs
from core.geometry.tessellation import face_triangles
from core.geometry.topology import listed
from core.realize.booleans import common, volume


def solid_report(shape: bd.Shape, measured: dict | None = None, with_volume: bool = True) -> dict:
    """Solids, shells, BRepCheck validity, closedness and (with_volume) volume of one part.

    measured: {hash(solid): {"valid", "volume"}} of solids already checked (BRepCheck costs seconds
    on mesh-made parts, the precise volume a tenth of a second on a torus part), not redone."""
    solids = shape.solids()
    shells_closed = True
    n_shells = 0
    exp = TopExp_Explorer(shape.wrapped, TopAbs_SHELL)
    while exp.More():
        n_shells += 1
        shells_closed &= bool(BRep_Tool.IsClosed_s(TopoDS.Shell_s(exp.Current())))
        exp.Next()
    known = (measured or {}).get(hash(shape))
    if known is not None:
        valid, vol = known["valid"], known["volume"]
    else:
        valid = bool(BRepCheck_Analyzer(shape.wrapped).IsValid())
        vol = float(sum(volume(s) for s in solids)) if with_volume else None
    return {"solids": len(solids), "shells": n_shells, "closed": shells_closed, "valid": valid, "volume": vol}


def self_intersection_free(shape: bd.Shape) -> bool:
    """BRepAlgoAPI_Check with the small-edge and self-interference tests (BOPAlgo_ArgumentAnalyzer).

    Raw OCCT verdict: it also flags faces that merely touch along their shared edge (near-tangent
    plane/sphere cuts) and interferences the input shape already had; see self_interference."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Check

    return bool(BRepAlgoAPI_Check(shape.wrapped, True, True).IsValid())


def _sample_points(sub: bd.Shape) -> np.ndarray:
    """A few points (mm) on a face (inside its largest mesh triangles), an edge or a vertex."""
    if isinstance(sub, bd.Vertex):
        return np.array([tuple(sub)])
    if isinstance(sub, bd.Edge):
        return np.array([tuple(sub.position_at(t)) for t in (0.25, 0.5, 0.75)])
    centres, areas = face_triangles(sub)
    if not len(areas):
        return np.array([tuple(sub.center())])
    return centres[np.argsort(-areas)[:3]]


def _boundary(sub: bd.Shape) -> bd.Shape | None:
    """The boundary of a face (its edges) or an edge (its vertices); None for a vertex."""
    if isinstance(sub, bd.Face):
        return bd.Compound(sub.edges())
    if isinstance(sub, bd.Edge):
        return bd.Compound(sub.vertices())
    return None


def _touch_only(a: bd.Shape, b: bd.Shape, tol: float) -> tuple[bool, float]:
    """Do a and b meet only on their own boundaries (within tol, mm)?  And how far from them (mm).

    Adjacent faces of a valid solid meet on their shared edge; BOPAlgo reports some such pairs as
    self-interfering (pumpkin: a cut plane nearly tangent to a sphere lobe gives a point-like
    section edge 1e-4 mm from the shared edge).  A real self-intersection has section points
    inside at least one of the two sub-shapes."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Section

    sec = BRepAlgoAPI_Section(a.wrapped, b.wrapped)
    sec.Build()
    if not sec.IsDone():
        return False, float("inf")
    res = bd.Compound(sec.Shape())
    pts = [np.array(tuple(v)) for v in res.vertices()]
    for e in res.edges():
        if e.length > tol:
            pts.extend(np.array(tuple(e.position_at(t))) for t in np.linspace(0.0, 1.0, 9))
    worst = 0.0
    for sub in (a, b):
        bnd = _boundary(sub)
        for p in pts:
            d = bnd.distance_to(bd.Vector(*p)) if bnd is not None else float(np.linalg.norm(p - tuple(sub)))
            worst = max(worst, d)
            if worst > tol:
                return False, worst
    return True, worst


def mesh_self_crossings(mesh, cut_faces: list[bool] | None = None) -> dict:
    """Crossing triangle pairs of a part's tessellation (a core.geometry.tessellation.PartMesh), the cheap
    screen before BOPAlgo's self-interference test (which costs about a second per torus part).

    A valid part's tessellation has no crossing triangles unless two of its faces come closer than
    the mesh deflection (near-tangent faces); a crossing is then only a suspect for the exact test.
    cut_faces: per face of the part, whether it lies on a cut plane (parts straight out of the
    booleans): then only pairs with a cut-face triangle are tested, since the booleans add no other
    faces and crossings among the input's own triangles are the input's (a mesh accepted with
    allow_self_intersection).  None (parts changed by fillets or milling): every pair.
    """
    among = None if cut_faces is None else np.asarray(cut_faces, dtype=bool)[mesh.face_ids]
    pairs = self_intersecting_pairs(mesh.vertices, mesh.triangles, among=among)
    return {"crossing_pairs": int(len(pairs)), "tested": "all pairs" if among is None else "pairs with a cut face"}


def self_interference(
    shape: bd.Shape, surface: bd.Shape | None = None, tol: float = 1e-6, cut_planes: list | None = None
) -> dict:
    """Real self-intersections of a part (BRepAlgoAPI_Check), without OCCT's false positives.

    Every sub-shape pair that BOPAlgo reports as self-interfering is classified:
      * "inherited": every sub-shape lies on `surface` (the input shape's boundary, within tol mm):
        booleans only split the input's faces, so their crossing is the input's own (a mesh accepted
        with crossing triangles, e.g. cow with allow_self_intersection);
      * "touching": the two sub-shapes meet only on their boundaries (within tol): adjacent faces;
      * "real": anything else, and any other failed status (small edges, bad geometry).
    Returns {"ok", "real", "inherited", "touching", "statuses", "worst_distance"}; ok iff no real one.
    tol: mm, relative to the model size (the caller passes ~1e-5 of the bbox diagonal).
    cut_planes: the primitives' planes (n, d), for parts straight out of the booleans: then a face
        is the input's iff it is not on a cut plane, an edge or vertex iff one of its faces is
        (topology only; sampling distances to a 5k-triangle surface cost 19 s on a cow part).
        None (parts changed by fillets or milling): distances to `surface` decide.
    """
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Check
    from OCP.BOPAlgo import BOPAlgo_CheckStatus

    check = BRepAlgoAPI_Check(shape.wrapped, True, True)
    out = {"ok": True, "real": 0, "inherited": 0, "touching": 0, "statuses": [], "worst_distance": 0.0}
    if check.IsValid():
        return out
    shell = bd.Compound(surface.faces()) if surface is not None else None
    on_surface: dict[int, bool] = {}
    ancestors = None
    if cut_planes is not None:
        from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
        from OCP.TopExp import TopExp
        from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape

        from core.realize.fabrication import plane_key_faces

        ancestors = {}
        for kind in (TopAbs_EDGE, TopAbs_VERTEX):
            m = TopTools_IndexedDataMapOfShapeListOfShape()
            TopExp.MapShapesAndAncestors_s(shape.wrapped, kind, TopAbs_FACE, m)
            ancestors[kind] = m

    def face_on_input(face: bd.Face) -> bool:
        if cut_planes is not None:
            return not plane_key_faces(face, cut_planes, tol)[0]
        return shell is not None and all(shell.distance_to(bd.Vector(*p)) <= tol for p in _sample_points(face))

    def on_input(sub: bd.Shape) -> bool:
        key = hash(sub)
        if key not in on_surface:
            if isinstance(sub, bd.Face) or ancestors is None:
                if isinstance(sub, bd.Face):
                    on_surface[key] = face_on_input(sub)
                else:
                    on_surface[key] = shell is not None and all(
                        shell.distance_to(bd.Vector(*p)) <= tol for p in _sample_points(sub)
                    )
            else:
                m = ancestors[TopAbs_EDGE if isinstance(sub, bd.Edge) else TopAbs_VERTEX]
                faces = listed(m.FindFromKey(sub.wrapped)) if m.Contains(sub.wrapped) else []
                on_surface[key] = any(face_on_input(bd.Face(f)) for f in faces)
        return on_surface[key]

    for r in check.Result():
        status = r.GetCheckStatus()
        subs = [bd.Shape.cast(x) for x in r.GetFaultyShapes1()] + [bd.Shape.cast(x) for x in r.GetFaultyShapes2()]
        if status != BOPAlgo_CheckStatus.BOPAlgo_SelfIntersect or len(subs) != 2:
            out["real"] += 1
            out["statuses"].append(str(status).split(".")[-1])
            continue
        if all(on_input(s) for s in subs):
            out["inherited"] += 1
            continue
        touch, dist = _touch_only(subs[0], subs[1], tol)
        out["worst_distance"] = max(out["worst_distance"], dist)
        if touch:
            out["touching"] += 1
        else:
            out["real"] += 1
            out["statuses"].append("SelfIntersect")
    out["ok"] = out["real"] == 0
    out["statuses"] = sorted(set(out["statuses"]))
    return out


def one_solid(shape: bd.Shape) -> bool:
    """One valid closed solid (its volume is not needed, and costs a second on rounded parts)."""
    r = solid_report(shape, with_volume=False)
    return r["solids"] == 1 and r["valid"] and r["closed"]


def _bbox_overlap(a: bd.Shape, b: bd.Shape, pad: float) -> bool:
    ba, bb = a.bounding_box(), b.bounding_box()
    return all(
        tuple(ba.min)[k] - pad <= tuple(bb.max)[k] and tuple(bb.min)[k] - pad <= tuple(ba.max)[k] for k in range(3)
    )


def pairwise_overlaps(parts: list[bd.Shape], pad: float = 0.0) -> dict[tuple[int, int], float]:
    """Common volume (mm^3) of every pair whose bounding boxes meet (others are 0 by the boxes)."""
    out = {}
    for a, b in itertools.combinations(range(len(parts)), 2):
        if not _bbox_overlap(parts[a], parts[b], pad):
            continue
        out[(a, b)] = float(sum(s.volume for s in common(parts[a], parts[b])[0].solids()))
    return out


def overlap_total(parts: list[bd.Shape]) -> float:
    """Total volume (mm^3) covered by two or more parts, from ONE general-fuse of all parts.

    The general fuse splits the parts at each other's boundaries and keeps shared pieces once, so
    sum(part volumes) - volume(general fuse) is the doubly covered volume; it bounds every
    pairwise common volume from above.
    """
    op = BRepAlgoAPI_BuilderAlgo()
    args = TopTools_ListOfShape()
    for p in parts:
        args.Append(p.wrapped)
    op.SetArguments(args)
    op.SetRunParallel(False)
    op.Build()
    if not op.IsDone():
        raise RuntimeError("general fuse of the parts failed")
    fused = sum(s.volume for s in bd.Compound(op.Shape()).solids())
    return float(sum(p.volume for p in parts) - fused)


def mesh_overlaps(parts: list[bd.Shape], meshes=None) -> dict[tuple[int, int], float]:
    """Pairwise common volumes (mm^3) of double-precision meshes of the parts (manifold3d).

    Parts meet only on planar faces, which tessellate exactly, and curved faces tessellate to
    chords inside the true surface, so touching parts give 0 up to round-off while a real
    overlap shows its volume (to the mesh deflection, 1e-3 of the diagonal).  Milliseconds per
    pair, where OCCT's general fuse of torus parts took 15 s.
    """
    from core.geometry.tessellation import to_manifold

    if meshes is None:
        diag = max(p.bounding_box(optimal=False).diagonal for p in parts)
        meshes = [to_manifold(p, 1e-3 * diag) for p in parts]
    out = {}
    for a, b in itertools.combinations(range(len(parts)), 2):
        va, vb = meshes[a].vertices, meshes[b].vertices
        if np.any(va.min(axis=0) > vb.max(axis=0)) or np.any(vb.min(axis=0) > va.max(axis=0)):
            out[(a, b)] = 0.0  # boxes apart
            continue
        out[(a, b)] = float((meshes[a].manifold ^ meshes[b].manifold).volume())
    return out


def tiling_check(
    parts: list[bd.Shape],
    shape_volume: float,
    *,
    expect_full: bool = True,
    rel_tol: float = 1e-6,
    exact_overlap: bool = False,
    meshes=None,
    measured: dict | None = None,
) -> dict:
    """The numbers and verdicts of the tiling conditions (docs/design.md section 4.4, "Realization").

    expect_full: parts should fill the shape (no clearance); with a clearance only "not more" holds.
    exact_overlap: measure overlaps with one OCCT general fuse (exact, slow on tori) instead of
    pairwise mesh booleans.  meshes: the parts' PartMesh from core.geometry.tessellation.to_manifold,
    to share one tessellation with the finite-motion check.
    """
    reports = [solid_report(p, measured) for p in parts]
    total = sum(r["volume"] for r in reports)
    rel = (total - shape_volume) / shape_volume
    limit = rel_tol * shape_volume
    if exact_overlap:
        total_overlap = overlap_total(parts)
        # name the offending pairs only when something overlaps (pairwise commons cost one boolean each)
        pair = pairwise_overlaps(parts) if abs(total_overlap) > limit else {}
        worst = max(list(pair.values()) + [total_overlap], default=0.0)
        method = {"overlap_method": "OCCT general fuse", "overlap_total": float(total_overlap)}
    else:
        pair = mesh_overlaps(parts, meshes)
        worst = max(pair.values(), default=0.0)
        method = {"overlap_method": "pairwise mesh booleans (manifold3d)", "pairs_checked": len(pair)}
    ok_solids = all(r["solids"] == 1 and r["valid"] and r["closed"] for r in reports)
    ok_volume = abs(rel) <= rel_tol if expect_full else rel <= rel_tol
    ok_overlap = worst <= limit
    return {
        "ok": bool(ok_solids and ok_volume and ok_overlap),
        "volume_rel_error": float(rel),
        "volume_sum": float(total),
        "shape_volume": float(shape_volume),
        **method,
        "max_pair_overlap": float(worst),
        "overlapping_pairs": {f"{a + 1}-{b + 1}": v for (a, b), v in pair.items() if v > limit},
        "parts": reports,
        "one_valid_solid_each": bool(ok_solids),
        "volume_ok": bool(ok_volume),
        "overlap_ok": bool(ok_overlap),
    }
