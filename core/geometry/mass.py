"""Volume and centre of mass of B-rep shapes (OCCT's BRepGProp), computed once per shape.

A design measures its final parts' volumes many times: after each fillet, in the verification (the
closed-solid check and the overlap screen), in the stability section and in the record.  On rounded parts
one pass costs about 0.1 s a part (blend surfaces), so the results are kept for the shapes seen last.
A TopoDS_Shape's geometry never changes in place (booleans, fillets and moves make new shapes), and
the entry holds a copy of the shape, so a key cannot be reused by another shape while it is kept; a
hit needs the same TShape, location and orientation (IsEqual).  Volumes in mm^3, points in mm.
"""

from __future__ import annotations

from collections import OrderedDict

from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from OCP.TopoDS import TopoDS_Shape

KEEP = 256  # shapes remembered (a design has 2K parts at a time; a few rounds of fillets and checks)

_seen: OrderedDict[tuple[int, float], list[tuple[TopoDS_Shape, float, tuple[float, float, float]]]] = OrderedDict()


def mass_properties(shape, eps: float = 0.0) -> tuple[float, tuple[float, float, float]]:
    """(signed volume mm^3, centre of mass mm) of a solid or compound (build123d Shape or TopoDS_Shape).

    eps: 0 for OCCT's default Gauss integration (what build123d's `.volume` returns), else the relative
    precision of the adaptive integration (BRepGProp.VolumeProperties with Eps)."""
    topo = getattr(shape, "wrapped", shape)
    key = (hash(topo), float(eps))
    entries = _seen.get(key, [])
    for known, vol, centre in entries:
        if known.IsEqual(topo):
            _seen.move_to_end(key)
            return vol, centre
    props = GProp_GProps()
    if eps > 0:
        BRepGProp.VolumeProperties_s(topo, props, eps)
    else:
        BRepGProp.VolumeProperties_s(topo, props)
    c = props.CentreOfMass()
    return _kept(topo, key, float(props.Mass()), (c.X(), c.Y(), c.Z()))


def remember(shape, vol: float, centre: tuple[float, float, float]) -> None:
    """Record the default-integration volume and centre of a shape measured elsewhere (a fillet child
    measured its result before handing it over, core.realize.attempts)."""
    topo = getattr(shape, "wrapped", shape)
    _kept(topo, (hash(topo), 0.0), float(vol), tuple(centre))


def _kept(topo: TopoDS_Shape, key: tuple[int, float], vol: float, centre) -> tuple[float, tuple[float, float, float]]:
    entries = _seen.get(key, [])
    # a copy: an in-place Move / Reverse of the caller's TopoDS_Shape must not change the entry's key
    _seen[key] = entries + [(topo.Oriented(topo.Orientation()), vol, centre)]
    _seen.move_to_end(key)
    while len(_seen) > KEEP:
        _seen.popitem(last=False)
    return vol, centre


def volume(shape) -> float:
    """The default-integration volume (mm^3, signed) of a shape: build123d's `.volume`, remembered."""
    return mass_properties(shape)[0]
