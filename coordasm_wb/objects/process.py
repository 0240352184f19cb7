"""The fabrication process properties of an assembly feature (Process, ToolRadius, MaxSetups) as
core.design keyword arguments.  The rules and their checks live in core.process.options."""

from __future__ import annotations

PROCESSES = ["default", "cnc3"]  # the first is the default of a new or migrated feature


def process_kwargs(obj) -> dict:
    """{} for the default process; cnc3: process, tool_radius (mm) and max_setups for core.design."""
    if str(obj.Process) != "cnc3":
        return {}
    return {"process": "cnc3", "tool_radius": float(obj.ToolRadius.Value), "max_setups": int(obj.MaxSetups)}
