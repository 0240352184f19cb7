"""Where a part's dogbones are, in one line of the CLI summary: grouped by the mate they face and their axis,
each group a run of corners along one edge (its fixed coordinates and the span of the one that varies).
design.json's parts[i]["machining"]["dogbones"] has every corner."""

from __future__ import annotations

from typing import Any

import numpy as np

SAME_MM = 0.01  # corners of one group within this along a coordinate share it (rounding of the records)


def dogbone_line(part: int, dogbones: list[dict[str, Any]]) -> str:
    """'dogbones N: n1 at the edge with part j (x 0, z 400, y 37.4 .. 262.6), ...; axis [1, 0, 0]' for part
    `part` (1-based), the axis once where every group shares it; '' without dogbones."""
    if not dogbones:
        return ""
    groups: dict[tuple, list[np.ndarray]] = {}
    for d in dogbones:
        edge = [int(e) for e in d["edge"]]
        mate = edge[1] if edge[0] == part else edge[0]
        axis = tuple(float(a) + 0.0 for a in np.round(d["axis"], 3))  # + 0.0: no -0 in the line
        groups.setdefault((mate, axis), []).append(np.asarray(d["corner_mm"], dtype=float))
    axes = {axis for _, axis in groups}
    parts = []
    for (mate, axis), corners in sorted(groups.items()):
        where = _span(np.array(corners)) + ("" if len(axes) == 1 else f", axis {_vec(axis)}")
        parts.append(f"{len(corners)} at the edge with part {mate} ({where})")
    tail = f"; axis {_vec(next(iter(axes)))}" if len(axes) == 1 else ""
    return f"dogbones {len(dogbones)}: " + ", ".join(parts) + tail


def _span(corners: np.ndarray) -> str:
    """The corners' fixed coordinates and the span of the others ('x 0, z 400, y 37.4 .. 262.6')."""
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    fixed = [f"{'xyz'[k]} {_mm((lo[k] + hi[k]) / 2)}" for k in range(3) if hi[k] - lo[k] <= SAME_MM]
    spans = [f"{'xyz'[k]} {_mm(lo[k])} .. {_mm(hi[k])}" for k in range(3) if hi[k] - lo[k] > SAME_MM]
    return ", ".join(fixed + spans)


def _mm(v: float) -> str:
    text = f"{float(v) + 0.0:.1f}"  # 0.1 mm: where to look on the part, not a CAM coordinate
    return text[:-2] if text.endswith(".0") else text


def _vec(v) -> str:
    return "[" + ", ".join(f"{float(c) + 0.0:g}" for c in v) + "]"
