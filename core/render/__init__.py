"""Headless pictures of assemblies (PNG): assembled, exploded, disassembly sequence, contact classes.

from core.render import render_assembled, render_exploded, render_sequence, render_contacts
"""

from __future__ import annotations

from core.render.views import (
    SequenceImages,
    polygon_area,
    render_assembled,
    render_contacts,
    render_exploded,
    render_sequence,
)

__all__ = [
    "render_assembled",
    "render_exploded",
    "render_sequence",
    "render_contacts",
    "SequenceImages",
    "polygon_area",
]
