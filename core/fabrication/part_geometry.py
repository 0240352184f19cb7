"""What the cnc3 rules need to know about one part: its faces, which of them the cut made, and per
tool axis how each face could be machined and whether the tool reaches it (lengths in mm).

A setup is a unit tool-axis direction d in the model frame; the tool comes from +d.  The face
classes (see docs/design.md, "cnc3: the cuttability rules"):
* floor: planar, outward normal = d;
* wall:  every normal perpendicular to d (a plane, or any surface whose sampled normals all are);
* round: a cylinder whose axis is parallel to d, of radius >= R where concave.
Concave curvature tighter than R (a round of radius < R, a curved wall bending the same way) is
no class at all: a flat end mill of radius R cannot make it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import build123d as bd
import numpy as np
import shapely
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
from OCP.GeomLib import GeomLib_IsPlanarSurface
from OCP.GeomAbs import GeomAbs_Cylinder, GeomAbs_Plane
from OCP.TopoDS import TopoDS_Face, TopoDS_Shape

from core.errors import InputError
from core.fabrication import probes
from core.fabrication.input_faces import FaceCover, InputSurface
from core.geometry.topology import raw_faces

ANGLE_TOL = 1e-4  # rad: a floor's normal, a wall's normals, a round's axis are this close to d (or to 90 deg)
SIN_TOL = math.sin(ANGLE_TOL)
COS_TOL = math.cos(ANGLE_TOL)
LENGTH_TOL_REL = 1e-6  # of the input's bbox diagonal: on the input's surface, and the slack of every length rule


def as_shape(shape, what: str) -> bd.Shape:
    """A build123d shape for a build123d or OCP shape (indices then agree with faces())."""
    if isinstance(shape, TopoDS_Shape) and not shape.IsNull():
        shape = bd.Shape.cast(shape)
    if not isinstance(shape, bd.Shape) or shape.wrapped is None or shape.wrapped.IsNull():
        raise InputError(f"the {what} must be a non-empty build123d or OCP shape, got {type(shape).__name__}")
    return shape


@dataclass
class FaceGeometry:
    """One face of a part.

    surface:  "plane", "cylinder" or "other";
    normal:   outward unit normal (planes); origin: a point of the plane or of the cylinder's axis;
    axis, radius, concave: cylinders (concave: the outward normal points to the axis, i.e. the
              material is outside the cylinder, as in a hole or an inside round);
    concave_radius: smallest radius (mm) of curvature bending towards the outward normal over the
              samples, inf where none (cylinders: radius if concave);
    cut_area: mm^2 of the face off the input's own surface (core.fabrication.input_faces); 0: an input face;
    reach:    the samples whose rays decide reachability: those on the cut part of a planar face that lies
              partly on the input's surface (the stock part is not machined), else all samples.
    """

    face: TopoDS_Face
    area: float
    surface: str
    samples: probes.FaceSamples
    cut_area: float
    reach: probes.FaceSamples
    normal: np.ndarray | None = None
    origin: np.ndarray | None = None
    axis: np.ndarray | None = None
    radius: float = math.inf
    concave: bool = False
    concave_radius: float = math.inf

    @property
    def is_cut(self) -> bool:
        """Some of the face is off the input's surface: it is machined."""
        return self.cut_area > 0

    @property
    def is_partly_cut(self) -> bool:
        """Some of the face is on the input's surface and some off it (the rules judge the cut part)."""
        return 0 < self.cut_area < self.area


@dataclass
class FaceClass:
    """How one face could be cut in one setup: kind "floor", "wall", "round" or None, and why not."""

    kind: str | None
    note: str = ""


def _vec(p) -> np.ndarray:
    return np.array([p.X(), p.Y(), p.Z()])


@dataclass
class PartGeometry:
    """The faces of one part with the probes the rules use; classes and reachability are cached
    per setup (by the setup's key, its rounded direction)."""

    part: bd.Shape
    tool_radius: float
    length: float  # the input's bbox diagonal (mm): the scale of every tolerance
    tol: float  # mm: on-surface distance and slack of the length rules
    faces: list[FaceGeometry]
    caster: probes.RayCaster  # over the part's faces, hits by face index
    _reach: dict = field(default_factory=dict)
    _classifier: probes.SolidClassifier | None = None

    def is_inside(self, point: np.ndarray, tol: float) -> bool:
        """Is the point strictly inside the part (not within tol mm of its boundary)?  One classifier for all
        the part's points (probes.SolidClassifier)."""
        if self._classifier is None:
            self._classifier = probes.SolidClassifier(self.part.wrapped)
        return self._classifier.inside(point, tol)

    @property
    def ray_offset(self) -> float:
        """mm: rays start this far off the face (10 tol, far above the intersector's tolerance)."""
        return 10.0 * self.tol

    def face_class(self, i: int, d: np.ndarray) -> FaceClass:
        """The class of face i in the setup with tool axis d (unit)."""
        g = self.faces[i]
        R = self.tool_radius
        if not len(g.samples.points):
            return FaceClass(None, "the face could not be sampled (no points inside it)")
        if g.surface == "plane":
            c = float(g.normal @ d)
            if c >= COS_TOL:
                return FaceClass("floor")
            if abs(c) <= SIN_TOL:
                return FaceClass("wall")
            return FaceClass(
                None,
                f"plane at {math.degrees(math.acos(max(-1.0, min(1.0, c)))):.2f} deg "
                "to the tool axis (neither floor nor wall)",
            )
        if g.surface == "cylinder" and abs(float(g.axis @ d)) >= COS_TOL:
            if g.concave and g.radius < R - self.tol:
                return FaceClass(None, f"concave round of radius {g.radius:.4g} mm < tool radius {R:.4g} mm")
            return FaceClass("round")
        n = g.samples.normals
        if len(n) and np.all(np.abs(n @ d) <= SIN_TOL):
            if g.concave_radius < R - self.tol:
                return FaceClass(
                    None, f"curved wall with a concave radius of {g.concave_radius:.4g} mm < tool radius {R:.4g} mm"
                )
            return FaceClass("wall")
        return FaceClass(None, f"{g.surface} surface whose normals are not all perpendicular to the tool axis")

    def blocked_at(self, i: int, d: np.ndarray) -> np.ndarray | None:
        """The first sample of face i from which the ray along +d, started ray_offset off the face,
        touches the part again (None: the tool reaches the whole face from +d)."""
        key = (i, tuple(np.round(d, 12)))
        if key not in self._reach:
            s = self.faces[i].reach
            origins = s.points + self.ray_offset * s.normals
            self._reach[key] = next(
                (p for p, hit in zip(s.points, self.caster.hits(origins, d)) if hit is not None), None
            )
        return self._reach[key]

    def cuttable(self, i: int, d: np.ndarray) -> bool:
        """Face i is a floor, wall or round of setup d and the tool reaches all of it."""
        return self.face_class(i, d).kind is not None and self.blocked_at(i, d) is None


def _cylinder(g: FaceGeometry, surf: BRepAdaptor_Surface) -> None:
    ax = surf.Cylinder().Axis()
    g.axis, g.origin, g.radius = _vec(ax.Direction()), _vec(ax.Location()), surf.Cylinder().Radius()
    if len(g.samples.points):
        p, n = g.samples.points[0], g.samples.normals[0]
        r = (p - g.origin) - ((p - g.origin) @ g.axis) * g.axis
        g.concave = bool(n @ r < 0)
    g.concave_radius = g.radius if g.concave else math.inf


def _curvature(g: FaceGeometry) -> None:
    k = max((probes.concave_curvature(g.face, float(u), float(v)) for u, v in g.samples.uv), default=0.0)
    g.concave_radius = 1.0 / k if k > 1e-12 else math.inf


def _cut_samples(s: probes.FaceSamples, cover: FaceCover) -> probes.FaceSamples:
    """The samples on the cut part of a planar face partly on the input's surface, with a point inside each
    piece of that part (shapely's point_on_surface: a piece between the samples still gets a ray); all
    samples of any other face."""
    region = cover.cut_region
    if region is None or cover.frame is None:
        return s
    o, x, y = cover.frame
    rel = s.points - o
    keep = shapely.contains_xy(region, rel @ x, rel @ y)
    pieces = [p for p in getattr(region, "geoms", [region]) if p.area > 0]
    extra = np.array([p.point_on_surface().coords[0] for p in pieces], dtype=float).reshape(-1, 2)
    normal = s.normals[0] if len(s.normals) else np.cross(x, y)
    return probes.FaceSamples(
        np.vstack([s.points[keep], cover.to_3d(extra)]),
        np.vstack([s.normals[keep], np.repeat(normal[None], len(extra), axis=0)]),
        np.vstack([s.uv[keep], extra]),
        np.concatenate([s.interior[keep], np.ones(len(extra), dtype=bool)]),
    )


def part_geometry(part, input_shape, tool_radius: float, tol: float | None = None) -> PartGeometry:
    """Sample every face of `part`, measure how much of each lies off the input's surface
    (core.fabrication.input_faces: a cut face has some), and set up the ray caster.  tol defaults to 1e-6 of the input's
    bbox diagonal."""
    # a copy without the caller's triangulation: the samples come from this check's own mesh, whatever meshes
    # ran before (docs/design.md section 6), and the caller's part keeps its own
    part = bd.Shape.cast(BRepBuilderAPI_Copy(as_shape(part, "part").wrapped, False, False).Shape())
    inp = as_shape(input_shape, "input shape")
    length = probes.bbox_diagonal(inp.wrapped)
    if not math.isfinite(length) or length <= 0:
        raise InputError("the input shape has no extent; give the solid the parts were cut from")
    tol = LENGTH_TOL_REL * length if tol is None else float(tol)
    # sample spacing: the tool radius (the scale of the features the rules are about), within
    # 1/200 .. 1/20 of the model
    spacing = min(max(tool_radius, length / 200.0), length / 20.0)
    probes.mesh_shape(part.wrapped, 0.2 * spacing)
    on_input = InputSurface(raw_faces(inp), tol, COS_TOL)
    faces = []
    raw = raw_faces(part)
    for f in raw:
        s = probes.face_samples(f, spacing)
        area = probes.face_area(f)
        cover = on_input.cover(f, area)
        surf = BRepAdaptor_Surface(f)
        kind = {GeomAbs_Plane: "plane", GeomAbs_Cylinder: "cylinder"}.get(surf.GetType(), "other")
        g = FaceGeometry(f, area, kind, s, cover.cut_area, _cut_samples(s, cover))
        # a plane stored as a spline (STEP from other systems) is a plane
        flat = GeomLib_IsPlanarSurface(BRep_Tool.Surface_s(f), tol) if kind == "other" else None
        if kind == "plane" or (flat is not None and flat.IsPlanar() and len(s.points)):
            g.surface = "plane"
            g.origin = s.points[0] if len(s.points) else _vec(surf.Plane().Location())
            g.normal = s.normals[0] if len(s.normals) else None
            if g.normal is None:
                g.surface = "other"
        elif kind == "cylinder":
            _cylinder(g, surf)
        else:
            _curvature(g)
        faces.append(g)
    caster = probes.RayCaster(raw, 4.0 * length, 0.01 * tol)
    return PartGeometry(part, float(tool_radius), length, tol, faces, caster)
