"""A deterministic hand-made InterfaceModel (not a kinematic design) for tests and benchmarks.

It puts `teeth_per_pair` ridge-like teeth on every cone plane Pi_ij, spread along the boundary arc
gamma_ij, alternating owners and tilted in the plane by +-`tilt` so their side walls face several
ways, and shrinks each to fit its half-slab.  Whether the result locks every deviation is for the
verifier to say; the kinematic stage (core.design) makes the real ones.
"""

from __future__ import annotations

import build123d as bd
import numpy as np

from core.model.cones import boundary_arc, cone_partition
from core.model.interface import InterfaceModel, PairInterface, ReferenceSphere, Tooth
from core.realize.teeth import fit_tooth


def inner_point(shape: bd.Solid, n: int = 7) -> tuple[np.ndarray, float]:
    """A point well inside `shape` and its distance to the surface (mm): the best of a coarse grid."""
    bb = shape.bounding_box()
    lo, hi = np.array(tuple(bb.min)), np.array(tuple(bb.max))
    com = np.array(tuple(shape.center()))
    cands = [com] + [
        lo + (hi - lo) * np.array(t) for t in np.stack(np.meshgrid(*[np.linspace(0.1, 0.9, n)] * 3), -1).reshape(-1, 3)
    ]
    shell = bd.Compound(shape.faces())
    best, best_d = None, -1.0
    for p in cands:
        if not shape.is_inside(bd.Vector(*p)):
            continue
        d = shell.distance_to(bd.Vector(*p))
        if d > best_d:
            best, best_d = np.asarray(p, float), d
    if best is None:
        raise ValueError("no inner point found")
    return best, best_d


def example_model(
    shape: bd.Solid,
    directions,
    teeth_per_pair: int = 2,
    tilt_deg: float = 15.0,
    center=None,
    depth_frac: float = 0.3,
    width_frac: float = 0.08,
    margin_frac: float = 1.2,
) -> InterfaceModel:
    """Teeth sized relative to the inner radius r at the centre: width 2*width_frac*r, depth depth_frac*r,
    ridges from 0.45 r to 1.5 r along the arc direction (tilted); each is fitted into its half-slab
    with a margin of margin_frac * tau (tau = 2 % of D) and dropped if it cannot keep 1.25 times that."""
    bb = shape.bounding_box()
    diag = float(bb.diagonal)
    if center is None:
        c, r = inner_point(shape)
    else:
        c = np.asarray(center, float)
        r = bd.Compound(shape.faces()).distance_to(bd.Vector(*c))
    part = cone_partition(directions, c)
    pairs = []
    tau = 0.02 * diag
    for i, j in part.pairs:
        u, v, p0, p1 = boundary_arc(part, i, j)
        n = part.pair_normal(i, j)
        pi = PairInterface(i, j, n, [])
        for m in range(teeth_per_pair):
            phi = p0 + (m + 0.5) / teeth_per_pair * (p1 - p0)
            radial = np.cos(phi) * u + np.sin(phi) * v
            ang = np.deg2rad(tilt_deg) * (1 if m % 2 == 0 else -1)
            axis = np.cos(ang) * radial + np.sin(ang) * np.cross(n, radial)
            r0, r1 = 0.45 * r, 1.5 * r
            tooth = Tooth(
                c + 0.5 * (r0 + r1) * radial,
                axis,
                0.5 * (r1 - r0),
                max(width_frac * r, tau),
                max(depth_frac * r, 2.5 * tau),
                i if (m + i + j) % 2 == 0 else j,
            )
            fitted = fit_tooth(part, pi, tooth, margin=margin_frac * tau, min_size=1.25 * margin_frac * tau)
            if fitted is not None:
                pi.teeth.append(fitted)
        pairs.append(pi)
    return InterfaceModel(part.directions, ReferenceSphere(c, 0.8 * r), pairs)


TETRA = [[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]  # four parts towards a tetrahedron's corners


def tetra_sphere() -> tuple[bd.Solid, InterfaceModel]:
    """The built-in sphere and example_model's model for TETRA with 2 teeth per pair: a small, quick design."""
    from core.shapes import builtin_shape

    shape = builtin_shape("sphere")
    return shape, example_model(shape, TETRA, teeth_per_pair=2)
