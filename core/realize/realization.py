"""realize(shape, model) -> Realization: exact build123d parts from an InterfaceModel.

Stages (docs/design.md section 4.4, "Realization"), each recorded in Realization.checks and .timings:
 1. teeth   : tooth checks and repairs on the model (half-slab, thickness, spacing)   [teeth.py]
    thin_prescreen: the thin-material rule predicted on a mesh split of the input; a clear failure
              has the teeth beside it pulled back or dropped as the final rule would, and rejects the
              candidate before any B-rep boolean when that does not clear it     [thin_prescreen.py]
 2. nominal : primitives G_i (clearance 0), part_i = shape & G_i, tiling check.  The shape is cut
              once by the G_i's glued boundary faces (booleans.split_by_faces); a split that fails
              the volume / validity checks is retried as one general fuse, as Commons, fuzzy
              Commons, then with the centre (and every tooth) moved by a tiny offset      [primitives.py]
 3. fabrication: islands merged into the part they touch most; dihedral angles between cut faces
              (a tooth at a too-sharp edge is dropped and the model rebuilt; cone faces that meet
              too sharply reject the candidate)                                           [fabrication.py]
 4. clearance: primitives rebuilt with every mating plane moved back by c/2; gaps measured
 5. fillet  : outer cut edges rounded (r, r/2, edge by edge, time-limited)                [fillet.py]
 6. motion  : finite disassembly path sampled for collisions                              [motion_check.py]
 7. self-intersection: a tessellation screen, OCCT's exact test where it finds crossings  [tiling.py]
 8. thickness: the thin-material rule on the final parts; the teeth beside thin spots are pulled
              back or dropped and the model rebuilt, else the candidate is rejected (unless
              allow_thin)                                  [core/fabrication/thickness.py, thin_repair.py]
Lengths in model units (mm), times in seconds.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field

import build123d as bd
import numpy as np
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.TopAbs import TopAbs_IN
from OCP.gp import gp_Pnt

from core.colours import part_colour
from core.errors import InputError
from core.geometry.tessellation import part_meshes
from core.model.cones import ConePartition, cone_partition
from core.model.interface import InterfaceModel, PairInterface, ReferenceSphere
from core.realize.booleans import BooleanFailure, common, fuse, split_by_faces, split_by_regions, volume
from core.fabrication.thickness import check_min_thickness, default_tau, thin_material
from core.realize.fabrication import plane_key_faces, small_dihedrals
from core.realize.gaps import mate, mating_gaps, planes_of
from core.realize.island_contacts import IslandContacts
from core.realize.fillet import fillet_parts, outer_cut_edges
from core.realize.motion_check import finite_motion, path_uniqueness
from core.realize.primitives import build_primitives, primitive_planes, region
from core.realize.teeth import repair_teeth
from core.realize.thin_prescreen import screen_candidate
from core.realize.thin_repair import repair_thin, unlocks
from core.realize.milling import mill
from core.realize.tiling import mesh_overlaps, mesh_self_crossings, self_interference, tiling_check


class RealizationError(RuntimeError):
    """The model cannot be realized as sound parts of this shape; the message says why."""


@dataclass
class Realization:
    """Parts (final, with clearance and fillets), nominal parts (for contact judgement), checks, timings."""

    parts: list[bd.Solid]
    nominal_parts: list[bd.Solid]
    model: InterfaceModel  # the teeth actually built, after repairs
    checks: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    clearance: float = 0.0
    fillet: float = 0.0

    def compound(self, label: str = "assembly") -> bd.Compound:
        """The final parts as one labelled build123d Compound (names and colours survive STEP export)."""
        return bd.Compound(children=list(self.parts), label=label)

    def to_dict(self) -> dict:
        """JSON-able record: the model built (after repairs), every check, timings (s), volumes (mm^3)."""
        return {
            "clearance": self.clearance,
            "fillet": self.fillet,
            "model": self.model.to_dict(),
            "checks": self.checks,
            "timings": self.timings,
            "part_volumes": [float(p.volume) for p in self.parts],
            "nominal_part_volumes": [float(p.volume) for p in self.nominal_parts],
        }


def translated(model: InterfaceModel, offset: np.ndarray) -> InterfaceModel:
    """The same design with centre and every tooth moved by `offset` (mm)."""
    m = copy.deepcopy(model)
    m.sphere = ReferenceSphere(m.sphere.center + offset, m.sphere.radius)
    for p in m.pairs:
        for t in p.teeth:
            t.center = t.center + offset
    return m


def _as_solid(shape) -> bd.Solid:
    if isinstance(shape, bd.Solid):
        return shape
    if isinstance(shape, bd.Shape):
        s = shape.solids()
        if len(s) == 1:
            return s[0]
        raise InputError(f"the shape must be one solid, it has {len(s)}; fuse or pick one solid first")
    raise InputError(f"the shape must be a build123d Solid, got {type(shape).__name__}")


def _check_inputs(
    shape: bd.Solid,
    model: InterfaceModel,
    clearance: float,
    fillet: float,
    mill_radius: float,
    diag: float,
    shape_vol: float,
    input_checked: bool,
) -> None:
    for name, v in (("clearance", clearance), ("fillet", fillet), ("mill_radius", mill_radius)):
        if not np.isfinite(v) or v < 0:
            raise InputError(f"{name} must be a finite length >= 0 mm, got {v}")
    if shape_vol <= 0 or not (input_checked or shape.is_valid):
        raise InputError("the shape is not a valid closed solid (zero volume or BRepCheck failure); repair it first")
    if not shape.is_inside(bd.Vector(*model.sphere.center)):
        raise InputError("the reference-sphere centre lies outside the shape; the model does not belong to it")
    if clearance >= 0.1 * diag:
        raise InputError(
            f"clearance {clearance} mm is too large for a shape of diagonal {diag:.4g} mm; use less than 10 % of it"
        )


def _split(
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


def _clearance_split(
    shape: bd.Solid,
    model: InterfaceModel,
    part: ConePartition,
    lo,
    hi,
    clearance: float,
    diag: float,
    corner: float = 0.0,
) -> tuple[list[bd.Compound], list, list[dict]]:
    """The split with every mating plane moved back by clearance / 2, retried like the nominal one
    when OCCT silently loses a part (torus K = 6: the general fuse left two parts empty): one
    general fuse, then Commons, then Commons with a fuzzy value far below the clearance.  The
    centre is never moved here: these parts must match the nominal ones."""
    attempts: list[dict] = []
    for method, fuzzy in (("general_fuse", 0.0), ("common", 0.0), ("common", min(1e-4 * diag, 0.05 * clearance))):
        try:
            pieces, planes = _split(shape, model, part, lo, hi, clearance, method, fuzzy, corner)
        except BooleanFailure as exc:
            attempts.append({"method": method, "fuzzy": fuzzy, "ok": False, "reason": str(exc)})
            continue
        empty = [i + 1 for i, c in enumerate(pieces) if not c.solids()]
        valid = all(BRepCheck_Analyzer(s.wrapped).IsValid() for c in pieces for s in c.solids())
        attempts.append(
            {"method": method, "fuzzy": fuzzy, "ok": not empty and valid, "empty_parts": empty, "valid": valid}
        )
        if not empty and valid:
            return pieces, planes, attempts
    raise RealizationError(
        f"the split with clearance {clearance} mm failed {len(attempts)} times (empty or invalid parts): {attempts[-1]}"
    )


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
    for f in sorted(piece.faces(), key=lambda f: -f.area)[:4]:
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


def _neighbour_of_island(
    island: bd.Solid, parts: list[list[bd.Solid]], owner: int, contacts: IslandContacts, is_cut: list[bool]
) -> tuple[int, float]:
    best, best_a = -1, 0.0
    for q, a in enumerate(contacts.areas(island, is_cut, parts, owner)):
        if q != owner and a > best_a:
            best, best_a = q, a
    return best, best_a


def _tooth_near(model: InterfaceModel, point: np.ndarray, reach: float) -> tuple[int, int] | None:
    """The tooth (pair index, tooth index) whose prism comes within reach of point (mm)."""
    from core.realize.polyhedra import convex_from_points

    best = None
    for pi, pair in enumerate(model.pairs):
        for ti, tooth in enumerate(pair.teeth):
            prism = convex_from_points(pair.tooth_vertices(tooth))
            d = prism.distance_to(bd.Vector(*point))
            if d <= reach and (best is None or d < best[0]):
                best = (d, pi, ti)
    return None if best is None else (best[1], best[2])


def _drop_tooth(model: InterfaceModel, pi: int, ti: int) -> InterfaceModel:
    m = copy.deepcopy(model)
    del m.pairs[pi].teeth[ti]
    return m


def realize(
    shape,
    model: InterfaceModel,
    *,
    clearance: float = 0.0,
    fillet: float = 0.0,
    min_thickness: float | None = None,
    min_dihedral_deg: float = 18.0,
    motion_check: bool = True,
    fillet_time_limit: float = 20.0,
    fillet_budget: float = 40.0,
    max_retries: int = 4,
    max_repairs: int = 4,
    allow_thin: bool = False,
    thin_repairs: int = 2,
    path_check: bool = False,
    mill_radius: float = 0.0,
    self_check: bool = False,
    input_checked: bool = False,
    tooth_corner: float = 0.0,
) -> Realization:
    """Exact parts that tile `shape` (mm) following `model`; see the module doc for the stages.

    min_thickness: tau, the thinnest material the cut may make (mm; default 2 % of the bbox diagonal).
    fillet_time_limit / fillet_budget: seconds per fillet attempt / for the whole fillet stage.
    mill_radius: round concave edges between cut faces for a milling tool of this radius (mm), and
            their mating convex edges at mill_radius - clearance (core.realize.milling).
    self_check: run OCCT's exact self-interference test on every final part (by default it runs only
            on parts whose tessellation shows crossing triangles of new faces).
    path_check: also test that the motion stays the only one along the first part of the path
            (needs motion_check; runs contact detection twice on moved nominal parts).
    tooth_corner: nominal corner radius (mm) of every tooth footprint (rounded-rectangle teeth; the cnc3
            process, core.process.cnc3); the tooth keeps tooth_corner - c/2, its hole tooth_corner + c/2.
    input_checked: the caller has already validated `shape` (core.io.shape_input.load_shape does:
            BRepCheck, or a closed oriented manifold mesh), so BRepCheck is not run on it again
            (0.7 s on a 3k-face mesh solid).
    allow_thin: keep parts that break the thin-material rule (checks["thickness"] says where)
            instead of rejecting them (RealizationError) once thin_repairs rounds of tooth
            repairs have not fixed them.
    Raises InputError for bad arguments and RealizationError when no sound parts can be made.
    """
    t_all = time.perf_counter()
    timings: dict[str, float] = {}
    checks: dict = {}
    shape = _as_solid(shape)
    bb = shape.bounding_box()
    lo, hi = np.array(tuple(bb.min)), np.array(tuple(bb.max))
    diag = float(bb.diagonal)
    shape_vol = volume(shape)
    _check_inputs(shape, model, clearance, fillet, mill_radius, diag, shape_vol, input_checked)
    pad = 0.1 * diag
    tau = default_tau(diag) if min_thickness is None else check_min_thickness(min_thickness, diag)
    tol = 1e-6 * diag
    part = cone_partition(model.directions, model.sphere.center)
    want = {(p.i, p.j) for p in model.pairs}
    if not want <= set(part.pairs):
        raise RealizationError(
            f"the model has interfaces between parts that are not neighbours: "
            f"{sorted((a + 1, b + 1) for a, b in want - set(part.pairs))}"
        )
    # the model may omit pairs without teeth; every neighbouring pair still gets its cone face
    full_pairs = {(p.i, p.j): p for p in model.pairs}
    model = InterfaceModel(
        model.directions,
        model.sphere,
        [full_pairs.get((i, j)) or PairInterface(i, j, part.pair_normal(i, j), []) for i, j in part.pairs],
    )

    t0 = time.perf_counter()
    model, teeth_rep = repair_teeth(model, part, tau, clearance, slab_margin=clearance + 1e-4 * diag)
    checks["teeth"] = teeth_rep.to_dict()
    if tooth_corner > 0:
        if tooth_corner < clearance / 2:
            raise InputError(f"tooth corner radius {tooth_corner} mm is below half the clearance {clearance} mm")
        narrow = [
            (p.i + 1, p.j + 1)
            for p in model.pairs
            for t in p.teeth
            if min(t.half_u, t.half_v) <= tooth_corner * (1 + 1e-9)
        ]
        if narrow:
            raise RealizationError(
                f"a tooth of pair {narrow[0][0]}-{narrow[0][1]} is too narrow for corners of radius "
                f"{tooth_corner:.4g} mm (after the half-slab repair)"
            )
    timings["teeth"] = time.perf_counter() - t0

    # ---- thin material predicted on a mesh split: a doomed candidate costs no B-rep boolean
    t0 = time.perf_counter()
    checks["thin_prescreen"], model, doomed, used = screen_candidate(
        shape,
        model,
        part,
        tau,
        allow_thin=allow_thin,
        thin_repairs=thin_repairs,
        tooth_near=lambda m: lambda p: _tooth_near(m, p, 2 * tau),
    )
    thin_repairs -= used  # the rounds the pre-screen spent moving teeth
    timings["thin_prescreen"] = time.perf_counter() - t0
    if doomed:
        raise RealizationError(doomed)

    flag_memo: dict[tuple[int, int], list[bool]] = {}

    def cut_flags(s: bd.Shape, planes_now: list) -> list[bool]:
        """plane_key_faces, once per part and plane set (the dihedral check and the self-crossing
        screen ask for the same parts: 0.1 s per pass on a mesh-made part)."""
        key = (hash(s), id(planes_now))
        if key not in flag_memo:
            flag_memo[key] = plane_key_faces(s, planes_now, 10 * tol)
        return flag_memo[key]

    # ---- nominal split, with retries on silent OCCT failures, and fabrication repairs
    t0 = time.perf_counter()
    repairs: list[dict] = []
    attempts: list[dict] = []
    offset = np.zeros(3)
    nominal = None
    for _rep in range(max_repairs + 1):
        nominal, used_offset = None, None
        for attempt in range(max_retries + 1):
            # attempt 0: the splitter; 1: one general fuse; 2: one Common per part; 3: Commons with a
            # fuzzy value (OCCT's too-small boxes of spline faces); 4+: Commons with the centre moved
            method = ("splitter", "general_fuse")[attempt] if attempt < 2 else "common"
            fuzzy = 1e-4 * diag if attempt == 3 else 0.0
            off = np.array([1.0, 0.7, 0.3]) * 1e-4 * diag * max(attempt - 3, 0)
            m_try = translated(model, off) if np.any(off) else model
            p_try = cone_partition(m_try.directions, m_try.sphere.center) if np.any(off) else part
            try:
                pieces, planes = _split(shape, m_try, p_try, lo - pad, hi + pad, 0.0, method, fuzzy, tooth_corner)
            except BooleanFailure as exc:
                attempts.append(
                    {"offset": off.tolist(), "method": method, "fuzzy": fuzzy, "ok": False, "reason": str(exc)}
                )
                continue
            empty = [i + 1 for i, c in enumerate(pieces) if not c.solids()]
            solids_now = [s for c in pieces for s in c.solids()]
            facts = [{"valid": bool(BRepCheck_Analyzer(s.wrapped).IsValid()), "volume": volume(s)} for s in solids_now]
            rel = (sum(f["volume"] for f in facts) - shape_vol) / shape_vol
            valid = all(f["valid"] for f in facts)
            # the tiling check below reuses these (precise volumes and BRepCheck cost seconds on tori)
            measured = {hash(s): f for s, f in zip(solids_now, facts)}
            if not empty and abs(rel) <= 1e-6 and valid:
                nominal, used_offset, nominal_planes = pieces, off, planes
                attempts.append(
                    {"offset": off.tolist(), "method": method, "fuzzy": fuzzy, "ok": True, "volume_rel_error": rel}
                )
                break
            attempts.append(
                {
                    "offset": off.tolist(),
                    "method": method,
                    "fuzzy": fuzzy,
                    "ok": False,
                    "volume_rel_error": rel,
                    "empty_parts": empty,
                    "valid": valid,
                }
            )
            # (the splitter's silent failure looks the same: it leaves the shape uncut, in one region)
            if empty and abs(rel) <= 1e-6 and valid and method != "splitter":
                raise RealizationError(
                    f"part(s) {empty} get no material: their cones miss the shape; "
                    "move the reference centre or change the directions"
                )
        if nominal is None:
            raise RealizationError(
                f"the split failed {max_retries + 1} times (volume or validity check): {attempts[-1]}"
            )
        offset = used_offset
        if np.any(offset):
            model = translated(model, offset)
            part = cone_partition(model.directions, model.sphere.center)
        # dihedral angles between cut faces: drop the tooth at a sharp edge, or reject
        t_d = time.perf_counter()
        bad = []
        for i, c in enumerate(nominal):
            for s in c.solids():
                for d in small_dihedrals(s, cut_flags(s, nominal_planes), min_dihedral_deg):
                    bad.append((i, d))
        timings["dihedral"] = timings.get("dihedral", 0.0) + time.perf_counter() - t_d
        if not bad:
            break
        i, d = bad[0]
        near = _tooth_near(model, np.array(d["point"]), 10 * tol)
        if near is None:
            raise RealizationError(
                f"cone faces of part {i + 1} meet at {d['angle_deg']:.1f} deg < {min_dihedral_deg} deg near "
                f"{np.round(d['point'], 3).tolist()}; choose directions that are farther apart"
            )
        repairs.append(
            {
                "check": "dihedral",
                "part": i + 1,
                "angle_deg": d["angle_deg"],
                "point": d["point"],
                "action": f"dropped tooth {near[1]} of pair {model.pairs[near[0]].i + 1}-{model.pairs[near[0]].j + 1}",
            }
        )
        model = _drop_tooth(model, *near)
    else:
        raise RealizationError(f"dihedral repairs did not converge after {max_repairs} tooth drops")
    checks["split_attempts"] = attempts
    checks["dihedral"] = {"ran": True, "min_deg": min_dihedral_deg, "repairs": repairs}
    timings["split"] = time.perf_counter() - t0 - timings.get("dihedral", 0.0)

    # ---- islands: merge every non-largest solid of a part into the part it touches most
    t0 = time.perf_counter()

    def size(s: bd.Solid) -> float:
        return measured[hash(s)]["volume"] if hash(s) in measured else s.volume

    solids = [sorted(c.solids(), key=lambda s: -size(s)) for c in nominal]
    merges = []
    contacts = IslandContacts(10 * tol)
    for i in range(len(solids)):
        while len(solids[i]) > 1:
            island = solids[i].pop()
            q, area = _neighbour_of_island(island, solids, i, contacts, cut_flags(island, nominal_planes))
            if q < 0:
                raise RealizationError(f"part {i + 1} has a piece touching no other part (the shape is not connected)")
            merged, _ = fuse(solids[q][0], [island])
            if len(merged.solids()) != 1:
                raise RealizationError(f"merging an island of part {i + 1} into part {q + 1} did not give one solid")
            merges.append(
                {
                    "from_part": i + 1,
                    "to_part": q + 1,
                    "volume": island.volume,
                    "contact_area": area,
                    "point": list(tuple(island.center())),
                    "island": island,
                    "target": solids[q][0],
                }
            )
            solids[q][0] = merged.solids()[0]
    nominal_parts = [s[0] for s in solids]
    checks["islands"] = {
        "ran": True,
        "merged": [{k: v for k, v in m.items() if k not in ("island", "target")} for m in merges],
    }
    timings["islands"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    nominal_meshes = part_meshes(nominal_parts)
    checks["tiling"] = tiling_check(
        nominal_parts, shape_vol, expect_full=True, meshes=nominal_meshes, measured=measured
    )
    if not checks["tiling"]["ok"]:
        raise RealizationError(
            f"the nominal parts do not tile the shape: { {k: v for k, v in checks['tiling'].items() if k != 'parts'} }"
        )
    timings["tiling"] = time.perf_counter() - t0

    # ---- clearance
    parts = list(nominal_parts)
    planes = nominal_planes
    meshes = nominal_meshes
    if clearance > 0:
        t0 = time.perf_counter()
        pieces, planes, c_attempts = _clearance_split(
            shape, model, part, lo - pad, hi + pad, clearance, diag, tooth_corner
        )
        csolids = [sorted(c.solids(), key=lambda s: -s.volume) for c in pieces]
        # the same merges as the nominal parts: find each island's shrunk copy by overlap, not by size
        # (equal-sized pieces may sort differently), then join it across the gap with bridge slabs
        for m in merges:
            i, q = m["from_part"] - 1, m["to_part"] - 1
            overlap = [sum(x.volume for x in common(c, m["island"])[0].solids()) for c in csolids[i]]
            if not overlap or max(overlap) <= 0:
                raise RealizationError(f"the island of part {i + 1} vanished when the clearance was cut")
            c_island = csolids[i].pop(int(np.argmax(overlap)))
            target = next(c for c in csolids[q] if common(c, nominal_parts[q])[0].solids())
            bridge = _bridge(m["island"], m["target"], clearance, tol, shape)
            merged, _ = fuse(target, [c_island] + bridge)
            if len(merged.solids()) != 1:
                raise RealizationError(
                    f"with clearance, the island of part {i + 1} could not be joined to part {q + 1}"
                )
            csolids[q] = [merged.solids()[0]] + [c for c in csolids[q] if c is not target]
        if any(len(s) != 1 for s in csolids):
            raise RealizationError(
                f"with clearance {clearance} mm some part is not one solid: "
                f"{[len(s) for s in csolids]}; use a smaller clearance"
            )
        parts = [s[0] for s in csolids]
        meshes = part_meshes(parts)
        gaps = {}
        pl_nom = [planes_of(p) for p in nominal_parts]
        pl_cl = [planes_of(p) for p in parts]
        for a, b in part.pairs:
            if mate(nominal_parts[a], nominal_parts[b], 0.0, 10 * tol, pl_nom[a], pl_nom[b]):
                g = mating_gaps(parts[a], parts[b], clearance, 10 * tol, pl_cl[a], pl_cl[b])
                gaps[f"{a + 1}-{b + 1}"] = {"faces": len(g), "min": min(g, default=None), "max": max(g, default=None)}
        vals = [v for g in gaps.values() for v in (g["min"], g["max"]) if v is not None]
        checks["clearance"] = {
            "clearance": clearance,
            "split_attempts": c_attempts,
            "mating_pairs": gaps,
            "min_gap": min(vals, default=None),
            "max_gap": max(vals, default=None),
            "tiling": {
                k: v
                for k, v in tiling_check(parts, shape_vol, expect_full=False, meshes=meshes).items()
                if k != "parts"
            },
        }
        if not checks["clearance"]["tiling"]["ok"]:
            raise RealizationError(f"with clearance the parts are unsound: {checks['clearance']['tiling']}")
        timings["clearance"] = time.perf_counter() - t0

    # ---- finite motion, on the parts before fillets: rounding outer edges only removes material, so it
    # cannot add a collision, and the rounds would multiply the mesh size
    if motion_check:
        t0 = time.perf_counter()
        checks["finite_motion"] = finite_motion(parts, model.directions, meshes=meshes)
        checks["finite_motion"]["on"] = "parts before fillets" + (" (with clearance)" if clearance > 0 else "")
        timings["finite_motion"] = time.perf_counter() - t0
        if path_check:
            # on the nominal parts, where the sliding walls touch; before the first pair comes free
            t0 = time.perf_counter()
            s1 = checks["finite_motion"]["first_pair_free_at_s"]
            steps = path_uniqueness(nominal_parts, model.directions, [0.05 * s1, 0.5 * s1])
            checks["path_uniqueness"] = {"ok": all(x["unique"] for x in steps), "samples": steps}
            timings["path_uniqueness"] = time.perf_counter() - t0

    # ---- fillets
    if fillet > 0:
        t0 = time.perf_counter()
        edge_lists = [outer_cut_edges(p, plane_key_faces(p, planes, 10 * tol)) for p in parts]
        filleted, reps = fillet_parts(parts, edge_lists, fillet, fillet_time_limit, fillet_budget)
        info = []
        for i, (p, rep) in enumerate(zip(parts, reps)):
            all_edges = p.edges()
            for s in rep["skipped"]:
                s["point"] = list(tuple(all_edges[s["edge"]].center()))
            info.append({"part": i + 1, **rep})
        parts = filleted
        checks["fillet"] = {
            "radius": fillet,
            "per_part": info,
            "filleted_edges": sum(r["filleted"] for r in info),
            "skipped_edges": sum(len(r["skipped"]) for r in info),
        }
        timings["fillet"] = time.perf_counter() - t0

    if mill_radius > 0:
        t0 = time.perf_counter()
        flags = [plane_key_faces(p, planes, 10 * tol) for p in parts]
        parts, minfo = mill(parts, flags, mill_radius, clearance, tol, fillet_time_limit, fillet_budget)
        minfo["overlap_after"] = max(mesh_overlaps(parts).values(), default=0.0)
        checks["milling"] = minfo
        timings["milling"] = time.perf_counter() - t0
        if minfo["overlap_after"] > 1e-6 * shape_vol:
            raise RealizationError(f"milling rounds made parts overlap by {minfo['overlap_after']:.4g} mm^3")

    # the final geometry (after clearance and fillets) must be free of self-intersections.  BOPAlgo's
    # test costs about a second per torus part and seconds on mesh-made parts, so a tessellation
    # screen runs first and the exact test only where triangles of new faces cross (or when asked)
    t0 = time.perf_counter()
    final_meshes = meshes if not (fillet > 0 or mill_radius > 0) else _meshes_or_none(parts)
    modified = fillet > 0 or mill_radius > 0 or tooth_corner > 0  # curved faces the plane flags do not know
    reports, screens = {}, {}
    for i, p in enumerate(parts):
        if final_meshes is not None and not self_check:
            flags = None if modified else cut_flags(p, planes)
            screens[i] = mesh_self_crossings(final_meshes[i], flags)
            if screens[i]["crossing_pairs"] == 0:
                continue
        # OCCT also flags adjacent faces that only touch on their shared edge and crossings the input
        # already had (a mesh accepted with allow_self_intersection); only new, real ones count
        reports[i] = self_interference(p, shape, 10 * tol, cut_planes=None if modified else planes)
    bad = [i + 1 for i, r in reports.items() if not r["ok"]]
    checks["self_intersection"] = {
        "ran": True,
        "method": "tessellation screen (crossing triangles), then BRepAlgoAPI_Check "
        "(self-interference, reports classified) on the parts it flags",
        "screened": {str(i + 1): sc for i, sc in screens.items()},
        "parts_checked_exactly": [i + 1 for i in reports],
        "bad_parts": bad,
        "per_part": {
            str(i + 1): {k: v for k, v in r.items() if k != "ok"}
            for i, r in reports.items()
            if r["real"] or r["inherited"] or r["touching"]
        },
    }
    timings["self_intersection"] = time.perf_counter() - t0
    if bad:
        raise RealizationError(f"part(s) {bad} intersect themselves after clearance/fillets")
    t0 = time.perf_counter()
    thin = thin_material(parts, shape, tau, meshes=final_meshes, cut_faces=[cut_flags(p, planes) for p in parts])
    checks["thickness"] = {"ran": True, "on": "final parts", **thin.to_dict(), "repairs": []}
    timings["thickness"] = time.perf_counter() - t0
    if not thin.ok:
        fix = repair_thin(model, thin, lambda p: _tooth_near(model, p, 2 * tau)) if thin_repairs > 0 else None
        lost = unlocks(shape, *fix) if fix is not None else None
        if lost is not None:  # not rebuilt: its parts could not pass the verification
            checks["thickness"]["repair_failed"] = f"the repair drops a tooth the lock needs ({lost})"
        if fix is not None and lost is None:
            try:
                again = realize(
                    shape,
                    fix[0],
                    clearance=clearance,
                    fillet=fillet,
                    min_thickness=tau,
                    min_dihedral_deg=min_dihedral_deg,
                    motion_check=motion_check,
                    fillet_time_limit=fillet_time_limit,
                    fillet_budget=fillet_budget,
                    max_retries=max_retries,
                    max_repairs=max_repairs,
                    allow_thin=False,
                    thin_repairs=thin_repairs - 1,
                    path_check=path_check,
                    mill_radius=mill_radius,
                    self_check=self_check,
                    input_checked=True,
                    tooth_corner=tooth_corner,
                )
                again.checks["thickness"]["repairs"][:0] = [{"round_excess": thin.worst.excess, "changes": fix[1]}]
                return again
            except RealizationError as exc:
                # a repair that does not reach the rule only costs teeth (and often the lock):
                # with allow_thin the unrepaired parts are kept
                checks["thickness"]["repair_failed"] = str(exc)
        if not allow_thin:
            raise RealizationError(
                f"thin material: {thin.describe(limit=1)}; "
                + (
                    "dropping the teeth beside it would unlock the motion"
                    if lost is not None
                    else "the teeth beside it could not be repaired"
                    if fix is not None
                    else "too little of it lies beside teeth to repair (cone faces made it)"
                )
            )
    checks["ran"] = [
        k
        for k in (
            "teeth",
            "thin_prescreen",
            "split_attempts",
            "dihedral",
            "islands",
            "tiling",
            "clearance",
            "fillet",
            "milling",
            "finite_motion",
            "path_uniqueness",
            "self_intersection",
            "thickness",
        )
        if k in checks
    ]

    for i, p in enumerate(parts):
        p.label = f"part {i + 1}"
        p.color = bd.Color(*part_colour(i))
    for i, p in enumerate(nominal_parts):
        p.label = f"part {i + 1}"
        p.color = bd.Color(*part_colour(i))
    timings["total"] = time.perf_counter() - t_all
    return Realization(parts, nominal_parts, model, checks, timings, clearance, fillet)


def _meshes_or_none(parts: list[bd.Shape]) -> list | None:
    """Tessellations of filleted or milled parts, or None when one is not watertight (the exact
    self-interference test then runs on every part)."""
    try:
        return part_meshes(parts)
    except RuntimeError:
        return None


def _bridge(island: bd.Solid, target: bd.Solid, clearance: float, tol: float, shape: bd.Solid) -> list[bd.Shape]:
    """Slabs that fill the clearance gap where an island touches the part it was merged into."""
    shell = bd.Compound(target.faces())
    out = []
    from core.realize.fabrication import face_sample

    for f in island.faces():
        s = face_sample(f)
        if s is None or shell.distance_to(bd.Vector(*s[0])) > 10 * tol:
            continue
        n = np.array(tuple(f.normal_at()))
        slab = bd.Solid.extrude(f.moved(bd.Location(tuple(-0.5 * clearance * n))), tuple(clearance * n))
        out.extend(common(shape, slab)[0].solids())
    return out
