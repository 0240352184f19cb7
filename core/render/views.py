"""The pictures of a design (paper Figs. 1, 4, 12): assembled, exploded, disassembly sequence, contacts.

Inputs are plain: build123d solids (their `.color` and `.label` are used when set; or PartMeshes from
`core.render.geometry.tessellate_parts`, to tessellate once for several pictures), one translation
vector per part in mm per unit of motion (the part's disassembly direction, magnitude included), and
output PNG paths.  Everything renders off screen (VTK with EGL), no display needed.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from core.colours import CONTACT_COLOURS
from core.errors import InputError
from core.geometry.tessellation import PartMesh
from core.render.geometry import (
    assembly_diagonal,
    check_translations,
    choose_view,
    explode_scale,
    extent_along,
    tessellate_parts,
)
from core.render.scene import Scene, montage, write_png

WIDTH, HEIGHT = 900, 700


def _arrow_for(scene: Scene, mesh: PartMesh, t: np.ndarray, t_max: float, diag: float) -> None:
    """Arrow just outside the part, along its motion, length growing with the part's speed."""
    speed = float(np.linalg.norm(t))
    if speed == 0.0:
        return
    u = t / speed
    c = mesh.centroid
    start = c + u * (extent_along(mesh, c, u) + 0.03 * diag)
    length = diag * (0.08 + 0.14 * speed / t_max)
    dark = tuple(0.55 * np.asarray(mesh.color))
    scene.add_arrow(start, u * length, dark)


def _title(scene: Scene, title: str | None, height: int) -> None:
    if title:
        scene.add_text(title, 14, height - 34, size=22, bold=True)


def render_assembled(
    parts, path, *, title: str | None = None, width: int = WIDTH, height: int = HEIGHT, view=None
) -> str:
    """The assembled design, each part in its colour with its outline. Returns the PNG path."""
    meshes = tessellate_parts(parts)
    scene = Scene(width, height)
    for m in meshes:
        scene.add_mesh(m)
    _title(scene, title, height)
    if view is not None:
        scene.frame(view=view)
    return write_png(scene.render_array(), path)


def render_exploded(
    parts,
    translations,
    path,
    *,
    fraction: float = 0.45,
    arrows: bool = True,
    title: str | None = None,
    width: int = WIDTH,
    height: int = HEIGHT,
    view=None,
) -> str:
    """Parts moved along their translations so the fastest moves `fraction` of the assembly diagonal."""
    meshes = tessellate_parts(parts)
    t = check_translations(translations, len(meshes))
    diag = assembly_diagonal(parts)
    s = explode_scale(t, diag, fraction)
    scene = Scene(width, height)
    t_max = float(np.max(np.linalg.norm(t, axis=1)))
    for m, ti in zip(meshes, t):
        moved = m.moved(s * ti)
        scene.add_mesh(moved)
        if arrows:
            _arrow_for(scene, moved, ti, t_max, diag)
    _title(scene, title, height)
    scene.frame(view=choose_view(t) if view is None else view)
    return write_png(scene.render_array(), path)


@dataclass
class SequenceImages:
    """Paths of a rendered disassembly sequence: one strip with every frame, and each frame alone."""

    strip: str
    frames: list[str] = field(default_factory=list)
    motion: list[float] = field(default_factory=list)  # motion parameter s of each frame


def render_sequence(
    parts,
    translations,
    path,
    *,
    frames: int = 4,
    fraction: float = 0.6,
    columns: int | None = None,
    title: str | None = None,
    width: int = 640,
    height: int = 520,
    view=None,
) -> SequenceImages:
    """Disassembly sequence: `frames` states from assembled to apart, with arrows for the motion.

    Writes `path` (all frames side by side) and `<stem>_NN.png` per frame, all framed by one camera so
    the motion reads across frames.
    """
    if not isinstance(frames, int) or frames < 2:
        raise InputError(f"a sequence needs at least 2 frames, got {frames!r}")
    meshes = tessellate_parts(parts)
    t = check_translations(translations, len(meshes))
    diag = assembly_diagonal(parts)
    s_max = explode_scale(t, diag, fraction)
    t_max = float(np.max(np.linalg.norm(t, axis=1)))
    svals = [s_max * k / (frames - 1) for k in range(frames)]
    scenes = []
    for k, s in enumerate(svals):
        scene = Scene(width, height)
        for m, ti in zip(meshes, t):
            moved = m.moved(s * ti)
            scene.add_mesh(moved)
            if k < frames - 1:  # the last frame shows the parts apart, no more motion to announce
                _arrow_for(scene, moved, ti, t_max, diag)
        label = f"{k + 1}/{frames}" if k else f"1/{frames}  assembled"
        scene.add_text(label, 12, 12, size=18)
        if title and k == 0:
            _title(scene, title, height)
        scenes.append(scene)
    points = np.vstack([sc.content_points() for sc in scenes])
    images = []
    view = choose_view(t) if view is None else view
    for sc in scenes:
        sc.frame(points=points, view=view)
        images.append(sc.render_array())
    stem, _ = os.path.splitext(os.fspath(path))
    frame_paths = [write_png(im, f"{stem}_{k:02d}.png") for k, im in enumerate(images)]
    cols = columns or (frames if frames <= 5 else int(np.ceil(frames / 2)))
    strip = write_png(montage(images, cols), path)
    return SequenceImages(strip, frame_paths, svals)


def mesh_area(vertices, triangles) -> float:
    """Area of a triangle mesh in mm^2."""
    v = np.asarray(vertices, float)
    t = np.asarray(triangles, np.int64)
    return 0.5 * float(np.linalg.norm(np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]), axis=1).sum())


def polygon_area(points) -> float:
    """Area of a planar polygon (n, 3) in mm^2 (vector area, so any planar simple polygon works)."""
    p = np.asarray(points, float).reshape(-1, 3)
    if len(p) < 3:
        return 0.0
    c = p.mean(axis=0)
    q = p - c
    return 0.5 * float(np.linalg.norm(np.cross(q, np.roll(q, -1, axis=0)).sum(axis=0)))


def _parse_contacts(contacts):
    out = []
    for k, entry in enumerate(contacts):
        if len(entry) not in (2, 3):
            raise InputError(
                f"contact {k}: expected (points, class) or (points, class, (i, j)), got {len(entry)} items"
            )
        cls = str(entry[1])
        if cls not in CONTACT_COLOURS:
            raise InputError(f"contact {k}: unknown class {cls!r}; use one of {', '.join(CONTACT_COLOURS)}")
        if isinstance(entry[0], tuple) and len(entry[0]) == 2:  # (vertices, triangles): the exact region
            v, t = np.asarray(entry[0][0], float), np.asarray(entry[0][1], np.int64)
            if v.ndim != 2 or v.shape[1] != 3 or t.ndim != 2 or t.shape[1] != 3 or len(t) == 0:
                raise InputError(f"contact {k}: a region mesh must be (vertices (n, 3), triangles (m, 3))")
            pts = (v, t)
        else:
            pts = np.asarray(entry[0], float)
            if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 3:
                raise InputError(f"contact {k}: polygon must be (n >= 3, 3) points, got shape {pts.shape}")
        owners = tuple(int(i) for i in entry[2]) if len(entry) == 3 and entry[2] is not None else None
        out.append((pts, cls, owners))
    return out


def render_contacts(
    parts,
    contacts,
    path,
    *,
    translations=None,
    fraction: float = 0.0,
    opacity: float = 0.2,
    title: str | None = None,
    width: int = WIDTH,
    height: int = HEIGHT,
    view=None,
) -> dict:
    """Contact regions coloured by class (sliding green, separating blue, blocking red), parts see-through.

    contacts: list of (polygon points (n, 3) mm, class) or (points, class, (part_i, part_j)) with
    0-based part indices; instead of a polygon, a region may be given exactly as a triangle mesh
    (vertices (n, 3), triangles (m, 3)).  With translations and fraction > 0 the parts are drawn exploded and each
    region is drawn on both of its parts.  Returns {"path", "counts", "areas"} (areas in mm^2).
    """
    meshes = tessellate_parts(parts)
    regions = _parse_contacts(contacts)
    scene = Scene(width, height)
    offsets = np.zeros((len(meshes), 3))
    if translations is not None and fraction > 0.0:
        t = check_translations(translations, len(meshes))
        offsets = explode_scale(t, assembly_diagonal(parts), fraction) * t
    for m, off in zip(meshes, offsets):
        pale = tuple(0.55 + 0.45 * np.asarray(m.color))
        scene.add_mesh(m.moved(off), opacity=opacity, color=pale)
    counts = {c: 0 for c in CONTACT_COLOURS}
    areas = {c: 0.0 for c in CONTACT_COLOURS}
    for geom, cls, owners in regions:
        counts[cls] += 1
        is_mesh = isinstance(geom, tuple)
        areas[cls] += mesh_area(*geom) if is_mesh else polygon_area(geom)
        shifts = [np.zeros(3)]
        if owners is not None and np.any(offsets):
            for i in owners:
                if not 0 <= i < len(meshes):
                    raise InputError(f"contact names part {i + 1} but the assembly has {len(meshes)} parts")
            shifts = [offsets[i] for i in owners]
        for off in shifts:
            if is_mesh:
                scene.add_mesh(PartMesh(geom[0] + off, geom[1], color=CONTACT_COLOURS[cls], label=cls), on_top=True)
            else:
                scene.add_polygon(geom + off, CONTACT_COLOURS[cls])
    y = 14
    for cls in reversed(list(CONTACT_COLOURS)):
        scene.add_text(
            f"{cls}: {counts[cls]} regions, {areas[cls]:.0f} mm\u00b2",
            14,
            y,
            size=18,
            color=CONTACT_COLOURS[cls],
            bold=True,
        )
        y += 26
    _title(scene, title, height)
    if view is None and translations is not None:
        view = choose_view(check_translations(translations, len(meshes)))
    if view is not None:
        scene.frame(view=view)
    out = write_png(scene.render_array(), path)
    return {"path": out, "counts": counts, "areas": areas}
