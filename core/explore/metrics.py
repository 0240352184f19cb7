"""The metrics of one finished design, read from its DesignResult record (design.json).

A metric the record does not hold (a process or a check that this build or this run does not have) is
None, never a guess: setups/cuttable need the cnc3 process; mu*/holds come from the design's stability
section (up +Z unless `up` is given).
Areas in mm^2, lengths in mm, shares as fractions of surface area, times in s.
"""

from __future__ import annotations

from typing import Any

# every metric column of the results table, with its type ("bool", "int", "float", "str")
METRIC_TYPES: dict[str, str] = {
    "valid": "bool",
    "reason": "str",
    "sliding_area": "float",  # mm^2, sum of the sliding contact regions of the final parts
    "contact_area": "float",  # mm^2, all contact regions
    "n_contacts": "int",  # point contacts classified by the verifier
    "thin_ok": "bool",  # the realization's thickness check passed
    "thin_parts": "int",  # parts with material thinner than tau
    "min_thickness": "float",  # mm, thinnest sampled wall below tau (null: none thinner)
    "thin_excess": "float",  # largest share of a part thinner than tau, over the input's share
    "setups": "int",  # cnc3: setups over all parts
    "max_setups": "int",  # cnc3: setups of the part that needs most
    "cuttable": "bool",  # cnc3: the machining check passed
    "mu_star": "float",  # stability: least friction coefficient that holds the design
    "holds": "bool",  # stability: the design holds under gravity along -up
    "design_time": "float",  # s, core.design's own total
}


def _dig(d: Any, *keys: str) -> Any:
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


def _contact_metrics(verification: dict | None) -> dict[str, Any]:
    regions = _dig(verification, "regions")
    if not isinstance(regions, list):
        return {}
    sliding = sum(float(r.get("area", 0.0)) for r in regions if r.get("class") == "sliding")
    total = sum(float(r.get("area", 0.0)) for r in regions)
    return {"sliding_area": sliding, "contact_area": total, "n_contacts": _dig(verification, "contacts", "total")}


def _thin_metrics(record: dict) -> dict[str, Any]:
    out: dict[str, Any] = {}
    th = _dig(record, "realization", "checks", "thickness")
    if isinstance(th, dict) and th.get("ran", True):
        # rays stop at tau, so a part's min_thickness exists only where it has material thinner than tau
        mins = [
            p["min_thickness"]
            for p in th.get("parts") or []
            if isinstance(p, dict) and p.get("min_thickness") is not None
        ]
        out.update(
            thin_ok=th.get("ok"), thin_parts=len(th.get("thin_parts") or []), min_thickness=min(mins) if mins else None
        )
    # the thin-material rule (share above the input's), where the record has it
    thin = record.get("thin_material") or _dig(record, "realization", "checks", "thin_material")
    if isinstance(thin, dict):
        excess = [
            p.get("excess") for p in thin.get("parts") or [] if isinstance(p, dict) and p.get("excess") is not None
        ]
        if excess:
            out["thin_excess"] = max(float(e) for e in excess)
        if thin.get("ok") is not None:
            out["thin_ok"] = bool(thin["ok"])
    return out


def _machining_metrics(record: dict) -> dict[str, Any]:
    per_part = [p.get("machining") for p in record.get("parts") or [] if isinstance(p, dict)]
    counts = [len(m["setups"]) for m in per_part if isinstance(m, dict) and isinstance(m.get("setups"), list)]
    out: dict[str, Any] = {}
    if counts:
        out.update(setups=sum(counts), max_setups=max(counts))
    ok = _dig(record, "machining", "ok")
    if ok is not None:
        out["cuttable"] = bool(ok)
    return out


def _stability_metrics(record: dict) -> dict[str, Any]:
    st = record.get("stability")
    if not isinstance(st, dict):
        return {}
    return {"mu_star": st.get("min_friction"), "holds": st.get("holds")}


def metrics_of(record: dict, valid: bool, reason: str) -> dict[str, Any]:
    """Every metric of METRIC_TYPES (None where the record has none) for a design record."""
    out: dict[str, Any] = {name: None for name in METRIC_TYPES}
    out.update(valid=bool(valid), reason=str(reason), design_time=_dig(record, "timings", "total"))
    if valid:
        out.update(_contact_metrics(record.get("verification")))
        out.update(_thin_metrics(record))
        out.update(_machining_metrics(record))
        out.update(_stability_metrics(record))
    return {k: out[k] for k in METRIC_TYPES}
