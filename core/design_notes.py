"""What a user must be told beside a design's verdict: how many requested fillets were made, and the
notes and warnings (one line each) the CLI prints on stderr.

A design whose every requested fillet failed is still kinematically valid, but it is not what was asked
for: the summary then carries a warning, and the CLI prints it, so "valid" never stands alone.
"""

from __future__ import annotations

from typing import Any


def fillet_outcome(record: dict[str, Any]) -> dict[str, Any] | None:
    """{"radius", "requested_edges", "filleted_edges", "failed_edges"} of the realization's fillet step,
    or None when no fillet was asked for (or nothing was realized)."""
    checks = (record.get("realization") or {}).get("checks") or {}
    fil = checks.get("fillet")
    if not fil:
        return None
    requested = sum(int(p.get("candidates", 0)) for p in fil.get("per_part", []))
    done = int(fil.get("filleted_edges", 0))
    return {
        "radius": float(fil["radius"]),
        "requested_edges": requested,
        "filleted_edges": done,
        "failed_edges": max(requested - done, 0),
    }


def design_warnings(record: dict[str, Any]) -> list[str]:
    """One-line warnings about a design (empty when there is nothing to warn about)."""
    out = list((record.get("inputs", {}).get("shape_info") or {}).get("notes", []))
    fil = fillet_outcome(record)
    if fil and fil["requested_edges"] and not fil["filleted_edges"]:
        out.append(
            f"warning: every requested fillet failed ({fil['requested_edges']} edges at "
            f"{fil['radius']:g} mm): the parts have sharp edges; try a smaller --fillet"
        )
    elif fil and fil["failed_edges"]:
        out.append(
            f"warning: {fil['failed_edges']} of {fil['requested_edges']} requested fillets failed "
            f"at {fil['radius']:g} mm (see design.json realization.checks.fillet)"
        )
    return out
