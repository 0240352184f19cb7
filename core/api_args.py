"""Type checks of the public API's arguments (core.design, core.verify): a wrong type is an InputError
naming the argument, never a bare TypeError or ValueError from deep inside a stage.

The design options' enums and bounds live here too (Stage, Mode, teeth per pair, mesh faces), one source
for the CLI, the pipeline and the workbench; the fabrication process's are in core.process.options."""

from __future__ import annotations

import difflib
import math
import numbers
import warnings
from dataclasses import dataclass, field
from enum import Enum, StrEnum
from typing import Any, Iterable, TypeVar

import numpy as np

from core.errors import InputError
from core.process.options import Process


class ArgumentTypeError(InputError):
    """An API argument has the wrong type or shape."""


def number(name: str, value: Any) -> float:
    """A real number (not a bool, not a string) as float; finiteness is the caller's rule."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ArgumentTypeError(f"{name} must be a number, got {type(value).__name__} {value!r}")
    return float(value)


def whole(name: str, value: Any) -> int:
    """A whole number (an int, or a float with no fraction), not a bool."""
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not math.isfinite(value)
        or float(value) != math.trunc(value)
    ):  # NaN and inf are no whole numbers (int() would raise)
        raise ArgumentTypeError(f"{name} must be a whole number, got {type(value).__name__} {value!r}")
    return int(math.trunc(value))


def directions(value: Any) -> np.ndarray:
    """A (K, 3) float array from a sequence of [x, y, z] triples (not a dict, string or ragged list)."""
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
        raise ArgumentTypeError(f"directions must be a list of [x, y, z] triples, got {type(value).__name__}")
    try:
        d = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentTypeError("directions must be a list of [x, y, z] triples of numbers") from None
    if d.ndim != 2 or d.shape[1] != 3:
        raise ArgumentTypeError(f"directions must be a list of [x, y, z] triples, got an array of shape {d.shape}")
    return d


def text(name: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ArgumentTypeError(f"{name} must be a string, got {type(value).__name__} {value!r}")
    return value


# ------------------------------------------------------------------------- design options (one source)


class Stage(StrEnum):
    """How far `design` goes: the contact model only, or B-rep parts too."""

    KINEMATIC = "kinematic"
    FULL = "full"


class Mode(StrEnum):
    """The kinematic search: batched sampling, or the paper's differential evolution."""

    FAST = "fast"
    DE = "de"


E = TypeVar("E", bound=Enum)

# teeth per neighbouring pair (paper M; each tooth has 4 sliding walls): one tooth already locks a pair
# (the kinematic stage designs valid models with one), more than 12 only slows the search
TEETH_PER_PAIR_MIN, TEETH_PER_PAIR_MAX = 1, 12
DEFAULT_TEETH_PER_PAIR = 3


def choice(enum: type[E], flag: str, value: Any) -> E:
    """An enum member from itself or its string value (the API and CLI edge); InputError names the choices."""
    if isinstance(value, enum):
        return value
    for member in enum:
        if value == member.value:
            return member
    names = ", ".join(str(m.value) for m in enum)
    raise InputError(f"{flag} {value!r} is unknown; use one of {names}")


def teeth_per_pair_value(value: Any) -> int:
    """Teeth per neighbouring pair, checked against the one set of bounds (CLI, API and workbench)."""
    n = whole("teeth_per_pair", value)
    if not TEETH_PER_PAIR_MIN <= n <= TEETH_PER_PAIR_MAX:
        raise InputError(
            f"--teeth-per-pair must be a whole number from {TEETH_PER_PAIR_MIN} to {TEETH_PER_PAIR_MAX} "
            f"(teeth per neighbouring pair), got {value!r}"
        )
    return n


def mesh_faces_value(value: Any) -> int | None:
    """The decimation target of mesh inputs (triangles; None keeps every triangle)."""
    from core.io.mesh import MIN_MESH_FACES

    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < MIN_MESH_FACES:
        raise InputError(
            f"--mesh-faces must be a whole number >= {MIN_MESH_FACES} (triangles to keep of a mesh), got {value!r}"
        )
    return int(value)


def non_negative_mm(flag: str, value: Any) -> float:
    """A finite length >= 0 in mm (clearance, fillet)."""
    x = number(flag.lstrip("-").replace("-", "_"), value)
    if not math.isfinite(x) or x < 0:
        raise InputError(f"{flag} must be a non-negative number of millimetres, got {x}")
    return x


def teeth_alias(teeth: Any, max_faces: Any) -> Any:
    """teeth_per_pair from itself or its deprecated old name max_faces= (a DeprecationWarning; both given:
    refused; neither: the default).  Kept for one release."""
    if max_faces is None:
        return DEFAULT_TEETH_PER_PAIR if teeth is None else teeth
    if teeth is not None:
        raise InputError("give teeth_per_pair only; max_faces is its deprecated old name")
    warnings.warn("max_faces is deprecated; use teeth_per_pair (teeth per neighbouring pair)", DeprecationWarning, 3)
    return max_faces


def unknown_options(unknown: dict[str, Any], known: Iterable[str]) -> None:
    """Refuse keyword options a function does not have (a renamed one is never dropped silently)."""
    if not unknown:
        return
    known = list(known)
    bad = []
    for name in sorted(unknown):
        close = difflib.get_close_matches(name, known, n=1)
        bad.append(f"{name!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
    raise InputError(f"unknown option(s) {', '.join(bad)}; see help(core.design) for the options")


@dataclass(frozen=True)
class DesignOptions:
    """The checked options of one `core.design` run (see its docstring for each; lengths in mm).

    Made by `design_options`, the one validation shared by the CLI, the API and the workbench."""

    teeth_per_pair: int = DEFAULT_TEETH_PER_PAIR
    seed: int = 0
    clearance: float = 0.0
    fillet: float = 0.0
    protect: Any = None
    units: str = "mm"
    stage: Stage = Stage.FULL
    mesh_faces: int | None = 5000
    allow_self_intersection: bool = False
    max_candidates: int | None = None
    kinematic_retries: int = 1
    mode: Mode = Mode.FAST
    process: Process = Process()  # core.process.options: the fabrication process and its bounds
    sphere: Any = None
    up: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))  # unit vector
    friction: float = 0.4
    rank_stability: bool = False
    min_thickness: float | None = None  # tau; checked against the shape's diagonal once it is loaded
    allow_thin: bool = False


def design_options(
    *,
    teeth_per_pair: Any = DEFAULT_TEETH_PER_PAIR,
    seed: Any = 0,
    clearance: Any = 0.0,
    fillet: Any = 0.0,
    protect: Any = None,
    units: Any = "mm",
    stage: Any = Stage.FULL,
    mesh_faces: Any = 5000,
    allow_self_intersection: bool = False,
    max_candidates: int | None = None,
    kinematic_retries: int = 1,
    mode: Any = Mode.FAST,
    process: Any = "default",
    tool_radius: Any = None,
    max_setups: Any = None,
    sphere: Any = None,
    up: Any = None,
    friction: Any = 0.4,
    rank_stability: bool = False,
    min_thickness: Any = None,
    allow_thin: bool = False,
) -> DesignOptions:
    """Checked DesignOptions from the raw values (strings for enums accepted); InputError on the first bad one."""
    from core.physics.design_section import check_options
    from core.process.options import make_process  # noqa: F811

    clearance, fillet = number("clearance", clearance), number("fillet", fillet)
    seed = whole("seed", seed)
    stage, mode = choice(Stage, "--stage", stage), choice(Mode, "--mode", mode)
    units = text("units", units)
    unit_up = check_options(up, number("friction", friction))
    clearance, fillet = non_negative_mm("--clearance", clearance), non_negative_mm("--fillet", fillet)
    return DesignOptions(
        teeth_per_pair=teeth_per_pair_value(teeth_per_pair),
        seed=seed,
        clearance=clearance,
        fillet=fillet,
        protect=protect,
        units=units,
        stage=stage,
        mesh_faces=mesh_faces_value(mesh_faces),
        allow_self_intersection=bool(allow_self_intersection),
        max_candidates=None if max_candidates is None else whole("max_candidates", max_candidates),
        kinematic_retries=whole("kinematic_retries", kinematic_retries),
        mode=mode,
        process=make_process(process, tool_radius, max_setups, clearance, fillet),
        sphere=sphere,
        up=unit_up,
        friction=float(friction),
        rank_stability=bool(rank_stability),
        min_thickness=None if min_thickness is None else number("min_thickness", min_thickness),
        allow_thin=bool(allow_thin),
    )
