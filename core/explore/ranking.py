"""Objectives, the Pareto set over them, and the order of the best designs.

An objective is a metric column and a sense.  Only valid designs that have every objective's metric
take part (a metric a run lacks, such as setups without the cnc3 process, leaves the row out).
"""

from __future__ import annotations

from typing import Any

from core.errors import InputError

# objective name -> (metric column, +1 to maximise / -1 to minimise, what it means)
OBJECTIVES: dict[str, tuple[str, int, str]] = {
    "sliding_area": ("sliding_area", +1, "sliding contact area (mm^2), larger is better"),
    "contact_area": ("contact_area", +1, "all contact area (mm^2), larger is better"),
    "time": ("design_time", -1, "seconds core.design took, smaller is better"),
    "thin": ("thin_parts", -1, "parts with material thinner than tau, fewer is better"),
    "min_thickness": ("min_thickness", +1, "thinnest wall (mm), larger is better"),
    "thin_excess": ("thin_excess", -1, "thin share over the input's, smaller is better"),
    "setups": ("setups", -1, "cnc3 setups over all parts, fewer is better"),
    "mu_star": ("mu_star", -1, "least friction that holds it, smaller is better"),
    "holds": ("holds", +1, "holds under gravity (stability), true is better"),
}
DEFAULT_OBJECTIVES = ("sliding_area", "time")
NEEDS = {"setups": ("process", "cnc3")}  # objectives measured only with an option


def parse_objectives(text: str | list[str] | None, options: dict[str, Any] | None = None) -> list[str]:
    """Objective names from "a,b" (or a list); InputError for an unknown one or one the run cannot measure."""
    if text is None:
        return list(DEFAULT_OBJECTIVES)
    names = [n.strip() for n in (text.split(",") if isinstance(text, str) else text) if n.strip()]
    if not names:
        raise InputError(f"--objective is empty; give one or more of {', '.join(OBJECTIVES)}")
    for n in names:
        if n not in OBJECTIVES:
            raise InputError(f"--objective: unknown objective {n!r}; choose from {', '.join(OBJECTIVES)}")
        if n in NEEDS:
            key, value = NEEDS[n]
            have = (options or {}).get(key)
            if have != value:
                raise InputError(f"--objective {n} needs --{key} {value}")
    if len(set(names)) != len(names):
        raise InputError(f"--objective {','.join(names)} names an objective twice")
    return names


def _cost(row: dict[str, Any], objectives: list[str]) -> tuple[float, ...] | None:
    """The row's objective values as costs (smaller is better), or None if it cannot be ranked."""
    if not row.get("valid"):
        return None
    out = []
    for name in objectives:
        column, sense, _ = OBJECTIVES[name]
        v = row.get(column)
        if v is None:
            return None
        out.append(-sense * float(v))
    return tuple(out)


def pareto(rows: list[dict[str, Any]], objectives: list[str]) -> list[dict[str, Any]]:
    """The rows no other row dominates (at least as good in every objective, better in one), best first
    (lexicographic in the order the objectives were given); exact ties keep one row each."""
    scored = [(c, r) for r in rows if (c := _cost(r, objectives)) is not None]
    front = []
    for c, r in scored:
        dominated = any(all(x <= y for x, y in zip(o, c)) and any(x < y for x, y in zip(o, c)) for o, _ in scored)
        if not dominated:
            front.append((c, r))
    front.sort(key=lambda cr: (cr[0], cr[1]["id"]))
    return [r for _, r in front]


def fronts(rows: list[dict[str, Any]], objectives: list[str]) -> list[list[dict[str, Any]]]:
    """Successive Pareto fronts: the Pareto set, then the Pareto set of the rest, ... (each best first)."""
    left = list(rows)
    out = []
    while True:
        front = pareto(left, objectives)
        if not front:
            return out
        out.append(front)
        ids = {r["id"] for r in front}
        left = [r for r in left if r["id"] not in ids]


def best(rows: list[dict[str, Any]], objectives: list[str]) -> dict[str, Any] | None:
    """The best row (lexicographic in the objectives, so a member of the Pareto set), or None if no row
    can be ranked.  Linear in the rows: the progress line asks after every result."""
    scored = [(c, r["id"], r) for r in rows if (c := _cost(r, objectives)) is not None]
    return min(scored, key=lambda x: (x[0], x[1]))[2] if scored else None


def _num(v: float) -> str:
    return f"{v:.0f}" if abs(v) >= 1000 else f"{v:.4g}"


UNITS = {"sliding_area": " mm2", "contact_area": " mm2", "time": " s", "min_thickness": " mm"}


def describe(row: dict[str, Any], objectives: list[str], sep: str = ", ") -> str:
    """ "sliding_area 1234 mm2, time 8.1 s" for a row."""
    parts = []
    for name in objectives:
        v = row.get(OBJECTIVES[name][0])
        text = "-" if v is None else (_num(v) if isinstance(v, float) else str(v))
        parts.append(f"{name} {text}{UNITS.get(name, '') if v is not None else ''}")
    return sep.join(parts)
