"""Thin OCCT boolean wrappers that report failure instead of returning a silently wrong shape.

Each returns a build123d Compound of the result's solids (possibly empty) and a warning flag.
A builder that is not done raises BooleanFailure.  OCCT warnings (BOPAlgo_AlertSolidBuilderUnusedFaces,
the silent failure of docs/design.md section 8, "Booleans") are not reachable through OCP 7.9's bindings, so callers
must check volumes and solid counts after every boolean.
"""

from __future__ import annotations

import build123d as bd
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common, BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
from OCP.TopTools import TopTools_ListOfShape

from core.geometry.mass import mass_properties


class BooleanFailure(RuntimeError):
    """OCCT reported an error in a boolean operation."""


def _list(shapes) -> TopTools_ListOfShape:
    out = TopTools_ListOfShape()
    for s in shapes:
        out.Append(s.wrapped)
    return out


def _run(op, args, tools, name: str) -> tuple[bd.Compound, bool]:
    op.SetArguments(_list(args))
    op.SetTools(_list(tools))
    op.SetRunParallel(False)
    op.Build()
    if not op.IsDone():
        raise BooleanFailure(f"OCCT {name} failed")
    res = bd.Compound(op.Shape())
    # OCP 7.9 does not expose HasWarnings on these classes: callers check volumes and solid counts
    return bd.Compound(res.solids()), False


def common(a: bd.Shape, b: bd.Shape, fuzzy: float = 0.0) -> tuple[bd.Compound, bool]:
    """a & b; fuzzy (mm, > 0) lets OCCT treat sub-shapes that close as touching (and widens its
    bounding boxes: the box of the vase's spline-revolved face is 0.02 mm too small, so the plain
    Common missed two of its parts)."""
    op = BRepAlgoAPI_Common()
    if fuzzy > 0:
        op.SetFuzzyValue(fuzzy)
    return _run(op, [a], [b], "common")


def volume(shape: bd.Shape) -> float:
    """Volume (mm^3) integrated to a relative precision of 1e-9: the default GProp integration is
    off by 2e-5 on spline-revolved faces (vase), more than the 1e-6 tiling tolerance.  Shapes with
    planar faces only (mesh-made parts) integrate exactly by default, and the adaptive
    integration would cost seconds on their thousands of faces, so they keep the default."""
    from core.geometry.topology import planes_only

    return mass_properties(shape, 0.0 if planes_only(shape) else 1e-9)[0]


def cut(a: bd.Shape, tools: list[bd.Shape]) -> tuple[bd.Compound, bool]:
    return _run(BRepAlgoAPI_Cut(), [a], tools, "cut")


def fuse(a: bd.Shape, others: list[bd.Shape]) -> tuple[bd.Compound, bool]:
    """Fuse, then merge coplanar faces so internal seams vanish (ShapeUpgrade_UnifySameDomain)."""
    res, warn = _run(BRepAlgoAPI_Fuse(), [a], others, "fuse")
    return bd.Compound(unify(res).solids()), warn


def unify(shape: bd.Shape) -> bd.Shape:
    from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain

    u = ShapeUpgrade_UnifySameDomain(shape.wrapped, True, True, True)
    u.Build()
    return bd.Compound(u.Shape())


def single(c: bd.Compound) -> bd.Shape:
    """The one solid of c, or c itself (a caller's check counts the solids)."""
    s = c.solids()
    return s[0] if len(s) == 1 else c


def split_by_regions(shape: bd.Shape, regions: list[bd.Shape]) -> list[bd.Compound]:
    """shape & regions[i] for every i from ONE general fuse of [shape, *regions].

    The general fuse splits every argument at every other's boundary; a piece that is an image
    of both the shape and region i is a piece of shape & region i.  One pass intersects the
    shape's faces once instead of once per region (bunny, 3k faces, K = 3: 2.6 s vs 4.3 s).
    """
    from OCP.BRepAlgoAPI import BRepAlgoAPI_BuilderAlgo
    from OCP.TopTools import TopTools_MapOfShape

    op = BRepAlgoAPI_BuilderAlgo()
    op.SetArguments(_list([shape] + list(regions)))
    op.SetRunParallel(False)
    op.Build()
    if not op.IsDone():
        raise BooleanFailure("OCCT general fuse failed")

    def images(s: bd.Shape) -> list:
        out = list(op.Modified(s.wrapped))
        return out if out else [s.wrapped]

    of_shape = TopTools_MapOfShape()
    for x in images(shape):
        of_shape.Add(x)
    return [bd.Compound([bd.Solid(x) for x in images(g) if of_shape.Contains(x)]) for g in regions]


def split_by_faces(shape: bd.Shape, regions: list[bd.Shape]) -> list[bd.Solid]:
    """The pieces of `shape` cut along the regions' boundaries, each boundary face used once.

    The regions tile space and only touch, so one gluing general fuse (BOPAlgo_GlueShift: no
    face/face intersections, just shared faces) gives every boundary face once; BRepAlgoAPI_Splitter
    then cuts the shape by those faces.  Against split_by_regions this halves the curved-face /
    plane intersections, which dominate (double torus 2.0 -> 1.0 s, bunny 0.7 -> 0.4 s), since
    there each face shared by two regions was intersected with the shape twice.  Every piece lies
    in exactly one region; the caller sorts them (a piece of region i is a piece of shape & G_i).
    """
    from OCP.BOPAlgo import BOPAlgo_GlueEnum
    from OCP.BRepAlgoAPI import BRepAlgoAPI_BuilderAlgo, BRepAlgoAPI_Splitter
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedMapOfShape

    glue = BRepAlgoAPI_BuilderAlgo()
    glue.SetArguments(_list(regions))
    glue.SetGlue(BOPAlgo_GlueEnum.BOPAlgo_GlueShift)
    glue.SetRunParallel(False)
    glue.Build()
    if not glue.IsDone():
        raise BooleanFailure("OCCT gluing of the regions failed")
    faces = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(glue.Shape(), TopAbs_FACE, faces)
    box = Bnd_Box()
    BRepBndLib.Add_s(shape.wrapped, box)
    tools = TopTools_ListOfShape()
    for k in range(1, faces.Extent() + 1):
        fb = Bnd_Box()
        BRepBndLib.Add_s(faces.FindKey(k), fb)
        if not fb.IsOut(box):  # the outer box's faces stay far from the shape
            tools.Append(faces.FindKey(k))
    op = BRepAlgoAPI_Splitter()
    op.SetArguments(_list([shape]))
    op.SetTools(tools)
    op.SetRunParallel(False)
    op.Build()
    if not op.IsDone():
        raise BooleanFailure("OCCT splitter failed")
    return bd.Compound(op.Shape()).solids()
