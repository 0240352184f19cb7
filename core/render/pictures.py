"""All the pictures of one design in a folder: assembled, exploded, sequence (+ frames), contacts."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from core.render.geometry import choose_view
from core.render.views import render_assembled, render_contacts, render_exploded, render_sequence


def _faces_in_explorer_order(solid) -> list:
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    out, exp = [], TopExp_Explorer(solid.wrapped, TopAbs_FACE)
    while exp.More():
        out.append(TopoDS.Face_s(exp.Current()))
        exp.Next()
    return out


def region_mesh(solids, region: dict[str, Any], tolerance: float):
    """The exact overlap of the two faces of a contact region, triangulated: (vertices, triangles) or None.

    The report's `points` are the hull of the region (what the kinematics needs); a region with a
    hole or a notch (a crescent, a cut with a mortise) is drawn from the faces themselves.
    """
    import build123d as bd
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Common

    fi, fj = region.get("faces", (None, None))
    if fi is None:
        return None
    faces_i = _faces_in_explorer_order(solids[int(region["part_i"])])
    faces_j = _faces_in_explorer_order(solids[int(region["part_j"])])
    if not (0 <= fi < len(faces_i) and 0 <= fj < len(faces_j)):
        return None
    op = BRepAlgoAPI_Common(faces_i[fi], faces_j[fj])
    op.SetFuzzyValue(max(1e-7, float(region.get("separation", 0.0)) * 1.01))
    op.Build()
    if not op.IsDone():
        return None
    common = bd.Compound(op.Shape())
    if not common.faces():
        return None
    try:
        verts, tris = common.tessellate(tolerance, 0.3)
    except AttributeError:  # BRepMesh left a sliver face of the overlap without triangles: draw the polygon
        return None
    if not tris:
        return None
    return np.array([tuple(v) for v in verts], float), np.asarray(tris, np.int64)


def regions_for_render(regions: list[dict[str, Any]], solids=None) -> list[tuple]:
    """Verify-report regions (dicts with points, class, part_i, part_j, faces) -> render_contacts input.

    With `solids` (the parts the report was made on), each region is drawn as the exact overlap of
    its two faces; without them (or where that fails) as the polygon of its hull points.  Regions
    without a class (no motion was found to classify them) are skipped.
    """
    tol = None
    if solids is not None:
        from core.render.geometry import assembly_diagonal

        tol = 1.5e-3 * assembly_diagonal(solids)
    out = []
    for r in regions:
        if "class" not in r or len(r.get("points", [])) < 3:
            continue
        geom = region_mesh(solids, r, tol) if solids is not None else None
        if geom is None:
            geom = np.asarray(r["points"], float)
        out.append((geom, r["class"], (int(r["part_i"]), int(r["part_j"]))))
    return out


def render_design(
    solids, translations, out_dir, *, frames: int = 4, regions=None, title: str | None = None, prefix: str = ""
) -> dict[str, Any]:
    """Write `<prefix>assembled.png`, `exploded.png`, `sequence.png` (+ `sequence_NN.png`), `contacts.png`.

    translations: (K, 3) mm per unit of motion, or None (then only the assembled view and contacts).
    regions: render_contacts input (list of (points, class[, (i, j)])) or None.
    Returns {"assembled": path, "exploded": path, "sequence": path, "frames": [...], "contacts": path,
    "contact_counts": {...}, "contact_areas": {...}} (missing keys for pictures not made).
    """
    from core.render.geometry import tessellate_parts

    os.makedirs(out_dir, exist_ok=True)
    meshes = tessellate_parts(solids)  # once, for every picture
    name = lambda n: os.path.join(os.fspath(out_dir), f"{prefix}{n}.png")  # noqa: E731
    out: dict[str, Any] = {}
    view = choose_view(translations) if translations is not None else None
    out["assembled"] = render_assembled(meshes, name("assembled"), title=title, view=view)
    if translations is not None:
        out["exploded"] = render_exploded(meshes, translations, name("exploded"), title=title, view=view)
        seq = render_sequence(meshes, translations, name("sequence"), frames=frames, view=view)
        out["sequence"], out["frames"] = seq.strip, seq.frames
    if regions:
        res = render_contacts(
            meshes,
            regions,
            name("contacts"),
            translations=translations,
            fraction=0.4 if translations is not None else 0.0,
            title=title,
            view=view,
        )
        out["contacts"] = res["path"]
        out["contact_counts"], out["contact_areas"] = res["counts"], res["areas"]
    return out
