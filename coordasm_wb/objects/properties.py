"""Properties of the CoordAsm objects, added in one place so that old files migrate on load.

`ensure_assembly_properties` is called from the proxy's __init__ and from onDocumentRestored: a property that
a newer version introduced is added with its default to objects read from older files; nothing is removed.
"""

from __future__ import annotations

import re

from coordasm_wb import presets

SCHEMA_VERSION = 2  # 2: MaxFaces renamed TeethPerPair

READ_ONLY = 1  # PropertyType flags of addProperty's 5th argument
HIDDEN = 4

# (type, name, group, tooltip, flags, default or None)
ASSEMBLY_PROPERTIES = [
    (
        "App::PropertyLink",
        "Base",
        "Base",
        "The solid to split: a Part object, a PartDesign Body or a Mesh object",
        0,
        None,
    ),
    (
        "App::PropertyLinkList",
        "Members",
        "Base",
        "A joint's members (2-6 solids, used instead of Base): one part per member, the shape is their union",
        0,
        None,
    ),
    (
        "App::PropertyEnumeration",
        "Preset",
        "Directions",
        "Direction preset; editing the direction list switches it to Custom",
        0,
        presets.PRESETS,
    ),
    ("App::PropertyInteger", "PartCount", "Directions", "Number of parts for the preset 'Spread n'", 0, 5),
    (
        "App::PropertyVectorList",
        "Directions",
        "Directions",
        "Disassembly direction of each part, in part order (only relative motion counts; (0, 0, 0): the part "
        "stays put)",
        0,
        None,
    ),
    ("App::PropertyInteger", "TeethPerPair", "Design", "Most teeth per pair of neighbouring parts (M)", 0, 3),
    ("App::PropertyInteger", "Seed", "Design", "Random seed of the kinematic search", 0, 0),
    (
        "App::PropertyLength",
        "Clearance",
        "Design",
        "Play between mating faces (each face moves back by half of it); 0 for none",
        0,
        0.0,
    ),
    ("App::PropertyLength", "Fillet", "Design", "Fillet radius on the outer edges of the cuts; 0 for none", 0, 0.0),
    (
        "App::PropertyEnumeration",
        "Process",
        "Fabrication",
        "Fabrication process the design is chosen for: default, or cnc3 (each part cut alone on a 3-axis machine "
        "with a flat end mill of radius ToolRadius in at most MaxSetups setups)",
        0,
        ["default", "cnc3"],
    ),
    ("App::PropertyLength", "ToolRadius", "Fabrication", "cnc3: radius of the flat end mill", 0, 3.0),
    (
        "App::PropertyInteger",
        "MaxSetups",
        "Fabrication",
        "cnc3: most setups (tool-axis directions) per part, 1..6",
        0,
        3,
    ),
    (
        "App::PropertyLength",
        "MinThickness",
        "Design",
        "Thinnest material the cuts may leave (the thin-material rule); 0: 2 % of the bounding-box diagonal",
        0,
        0.0,
    ),
    (
        "App::PropertyBool",
        "AllowThin",
        "Design",
        "Keep a design that breaks the thin-material rule (Status and Report say where it is thin)",
        0,
        False,
    ),
    ("App::PropertyLinkSubList", "Protected", "Design", "Faces of the base that cuts should stay away from", 0, None),
    (
        "App::PropertyBool",
        "Valid",
        "Result",
        "The last recompute produced a design with a unique coordinate motion",
        READ_ONLY,
        False,
    ),
    (
        "App::PropertyString",
        "Status",
        "Result",
        "Outcome of the last recompute, or why it failed",
        READ_ONLY,
        "Not computed yet",
    ),
    (
        "App::PropertyString",
        "Report",
        "Result",
        "Design and verification report of the last recompute (JSON)",
        READ_ONLY,
        "{}",
    ),
]

PART_PROPERTIES = [
    (
        "App::PropertyInteger",
        "CoordAsmPartIndex",
        "CoordAsm",
        "Index of this part in its assembly (0-based)",
        READ_ONLY,
        0,
    ),
    ("App::PropertyColor", "CoordAsmColor", "CoordAsm", "Colour of this part in the design", READ_ONLY, None),
    ("App::PropertyVector", "CoordAsmDirection", "CoordAsm", "Disassembly direction of this part", READ_ONLY, None),
    (
        "App::PropertyPlacement",
        "CoordAsmRest",
        "CoordAsm",
        "Assembled placement (the animation returns here)",
        READ_ONLY | HIDDEN,
        None,
    ),
]


# core's messages name the CLI's flags; in FreeCAD the same inputs are these properties of the feature
FLAG_PROPERTIES = {
    "--tool-radius": "ToolRadius",
    "--max-setups": "MaxSetups",
    "--process": "Process",
    "--clearance": "Clearance",
    "--fillet": "Fillet",
    "--teeth-per-pair": "TeethPerPair",
    "--seed": "Seed",
    "--min-thickness": "MinThickness",
    "--allow-thin": "AllowThin",
}


def in_property_names(text: str) -> str:
    """`text` with each CLI flag that a feature property sets replaced by that property's name."""
    return re.sub(r"--[a-z][a-z-]*", lambda m: FLAG_PROPERTIES.get(m.group(0), m.group(0)), text)


def _ensure(obj, table) -> list[str]:
    added = []
    for ptype, name, group, tip, flags, default in table:
        if name in obj.PropertiesList:
            continue
        obj.addProperty(ptype, name, group, tip, flags)
        if default is not None:
            setattr(obj, name, default)
        added.append(name)
    return added


def ensure_assembly_properties(obj) -> list[str]:
    """Add the properties this version knows and `obj` lacks; return their names."""
    added = _ensure(obj, ASSEMBLY_PROPERTIES)
    if "Preset" in added:
        obj.Preset = presets.CUSTOM if len(obj.Directions) else "Tetrahedral 4"
    if "MaxFaces" in obj.PropertiesList:  # schema 1 files: the value moves to its new name
        obj.TeethPerPair = int(obj.MaxFaces)
        obj.removeProperty("MaxFaces")
    return added


def ensure_part_properties(obj) -> list[str]:
    return _ensure(obj, PART_PROPERTIES)
