"""The parametric coordinate-motion assembly: a Part::FeaturePython with the group extension.

Inputs are properties (base solid, directions, options); a recompute runs `core.design` and reshapes one
child Part::Feature per part (named and coloured).  The module path and class name are written into saved
files (``module="coordasm_wb.objects.assembly" class="CoordinateMotionAssembly"``): keep them stable.
"""

from __future__ import annotations

import json
import time
import traceback

import FreeCAD
import Part

from coordasm_wb import bridge, gui_hooks, presets
from coordasm_wb.objects.failure import failure_texts
from coordasm_wb.objects.process import process_kwargs
from coordasm_wb.objects.thin import thin_hint, thin_kwargs, thin_note
from coordasm_wb.objects import properties

TYPE = "CoordAsm::CoordinateMotionAssembly"


class CoordinateMotionAssembly:
    """Proxy of the assembly feature (App side)."""

    def __init__(self, obj):
        self.Type = TYPE
        self.Version = properties.SCHEMA_VERSION
        obj.Proxy = self
        _watch_deletions()
        if not obj.hasExtension("App::GroupExtensionPython"):
            obj.addExtension("App::GroupExtensionPython")
        self._updating = True  # no preset reactions while the properties are being added
        try:
            properties.ensure_assembly_properties(obj)
        finally:
            self._updating = False
        if obj.Preset != presets.CUSTOM:
            self._set_directions_from_preset(obj)

    # --- persistence: 0.20 calls __getstate__/__setstate__, 0.21+ dumps/loads.  Plain data only.
    def dumps(self):
        return {"Type": TYPE, "Version": properties.SCHEMA_VERSION}

    def loads(self, state):
        self.Type = TYPE
        self.Version = (state or {}).get("Version", 0) if isinstance(state, dict) else 0
        self._updating = False
        return None

    __getstate__ = dumps
    __setstate__ = loads

    def onDocumentRestored(self, obj):
        self._updating = True
        try:
            properties.ensure_assembly_properties(obj)  # files from older versions get the new properties
            for child in parts_of(obj):
                properties.ensure_part_properties(child)
        finally:
            self._updating = False
        self.Version = properties.SCHEMA_VERSION
        _watch_deletions()
        _attach_view_providers(obj)

    # --- parameters
    def onChanged(self, obj, prop):
        if getattr(self, "_updating", False) or "Restore" in obj.State:
            return
        if prop in ("Preset", "PartCount") and hasattr(obj, "Preset") and obj.Preset != presets.CUSTOM:
            self._set_directions_from_preset(obj)
        elif prop == "Directions" and hasattr(obj, "Preset") and obj.Preset != presets.CUSTOM:
            # a hand-edited direction list is no longer the preset
            if bridge.triples(obj.Directions) != _preset_triples(obj):
                self._updating = True
                try:
                    obj.Preset = presets.CUSTOM
                finally:
                    self._updating = False

    def _set_directions_from_preset(self, obj):
        self._updating = True
        try:
            obj.Directions = bridge.vector_list(_preset_triples(obj))
            obj.PartCount = len(obj.Directions)
        finally:
            self._updating = False

    # --- recompute
    def execute(self, obj):
        """Run the design pipeline and reshape the children; on failure keep everything and say why."""
        t0 = time.perf_counter()
        progress = _Progress(f"CoordAsm: designing {obj.Label}")
        try:
            parts, report = _run_design(obj, progress)
            progress.step("updating the part objects")
            shapes = sync_children(obj, parts, report)
        except Exception as exc:
            progress.stop()
            status, full = failure_texts(exc, thin_hint(obj, _reason(exc)))
            obj.Valid = False
            obj.Status = "Failed: " + status
            FreeCAD.Console.PrintError(f"CoordAsm: {obj.Label}: {full}\n")
            FreeCAD.Console.PrintLog(traceback.format_exc())
            raise RuntimeError(status) from None  # FreeCAD marks the feature invalid with this text
        progress.stop()
        obj.Shape = Part.makeCompound(shapes)
        verdict = report.get("verification", {}) if isinstance(report.get("verification"), dict) else {}
        valid = bool(report.get("valid", verdict.get("unique_coordinate_motion", False)))
        obj.Valid = valid
        obj.Report = json.dumps(report, default=_json_default, sort_keys=True)
        seconds = time.perf_counter() - t0
        why = thin_hint(
            obj, properties.in_property_names(str(verdict.get("reason") or report.get("reason") or "see Report"))
        )
        obj.Status = f"{'Valid' if valid else 'Not valid'}: {len(shapes)} parts in {seconds:.2f} s" + (
            thin_note(report) if valid else f" ({why})"
        )


def _preset_triples(obj) -> list[list[float]]:
    return presets.preset_directions(obj.Preset, int(obj.PartCount))


def _reason(exc: BaseException) -> str:
    if isinstance(exc, ModuleNotFoundError) and (exc.name or "").startswith("core."):
        return (
            f"a stage of the design pipeline ({exc.name}) is not part of this checkout yet; update the "
            "checkout (git pull) and run `make setup`"
        )
    text = properties.in_property_names(str(exc).strip() or type(exc).__name__)
    if text.startswith("CoordAsm: "):
        text = text[len("CoordAsm: ") :]
    name = type(exc).__name__
    # core's input errors (InputError and its kinds) are ValueErrors whose text says it all
    return text if isinstance(exc, ValueError) or name in ("RuntimeError", "CoreUnavailable") else f"{name}: {text}"


def _json_default(o):
    try:
        import numpy as np

        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, np.generic):
            return o.item()
    except ImportError:
        pass
    if hasattr(o, "to_dict"):
        return o.to_dict()
    return str(o)


class _Progress:
    """FreeCAD's progress indicator (status bar in the GUI, console headless) plus timing lines in the log."""

    STEPS = 4

    def __init__(self, title: str):
        self._bar = None
        self._t = time.perf_counter()
        try:
            self._bar = FreeCAD.Base.ProgressIndicator()
            self._bar.start(title, self.STEPS)
        except Exception:  # no progress UI available: the log lines below still say what happens
            self._bar = None
        FreeCAD.Console.PrintLog(title + "\n")

    def step(self, what: str) -> None:
        FreeCAD.Console.PrintLog(f"CoordAsm: {what} (+{time.perf_counter() - self._t:.2f} s)\n")
        if self._bar is not None:
            self._bar.next()
        gui_hooks.process_events()

    def stop(self) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None


def _run_design(obj, progress: _Progress):
    """(list of build123d parts, report dict) from the feature's properties, via core's design pipeline."""
    from coordasm_wb import env

    # require_stage checks that the stage is our core's and says clearly when the venv lacks it
    pipeline = env.require_stage("core.pipeline", "design pipeline")
    directions = bridge.triples(obj.Directions)
    if len(directions) < 2:
        raise ValueError(
            f"{len(directions)} direction(s) given; an assembly needs one direction per part, at "
            "least 2 (pick a preset or add rows in the direction table)"
        )
    progress.step("reading the base shape")
    protect = protected_faces(obj)
    kwargs = dict(
        teeth_per_pair=int(obj.TeethPerPair),
        seed=int(obj.Seed),
        clearance=float(obj.Clearance.Value),
        fillet=float(obj.Fillet.Value),
    )
    if protect:
        kwargs["protect"] = protect
    kwargs.update(process_kwargs(obj))
    kwargs.update(thin_kwargs(obj))
    if obj.Members:  # a joint: one part per member (coordasm_wb.make.make_joint)
        from coordasm_wb.make.make_joint import design_joint

        progress.step(f"designing {len(directions)} parts from the members")
        result = design_joint(obj.Members, directions, kwargs)
    else:
        with bridge.design_input(obj.Base) as shape:
            progress.step(f"designing {len(directions)} parts (kinematic search, realization, verification)")
            try:
                result = pipeline.design(shape, directions, **kwargs)
            except pipeline.DesignFailed as exc:
                raise RuntimeError(f"no valid design: {exc}") from exc
    parts = list(result.parts)
    if not parts:
        raise RuntimeError(f"the design pipeline returned no parts ({result.reason})")
    report = dict(result.record)
    report["valid"] = bool(result.valid)
    report["reason"] = result.reason
    if result.report is not None and not isinstance(report.get("verification"), dict):
        report["verification"] = result.report.to_dict()
    return parts, report


def protected_faces(obj) -> list[dict]:
    """The faces picked in 'Protected' as core's protected regions: each face's bounding box (mm), padded by
    1 % of the base's diagonal so that flat faces also enclose a volume."""
    out = []
    base = obj.Base
    diag = base.Shape.BoundBox.DiagonalLength if getattr(base, "Shape", None) is not None else 0.0
    for linked, subs in obj.Protected or []:
        for sub in subs or []:
            if not sub.startswith("Face"):
                raise ValueError(f"protected element {linked.Label}.{sub} is not a face; pick faces")
            bb = linked.Shape.getElement(sub).BoundBox
            pad = 0.01 * (diag or bb.DiagonalLength)
            out.append(
                {
                    "min": [bb.XMin - pad, bb.YMin - pad, bb.ZMin - pad],
                    "max": [bb.XMax + pad, bb.YMax + pad, bb.ZMax + pad],
                }
            )
    return out


def parts_of(obj) -> list:
    """The child part objects of an assembly, in part order."""
    kids = [c for c in getattr(obj, "Group", []) if hasattr(c, "CoordAsmPartIndex")]
    return sorted(kids, key=lambda c: c.CoordAsmPartIndex)


def remove_parts(obj) -> None:
    """Delete the assembly's generated part objects from its document (its base and members stay)."""
    for child in parts_of(obj):
        obj.removeObject(child)
        obj.Document.removeObject(child.Name)


class _DeletionObserver:
    """Deleting an assembly deletes its parts, from a script as from the GUI (the object's rule, not the view
    provider's: FreeCAD 0.20 calls no App-side proxy method on deletion)."""

    def slotDeletedObject(self, obj):
        if getattr(getattr(obj, "Proxy", None), "Type", None) != TYPE:
            return
        if obj.Document.Transacting or obj.Document.Restoring:
            return  # undo/redo brings back or removes the parts with the assembly itself
        remove_parts(obj)


_observer: _DeletionObserver | None = None


def _watch_deletions() -> None:
    """Install the deletion observer once per FreeCAD session."""
    global _observer
    if _observer is None:
        _observer = _DeletionObserver()
        FreeCAD.addDocumentObserver(_observer)


def _part_color(part, index: int) -> tuple[float, float, float]:
    color = getattr(part, "color", None)
    if color is not None:
        rgba = tuple(float(c) for c in tuple(color))
        return rgba[:3]
    from core.colours import part_colour

    return part_colour(index)


def sync_children(obj, parts, report: dict) -> list:
    """Make one child Part::Feature per part (create/remove as needed) and give each its shape, name, colour."""
    doc = obj.Document
    shapes = [bridge.b3d_to_fc(p) for p in parts]
    kids = parts_of(obj)
    for extra in kids[len(shapes) :]:
        obj.removeObject(extra)
        doc.removeObject(extra.Name)
    kids = kids[: len(shapes)]
    directions = list(obj.Directions)
    for i in range(len(kids), len(shapes)):
        child = doc.addObject("Part::Feature", f"{obj.Name}_Part{i + 1:02d}")
        properties.ensure_part_properties(child)
        child.CoordAsmPartIndex = i
        obj.addObject(child)
        kids.append(child)
    for i, (child, part, shape) in enumerate(zip(kids, parts, shapes)):
        child.Shape = shape
        child.CoordAsmRest = child.Placement
        label = getattr(part, "label", None) or f"Part {i + 1}"
        child.Label = f"{obj.Label} {label}" if not str(label).startswith(obj.Label) else str(label)
        child.CoordAsmColor = _part_color(part, i)
        child.CoordAsmDirection = directions[i] if i < len(directions) else FreeCAD.Vector()
        child.CoordAsmPartIndex = i
        _apply_gui_color(child)
        child.purgeTouched()  # their shape comes from us: keep them from re-triggering our recompute
    return shapes


def _apply_gui_color(child) -> None:
    vo = getattr(child, "ViewObject", None)
    if vo is not None:
        vo.ShapeColor = tuple(child.CoordAsmColor)[:3]


def _saved_without_gui(doc) -> bool:
    """True if the document's file has no GuiDocument.xml (saved by freecadcmd or a script)."""
    import zipfile

    try:
        with zipfile.ZipFile(doc.FileName) as z:
            return "GuiDocument.xml" not in z.namelist()
    except (OSError, zipfile.BadZipFile):  # not saved yet / not a zip: nothing to repair
        return False


def _attach_view_providers(obj) -> None:
    """A file saved headless has no GUI data: give the objects their view providers when the GUI is up.

    onDocumentRestored runs before FreeCAD applies GuiDocument.xml, so only a file without it is touched:
    attach our view provider, show the parts in their colours, hide the base (FreeCAD would show every object
    of such a file hidden).  Files saved with the GUI keep the user's colours and visibility."""
    if not FreeCAD.GuiUp or obj.ViewObject is None or not _saved_without_gui(obj.Document):
        return
    gui_hooks.attach_view_provider(obj)
    obj.ViewObject.Visibility = True
    for child in parts_of(obj):
        if child.ViewObject is not None:  # plain Part::Feature children keep FreeCAD's view provider
            _apply_gui_color(child)
            child.ViewObject.Visibility = True
    if obj.Base is not None and obj.Base.ViewObject is not None:
        obj.Base.ViewObject.Visibility = False
