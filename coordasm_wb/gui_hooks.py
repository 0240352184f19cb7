"""What the App side (objects/, make/) asks of the GUI without importing a GUI module.

The GUI side installs its functions here once at start-up (InitGui.py -> gui_setup.install_hooks); under
freecadcmd nothing is installed and every call below does nothing, so App code runs unchanged headless.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


@dataclass
class GuiHooks:
    """paint_faces(obj, colours): per-face RGB (0..1, one per face of obj.Shape) on the object's view;
    attach_view_provider(obj): give an assembly our view provider (drawing nothing itself); process_events():
    let Qt redraw during a long recompute."""

    paint_faces: Callable[[object, list], None]
    attach_view_provider: Callable[[object], None]
    process_events: Callable[[], None]


_installed: GuiHooks | None = None


def install(hooks: GuiHooks) -> None:
    global _installed
    _installed = hooks


def paint_faces(obj, colours) -> None:
    """Colour obj's faces in the GUI (no-op headless)."""
    if _installed is not None:
        _installed.paint_faces(obj, list(colours))


def attach_view_provider(obj) -> None:
    """Give a new or restored assembly our view provider in the GUI (no-op headless)."""
    if _installed is not None:
        _installed.attach_view_provider(obj)


def process_events() -> None:
    """Let the GUI redraw (no-op headless)."""
    if _installed is not None:
        _installed.process_events()
