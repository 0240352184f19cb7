"""The thin-material rule's properties of an assembly feature (MinThickness, AllowThin) as core.design keyword
arguments, and the hint a refused design gets.  The rule and its checks live in core.fabrication.thickness."""

from __future__ import annotations


def thin_kwargs(obj) -> dict:
    """min_thickness (mm; absent for 0: core's 2 % of the diagonal) and allow_thin (absent when off)."""
    out: dict = {}
    if float(obj.MinThickness.Value) > 0:
        out["min_thickness"] = float(obj.MinThickness.Value)
    if bool(obj.AllowThin):
        out["allow_thin"] = True
    return out


def thin_hint(obj, reason: str) -> str:
    """`reason` led by what to change when the thin-material rule refused the design, else unchanged."""
    if "thin material" not in reason:  # core is importable only when it designed (its refusals say so)
        return reason
    from core.fabrication.thickness import refused_by_thin_rule

    if not refused_by_thin_rule(reason):
        return reason
    tau = float(obj.MinThickness.Value)
    now = f"{tau:g} mm" if tau > 0 else "0: 2 % of the diagonal"
    return (
        f"the thin-material rule refused the parts: lower MinThickness (now {now}) or set AllowThin to keep "
        f"them thin; {reason}"
    )


def thin_note(report: dict) -> str:
    """' (thin material allowed by AllowThin in part(s) [..])' for a kept design that breaks the rule, else ''."""
    thin = report.get("thin_material") or {}
    if not thin or thin.get("ok", True):
        return ""
    return f" (thin material allowed by AllowThin in part(s) {thin.get('thin_parts')})"
