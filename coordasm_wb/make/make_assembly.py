"""`make_assembly`: the scriptable form of the Create command (FreeCAD console and freecadcmd scripts)."""

from __future__ import annotations

import contextlib

import FreeCAD

from coordasm_wb import bridge, gui_hooks, presets


_OPEN: set[str] = set()  # documents with a `transaction` open: FreeCAD reports one pending only after a change


@contextlib.contextmanager
def transaction(doc, title: str):
    """One undo step for everything inside (unless the caller already has a transaction open)."""
    pending = doc.HasPendingTransaction if hasattr(doc, "HasPendingTransaction") else False
    own = doc.Name not in _OPEN and not pending
    if own:
        doc.openTransaction(title)
        _OPEN.add(doc.Name)
    try:
        yield
    except BaseException:
        if own:
            doc.abortTransaction()
        raise
    else:
        if own:
            doc.commitTransaction()
    finally:
        if own:
            _OPEN.discard(doc.Name)


def make_assembly(
    base,
    directions=None,
    *,
    preset: str | None = None,
    part_count: int = 5,
    teeth_per_pair: int | None = None,
    seed: int = 0,
    clearance: float = 0.0,
    fillet: float = 0.0,
    protected=None,
    name: str = "CoordinateMotionAssembly",
    recompute: bool = True,
    process: str = "default",
    tool_radius: float = 3.0,
    max_setups: int = 3,
    min_thickness: float = 0.0,
    allow_thin: bool = False,
    max_faces: int | None = None,
):
    """Create a coordinate-motion assembly feature on `base` and return it.

    base:        a Part object, PartDesign Body or Mesh object of the active document.
    directions:  one direction per part (App.Vector or (x, y, z)), (0, 0, 0) for a part that stays put; or
                 None and `preset`
                 ("Planar 3", "Tetrahedral 4", "Octahedral 6", "Spread n" with `part_count`).
    teeth_per_pair: most teeth per pair of neighbouring parts (default 3; core.api_args's bounds);
                 max_faces: its deprecated old name (DeprecationWarning).  seed: search seed.
    clearance, fillet: mm.  protected: [(object, ["Face3", ...]), ...] faces the cuts should avoid.
    process:     "default" or "cnc3" (tool_radius mm, max_setups per part; core.process.options checks them).
    min_thickness: mm, the thinnest material the cuts may leave (0: core's 2 % of the bounding-box diagonal);
                 allow_thin: keep a design that breaks that rule (Status and Report say where).
    recompute:   run the design now.  If it fails, the feature stays in the document with the reason in its
                 `Status` (and FreeCAD's error mark); fix a property and recompute.
    The parts are the feature's `Group` children, in part order.  One undo step (feature and parts).
    """
    if base is None or not hasattr(base, "Document"):
        raise ValueError("make_assembly needs a document object as base (a Part object, Body or Mesh)")
    if directions is None and preset is None:
        raise ValueError("give directions (one per part) or a preset: " + ", ".join(presets.PRESETS[:-1]))
    if directions is not None:
        dirs = bridge.vector_list(directions)
        if len(dirs) < 2:
            raise ValueError(f"{len(dirs)} direction(s) given; give one per part, at least 2")
        from coordasm_wb import env

        # core's one rule for directions; a zero direction is allowed: that part stays put
        env.require_stage("core.model.cones", "direction rules").check_directions(bridge.triples(dirs))
    if preset is not None and preset not in presets.PRESETS:
        raise ValueError(f"unknown preset {preset!r}; choose one of: {', '.join(presets.PRESETS)}")
    from coordasm_wb import env

    api_args = env.require_stage("core.api_args", "design options")
    teeth = api_args.teeth_per_pair_value(api_args.teeth_alias(teeth_per_pair, max_faces))  # InputError: ValueError
    if clearance < 0 or fillet < 0 or min_thickness < 0:
        raise ValueError("clearance, fillet and min_thickness are lengths in mm and cannot be negative")
    from coordasm_wb.objects.process import PROCESSES

    if process not in PROCESSES:
        raise ValueError(f"unknown process {process!r}; choose one of: {', '.join(PROCESSES)}")
    from coordasm_wb.objects.assembly import CoordinateMotionAssembly

    doc = base.Document
    with transaction(doc, "Create coordinate-motion assembly"):
        obj = doc.addObject("Part::FeaturePython", name)
        CoordinateMotionAssembly(obj)
        gui_hooks.attach_view_provider(obj)
        obj.Base = base
        obj.PartCount = int(part_count)
        if directions is not None:
            obj.Preset = presets.CUSTOM
            obj.Directions = dirs
        else:
            obj.Preset = preset
        obj.TeethPerPair = teeth
        obj.Seed = int(seed)
        obj.Clearance = float(clearance)
        obj.Fillet = float(fillet)
        obj.Process, obj.ToolRadius, obj.MaxSetups = str(process), float(tool_radius), int(max_setups)
        obj.MinThickness, obj.AllowThin = float(min_thickness), bool(allow_thin)
        if protected:
            obj.Protected = list(protected)
        if FreeCAD.GuiUp and base.ViewObject is not None:
            base.ViewObject.Visibility = False
        if recompute:  # inside the transaction: the parts it creates go away with the feature on undo
            recompute_assembly(obj)
    return obj


def recompute_assembly(obj) -> bool:
    """Recompute `obj` now; True on success.  A failure is in obj.Status (and printed), the document intact."""
    obj.touch()
    obj.Document.recompute([obj])
    ok = "Invalid" not in obj.State
    if not ok:
        FreeCAD.Console.PrintWarning(f"CoordAsm: {obj.Label} did not recompute: {obj.Status}\n")
    return ok
