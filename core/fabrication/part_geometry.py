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
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.GeomLib import GeomLib_IsPlanarSurface
from OCP.GeomAbs import GeomAbs_Cylinder, GeomAbs_Plane
from OCP.TopoDS import TopoDS_Face, TopoDS_Shape

from core.errors import InputError
from core.fabrication import probes
from core.geometry.topology import raw_faces

ANGLE_TOL = 1e-4  # rad: a floor's normal, a wall's normals, a round's axis are this close to d (or to 90 deg)
SIN_TOL = math.sin(ANGLE_TOL)
COS_TOL = math.cos(ANGLE_TOL)
LENGTH_TOL_REL = 1e-6  # of the input's bbox diagonal: on the input's surface, and the slack of every length rule
CUT_TEST_SAMPLES = 7  # interior samples per face tested against the input's surface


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
    is_cut:   False when the face lies on the input's own surface.
    """

    face: TopoDS_Face
    area: float
    surface: str
    samples: probes.FaceSamples
    is_cut: bool
    normal: np.ndarray | None = None
    origin: np.ndarray | None = None
    axis: np.ndarray | None = None
    radius: float = math.inf
    concave: bool = False
    concave_radius: float = math.inf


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
            g = self.faces[i]
            origins = g.samples.points + self.ray_offset * g.samples.normals
            self._reach[key] = next(
                (p for p, hit in zip(g.samples.points, self.caster.hits(origins, d)) if hit is not None), None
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


def part_geometry(part, input_shape, tool_radius: float, tol: float | None = None) -> PartGeometry:
    """Sample every face of `part`, decide which are cut faces (some interior sample farther than tol
    from the input's boundary), and set up the ray caster.  tol defaults to 1e-6 of the input's
    bbox diagonal."""
    part = as_shape(part, "part")
    inp = as_shape(input_shape, "input shape")
    length = probes.bbox_diagonal(inp.wrapped)
    if not math.isfinite(length) or length <= 0:
        raise InputError("the input shape has no extent; give the solid the parts were cut from")
    tol = LENGTH_TOL_REL * length if tol is None else float(tol)
    # sample spacing: the tool radius (the scale of the features the rules are about), within
    # 1/200 .. 1/20 of the model
    spacing = min(max(tool_radius, length / 200.0), length / 20.0)
    probes.mesh_shape(part.wrapped, 0.2 * spacing)
    near_input = probes.BoundaryDistance(raw_faces(inp), tol)
    faces = []
    raw = raw_faces(part)
    for f in raw:
        s = probes.face_samples(f, spacing)
        test = s.points[s.interior] if s.interior.any() else s.points
        pick = test[np.linspace(0, len(test) - 1, min(CUT_TEST_SAMPLES, len(test))).astype(int)] if len(test) else test
        among = near_input.faces_meeting(pick.min(axis=0), pick.max(axis=0)) if len(pick) else None
        is_cut = len(pick) == 0 or not all(near_input.near(p, among) for p in pick)
        surf = BRepAdaptor_Surface(f)
        kind = {GeomAbs_Plane: "plane", GeomAbs_Cylinder: "cylinder"}.get(surf.GetType(), "other")
        g = FaceGeometry(f, probes.face_area(f), kind, s, is_cut)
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
