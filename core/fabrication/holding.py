"""How a design holds by its faces: the per-interface and per-design sliding share and smallest tooth
section (issue #10 item 7), and the ranking key of valid candidates (lengths mm, areas mm^2).

Measured on the final parts' classified contact regions (core.fabrication.faces.interface_metrics, from
a core.verify report), so it judges the geometry that is built, not the search's proxies.

* Sliding share of an interface: sliding contact area / all contact area of that part pair.  A joint
  held by nubs (small keys on a large mitred face) has a small share; a finger or tenon joint whose
  walls cover most of the interface a large one.
* The design's sliding share: all interfaces' sliding area / all their contact area (area-weighted),
  and its worst interface's share (`min_sliding_share`).
* Smallest tooth section: the narrowest contact region's width over all interfaces (a tooth whose side
  or cap is that narrow is that narrow; interface_metrics' `min_section_width`).
"""

from __future__ import annotations

from typing import Any

from core.fabrication.faces import interface_metrics

SHARE_STEP = 0.01  # shares closer than this (1 point) rank as equal, so the section decides between them
# valid candidates the pipeline builds and ranks by holding_key.  1: each extra one costs a full realization
# and verification (the design's time doubles) and on bench/bench_sliding.py it changed no choice; stability
# ranking (RANK_CANDIDATES) builds several, and then holding orders them (docs/design.md section 15)
HOLD_CANDIDATES = 1


def holding_section(report) -> dict[str, Any]:
    """The `holding` section of design.json (parts 1-based):

    interfaces:         per part pair in contact: parts, area, sliding_area, separating_area, blocking_area,
                        sliding_share, regions, min_section_width (mm), min_section_area (mm^2);
    area, sliding_area: totals over the interfaces (mm^2);
    sliding_share:      sliding_area / area (None when nothing touches or a region is unclassified);
    min_sliding_share:  the worst interface's share;
    min_section_width:  the smallest tooth section over all interfaces (mm).

    report: a MotionReport from core.verify of the final parts."""
    rows = interface_metrics(report)
    out_rows = [{**m, "parts": [m["parts"][0] + 1, m["parts"][1] + 1]} for m in rows]
    area = sum(m["area"] for m in rows)
    sliding = sum(m["sliding_area"] for m in rows)
    shares = [m["sliding_share"] for m in rows]
    classified = bool(rows) and all(s is not None for s in shares)
    return {
        "interfaces": out_rows,
        "area": area,
        "sliding_area": sliding,
        "sliding_share": sliding / area if classified and area > 0 else None,
        "min_sliding_share": min(shares) if classified else None,
        "min_section_width": min((m["min_section_width"] for m in rows), default=None),
        "unit": "mm, mm^2 (contact regions of the final parts)",
    }


def holding_key(section: dict[str, Any]) -> tuple[float, float]:
    """Sort key of a valid candidate, lower is better: the larger sliding share first (in steps of
    SHARE_STEP), then the wider smallest tooth section.  A candidate without a share ranks last."""
    share = section.get("sliding_share")
    width = section.get("min_section_width")
    return (-round(share / SHARE_STEP) if share is not None else 1.0, -(width if width is not None else 0.0))


def holding_summary(section: dict[str, Any] | None) -> list[str]:
    """Lines of the human summary: the design's share and section, then one line per interface."""
    if not section or section.get("sliding_share") is None:
        return []
    lines = [
        f"holding: {100 * section['sliding_share']:.0f} % of the contact area slides "
        f"({section['sliding_area']:.0f} of {section['area']:.0f} mm^2; worst interface "
        f"{100 * section['min_sliding_share']:.0f} %), smallest tooth section "
        f"{section['min_section_width']:.3g} mm"
    ]
    for m in section["interfaces"]:
        lines.append(
            f"  parts {m['parts'][0]}-{m['parts'][1]}: {100 * m['sliding_share']:.0f} % sliding "
            f"({m['sliding_area']:.0f} of {m['area']:.0f} mm^2), smallest section "
            f"{m['min_section_width']:.3g} mm"
        )
    return lines
