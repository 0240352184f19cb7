"""The realization's split and dihedral-repair steps (docs/design.md section 4.4, stages 2 and 3).

The shape is cut by the primitives G_i (clearance 0) into one piece per part; a split that fails the
volume / validity checks is retried (splitter, general fuse, Commons, fuzzy Commons, then with the
centre moved by a tiny offset).  Cut faces that meet too sharply drop the tooth there and the shape is
split again.  Lengths in mm, times in seconds.
"""

from __future__ import annotations

import time

import build123d as bd
import numpy as np
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.TopAbs import TopAbs_IN
from OCP.gp import gp_Pnt

from core.geometry.topology import raw_faces
from core.model.cones import ConePartition, cone_partition
from core.model.interface import InterfaceModel
from core.realize.booleans import BooleanFailure, common, split_by_faces, split_by_regions, volume
from core.realize.context import RealizationError, RealizeContext, drop_tooth, tooth_near, translated
from core.realize.fabrication import small_dihedrals
from core.realize.primitives import build_primitives, primitive_planes, region


def split_shape(
    shape: bd.Solid,
    model: InterfaceModel,
    part: ConePartition,
    lo,
    hi,
    clearance: float,
    method: str = "general_fuse",
    fuzzy: float = 0.0,
    corner: float = 0.0,
) -> tuple[list[bd.Compound], list]:
    """shape & G_i for every part, and the primitives' planes (to tell cut faces from the surface).

    method: "splitter" (each region boundary face once; regions must tile, so clearance 0),
    "general_fuse" (one pass) or "common" (one boolean per part, the fallback; fuzzy in mm)."""
    prims = build_primitives(model, part, lo, hi, clearance, corner)
    regions = [region(prims, i) for i in range(model.n_parts)]
    if method == "splitter":
        if clearance > 0:
            raise ValueError("the splitter needs regions that tile space (no clearance)")
        step = 1e-4 * float(np.linalg.norm(np.asarray(hi) - np.asarray(lo)))
        owned: list[list[bd.Solid]] = [[] for _ in regions]
        for piece in split_by_faces(shape, regions):
            owned[_region_of(piece, regions, step)].append(piece)
        pieces = [bd.Compound(s) for s in owned]
    elif method == "general_fuse":
        pieces = split_by_regions(shape, regions)
    else:
        pieces = [common(shape, g, fuzzy)[0] for g in regions]
    return pieces, primitive_planes(prims)


def _region_of(piece: bd.Solid, regions: list[bd.Shape], step: float) -> int:
    """The one region that holds a piece of the split, from a point strictly inside the piece
    (beside OCCT's point in one of its largest faces, within step mm).  BooleanFailure if no such
    point is found or it lies in no region or in several (the caller falls back)."""
    from OCP.BOPTools import BOPTools_AlgoTools3D
    from OCP.IntTools import IntTools_Context
    from OCP.gp import gp_Pnt2d

    def inside(solid: bd.Shape, q: np.ndarray) -> bool:
        return BRepClass3d_SolidClassifier(solid.wrapped, gp_Pnt(*q), 1e-3 * step).State() == TopAbs_IN

    context = IntTools_Context()
    for f in _largest_faces(piece, 4):
        on, uv = gp_Pnt(), gp_Pnt2d()
        if BOPTools_AlgoTools3D.PointInFace_s(f.wrapped, on, uv, context) != 0:
            continue
        p = np.array([on.X(), on.Y(), on.Z()])
        n = np.array(tuple(f.normal_at(bd.Vector(*p))))
        for h in (step, 0.1 * step, 0.01 * step):
            for q in (p - h * n, p + h * n):
                if inside(piece, q):
                    hits = [i for i, g in enumerate(regions) if inside(g, q)]
                    if len(hits) != 1:
                        raise BooleanFailure(f"a piece of the split lies in {len(hits)} regions")
                    return hits[0]
    raise BooleanFailure("no point inside a piece of the split was found")


def _largest_faces(piece: bd.Solid, count: int) -> list[bd.Face]:
    """The piece's `count` largest faces, ties in faces() order.  Areas of the raw OCCT faces: build123d
    wraps every face first (a third of the time on a piece with a thousand mesh triangles)."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    def area(face) -> float:
        props = GProp_GProps()
        BRepGProp.SurfaceProperties_s(face, props)
        return props.Mass()

    faces = raw_faces(piece)
    order = sorted(range(len(faces)), key=lambda k: -area(faces[k]))
    return [bd.Face(faces[k]) for k in order[:count]]


def split_and_repair_dihedrals(ctx: RealizeContext) -> None:
    """Stages split and dihedral repair, alternating: split the shape (split_nominal), then drop the
    tooth at a too-sharp edge (repair_dihedral) and split again, at most max_repairs times.  Fills
    ctx.nominal, ctx.nominal_planes, ctx.measured, checks["split_attempts"] and checks["dihedral"]."""
    t0 = time.perf_counter()
    repairs: list[dict] = []
    attempts: list[dict] = []
    for _rep in range(ctx.opts.max_repairs + 1):
        offset = split_nominal(ctx, attempts)
        if np.any(offset):
            ctx.model = translated(ctx.model, offset)
            ctx.part = cone_partition(ctx.model.directions, ctx.model.sphere.center)
        if not repair_dihedral(ctx, repairs):
            break
    else:
        raise RealizationError(f"dihedral repairs did not converge after {ctx.opts.max_repairs} tooth drops")
    ctx.checks["split_attempts"] = attempts
    ctx.checks["dihedral"] = {"ran": True, "min_deg": ctx.opts.min_dihedral_deg, "repairs": repairs}
    ctx.timings["split"] = time.perf_counter() - t0 - ctx.timings.get("dihedral", 0.0)


def split_nominal(ctx: RealizeContext, attempts: list[dict]) -> np.ndarray:
    """Stage split: the nominal split (clearance 0) with retries on OCCT's silent failures, each
    attempt logged in `attempts`.  Sets ctx.nominal (one Compound per part), ctx.nominal_planes and
    ctx.measured (validity and precise volume of each solid, reused by the tiling check); returns the
    offset (mm) the centre and teeth were moved by (zero unless the last retries needed it)."""
    diag, shape_vol = ctx.diag, ctx.shape_vol
    for attempt in range(ctx.opts.max_retries + 1):
        # attempt 0: the splitter; 1: one general fuse; 2: one Common per part; 3: Commons with a
        # fuzzy value (OCCT's too-small boxes of spline faces); 4+: Commons with the centre moved
        method = ("splitter", "general_fuse")[attempt] if attempt < 2 else "common"
        fuzzy = 1e-4 * diag if attempt == 3 else 0.0
        off = np.array([1.0, 0.7, 0.3]) * 1e-4 * diag * max(attempt - 3, 0)
        m_try = translated(ctx.model, off) if np.any(off) else ctx.model
        p_try = cone_partition(m_try.directions, m_try.sphere.center) if np.any(off) else ctx.part
        lo, hi = ctx.lo - ctx.pad, ctx.hi + ctx.pad
        try:
            pieces, planes = split_shape(ctx.shape, m_try, p_try, lo, hi, 0.0, method, fuzzy, ctx.opts.tooth_corner)
        except BooleanFailure as exc:
            attempts.append({"offset": off.tolist(), "method": method, "fuzzy": fuzzy, "ok": False, "reason": str(exc)})
            continue
        empty = [i + 1 for i, c in enumerate(pieces) if not c.solids()]
        solids_now = [s for c in pieces for s in c.solids()]
        facts = [{"valid": bool(BRepCheck_Analyzer(s.wrapped).IsValid()), "volume": volume(s)} for s in solids_now]
        rel = (sum(f["volume"] for f in facts) - shape_vol) / shape_vol
        valid = all(f["valid"] for f in facts)
        # the tiling check reuses these (precise volumes and BRepCheck cost seconds on tori)
        ctx.measured = {hash(s): f for s, f in zip(solids_now, facts)}
        entry = {"offset": off.tolist(), "method": method, "fuzzy": fuzzy}
        if not empty and abs(rel) <= 1e-6 and valid:
            ctx.nominal, ctx.nominal_planes = pieces, planes
            attempts.append({**entry, "ok": True, "volume_rel_error": rel})
            return off
        attempts.append({**entry, "ok": False, "volume_rel_error": rel, "empty_parts": empty, "valid": valid})
        # (the splitter's silent failure looks the same: it leaves the shape uncut, in one region)
        if empty and abs(rel) <= 1e-6 and valid and method != "splitter":
            raise RealizationError(
                f"part(s) {empty} get no material: their cones miss the shape; "
                "move the reference centre or change the directions"
            )
    raise RealizationError(
        f"the split failed {ctx.opts.max_retries + 1} times (volume or validity check): {attempts[-1]}"
    )


def repair_dihedral(ctx: RealizeContext, repairs: list[dict]) -> bool:
    """Stage dihedral repair: dihedral angles between cut faces of the nominal pieces.  True when a
    tooth at a too-sharp edge was dropped from ctx.model (logged in `repairs`; split again), False
    when every angle is >= min_dihedral_deg; RealizationError when cone faces meet too sharply."""
    t_d = time.perf_counter()
    min_deg = ctx.opts.min_dihedral_deg
    bad = []
    for i, c in enumerate(ctx.nominal):
        for s in c.solids():
            for d in small_dihedrals(s, ctx.cut_flags(s, ctx.nominal_planes), min_deg):
                bad.append((i, d))
    ctx.timings["dihedral"] = ctx.timings.get("dihedral", 0.0) + time.perf_counter() - t_d
    if not bad:
        return False
    i, d = bad[0]
    near = tooth_near(ctx.model, np.array(d["point"]), 10 * ctx.tol)
    if near is None:
        raise RealizationError(
            f"cone faces of part {i + 1} meet at {d['angle_deg']:.1f} deg < {min_deg} deg near "
            f"{np.round(d['point'], 3).tolist()}; choose directions that are farther apart"
        )
    pair = ctx.model.pairs[near[0]]
    repairs.append(
        {
            "check": "dihedral",
            "part": i + 1,
            "angle_deg": d["angle_deg"],
            "point": d["point"],
            "action": f"dropped tooth {near[1]} of pair {pair.i + 1}-{pair.j + 1}",
        }
    )
    ctx.model = drop_tooth(ctx.model, *near)
    return True
