"""Pictures of a stability report: contact forces on the parts, and the range of up directions that hold.

* `render_contact_forces`: parts see-through; at every contact point that carries force an arrow along the
  force on the part the contact normal points into (so a floor pushes up), its length and colour
  (blue low -> red high) growing with the force; the verdict line on top.
* `render_tilt_range`: an equirectangular map of up directions (longitude, latitude of u): green where the
  assembly holds without friction, red where it does not; the design's up is a black star.  With a unique
  motion the closed form decides each cell (u . T >= 0) and the boundary great circle is drawn.
"""

from __future__ import annotations

import numpy as np

from core.colours import force_colour
from core.physics.stability import StabilityReport, verdict_line
from core.physics.tilt import sphere_map
from core.render.geometry import assembly_diagonal, tessellate_parts
from core.render.scene import Scene, write_png

WIDTH, HEIGHT = 900, 700


def render_contact_forces(parts, report: StabilityReport, path, *, title: str | None = None, view=None) -> str:
    """Force arrows at the contact points that carry force.  Returns the PNG path."""
    meshes = tessellate_parts(parts)
    scene = Scene(WIDTH, HEIGHT)
    for m in meshes:
        scene.add_mesh(m, opacity=0.25, color=tuple(0.55 + 0.45 * np.asarray(m.color)))
    forces, index, setting = report.forces, report.force_index, report.setting
    diag = assembly_diagonal(parts)
    n_arrows = 0
    if forces is not None and setting is not None and len(index):
        pc = setting.contacts
        vec = forces.normal[:, None] * pc.normals[index] + forces.tangential
        mag = np.linalg.norm(vec, axis=1)
        top = float(mag.max()) if len(mag) else 0.0
        for k in np.flatnonzero(forces.carrying()):
            rel = mag[k] / top if top > 0 else 0.0
            length = diag * (0.05 + 0.2 * rel)
            u = vec[k] / mag[k]
            # the arrow ends at the contact point: the push into the part
            scene.add_arrow(pc.positions[index[k]] - u * length, u * length, force_colour(rel))
            n_arrows += 1
    d = report.to_dict()
    scene.add_text(verdict_line(d), 14, 40, size=20, bold=True)
    scene.add_text(
        f"{n_arrows} contact points carry force (arrow: force on the part it points into, blue low, red high)",
        14,
        14,
        size=16,
    )
    if title:
        scene.add_text(title, 14, HEIGHT - 34, size=22, bold=True)
    if view is not None:
        scene.frame(view=view)
    return write_png(scene.render_array(), path)


def render_tilt_range(report: StabilityReport, path, *, title: str | None = None) -> str:
    """The sphere map of up directions that hold without friction.  Returns the PNG path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    setting = report.setting
    total = None
    if report.motion_unique and report.motion is not None:
        v = report.motion[:, :3] + np.cross(report.motion[:, 3:], setting.centroid)
        total = (setting.mass[:, None] * v)[setting.free].sum(axis=0)
    lat, lon, holds = sphere_map(setting, total)
    fig, ax = plt.subplots(figsize=(9, 5), dpi=100)
    ax.pcolormesh(
        lon,
        lat,
        holds.astype(float),
        cmap=ListedColormap([(0.85, 0.3, 0.3), (0.35, 0.75, 0.4)]),
        vmin=0,
        vmax=1,
        shading="nearest",
    )
    if total is not None and np.linalg.norm(total) > 0:
        # the boundary u . T = 0, as the zero contour of u . T on a fine grid
        la, lo = np.meshgrid(
            np.radians(np.linspace(-90, 90, 181)), np.radians(np.linspace(-180, 180, 361)), indexing="ij"
        )
        dot = np.cos(la) * np.cos(lo) * total[0] + np.cos(la) * np.sin(lo) * total[1] + np.sin(la) * total[2]
        ax.contour(np.degrees(lo), np.degrees(la), dot, levels=[0.0], colors="k", linewidths=1.2)
    up = report.up
    ax.plot(
        np.degrees(np.arctan2(up[1], up[0])),
        np.degrees(np.arcsin(np.clip(up[2], -1, 1))),
        "k*",
        ms=16,
        label="the design's up",
    )
    margin = report.tilt_margin_deg
    ax.set_title(
        (title + ": " if title else "")
        + "up directions that hold without friction (green)"
        + ("" if margin is None else f"; margin {margin:.1f} deg")
    )
    ax.set_xlabel("longitude of up (deg, from +x towards +y)")
    ax.set_ylabel("latitude of up (deg, +z = 90)")
    ax.set_xlim(-180, 180)
    ax.set_ylim(-90, 90)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(str(path))
    plt.close(fig)
    return str(path)
