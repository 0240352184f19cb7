"""The fabrication process of a design and its bounds: one source for the CLI, the API and the workbench.

cnc3 (a flat end mill of radius R, clearance C, at most N setups per part) asks of the construction:
* tooth widths >= 2R + C and teeth of a pair >= 2R apart (nominal), so after the clearance every tooth
  is >= 2R wide and every slot between teeth >= 2R + C: the kinematic stage's fabrication thickness
  tau is raised to min_feature = 2R + C (it bounds widths, depths, spacing and junction margins);
* tooth widths >= 4R - C where they fit (min_wall_tooth_width; else down to 2R + C), so a side wall keeps
  >= 2R of planar contact between the tooth's two corner rounds (R - C each after the clearance), and a
  grown tooth's cap lies wholly outside the shape or keeps 2R inside it (core.kinematic_design.tool_sizes);
* rounded-rectangle tooth footprints with corner radius r0 = R - C/2: the pocket a tooth cuts gets
  r0 + C/2 = R (what the tool leaves), the tooth r0 - C/2 = R - C about the same axes (the gap stays C).
Lengths in mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from core.errors import InputError

PROCESSES = ("default", "cnc3")
MAX_SETUPS_LIMIT = 6  # a part fixed in more setups than the 6 axis directions is no 3-axis job
DEFAULT_MAX_SETUPS = 3


@dataclass(frozen=True)
class Process:
    """name: "default" or "cnc3"; tool_radius R (mm, cnc3); max_setups N per part; clearance C (mm)."""

    name: str = "default"
    tool_radius: float = 0.0
    max_setups: int = DEFAULT_MAX_SETUPS
    clearance: float = 0.0

    @property
    def cnc3(self) -> bool:
        return self.name == "cnc3"

    @property
    def min_feature(self) -> float:
        """Smallest nominal tooth width and spacing the kinematic stage keeps (mm; 0: its own tau)."""
        return 2 * self.tool_radius + self.clearance if self.cnc3 else 0.0

    @property
    def min_tooth_width(self) -> float:
        """Nominal tooth width (mm) that leaves >= 2R after the clearance."""
        return 2 * self.tool_radius + self.clearance if self.cnc3 else 0.0

    @property
    def min_wall_tooth_width(self) -> float:
        """Nominal tooth width (mm) whose side walls keep >= 2R of planar contact: after the clearance
        (width - C) less the two corner rounds 2 (R - C) is 2R at 4R - C."""
        return 4 * self.tool_radius - self.clearance if self.cnc3 else 0.0

    @property
    def min_tooth_spacing(self) -> float:
        """Nominal footprint spacing (mm) that leaves slots >= 2R + C after the clearance."""
        return 2 * self.tool_radius if self.cnc3 else 0.0

    @property
    def tooth_corner(self) -> float:
        """Nominal corner radius r0 (mm) of the tooth footprints: pocket r0 + C/2 = R, tooth R - C."""
        return self.tool_radius - self.clearance / 2 if self.cnc3 else 0.0

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"name": self.name}
        if self.cnc3:
            d.update(
                tool_radius=self.tool_radius,
                max_setups=self.max_setups,
                clearance=self.clearance,
                min_tooth_width=self.min_tooth_width,
                min_tooth_spacing=self.min_tooth_spacing,
                tooth_corner_radius=self.tooth_corner,
                pocket_corner_radius=self.tool_radius,
                tooth_convex_corner_radius=self.tool_radius - self.clearance,
            )
        return d


def make_process(
    name: str = "default",
    tool_radius: float | None = None,
    max_setups: int | None = None,
    clearance: float = 0.0,
    fillet: float = 0.0,
) -> Process:
    """A validated Process; InputError (one line naming the option and the fix) on bad values."""
    if name not in PROCESSES:
        raise InputError(f"--process {name!r} is unknown; use one of {', '.join(PROCESSES)}")
    if name == "default":
        if tool_radius is not None or max_setups is not None:
            raise InputError("--tool-radius and --max-setups need --process cnc3")
        return Process()
    if tool_radius is None:
        raise InputError("--process cnc3 needs --tool-radius R (the end mill's radius in mm)")
    if (
        isinstance(tool_radius, bool)
        or not isinstance(tool_radius, (int, float))
        or not math.isfinite(tool_radius)
        or tool_radius <= 0
    ):
        raise InputError(f"--tool-radius must be a finite length > 0 mm, got {tool_radius!r}")
    n = DEFAULT_MAX_SETUPS if max_setups is None else max_setups
    if isinstance(n, bool) or not isinstance(n, (int, float)) or n != int(n) or not 1 <= n <= MAX_SETUPS_LIMIT:
        raise InputError(f"--max-setups must be a whole number from 1 to {MAX_SETUPS_LIMIT}, got {max_setups!r}")
    if fillet > 0:
        raise InputError(
            "--fillet cannot be used with --process cnc3: the rounds come from the tool radius "
            "(a flat end mill cannot make convex rounds across its axis); drop --fillet"
        )
    if not math.isfinite(clearance) or clearance < 0:
        raise InputError(f"--clearance must be a non-negative number of millimetres, got {clearance}")
    if clearance >= tool_radius:
        raise InputError(
            f"--clearance {clearance} mm must be smaller than --tool-radius {tool_radius} mm "
            "(a tooth keeps a corner of radius R - C)"
        )
    return Process("cnc3", float(tool_radius), int(n), float(clearance))


def check_tool_fits_shape(process: Process, diagonal: float) -> None:
    """A tooth 2R + C wide must fit inside the shape somewhere: refuse a tool whose 2R + C is not below the
    shape's bounding-box diagonal (a bound no plane section exceeds; a member's own section is checked by
    core.joints.check_tool_fits)."""
    if process.cnc3 and not process.min_tooth_width < diagonal:
        raise InputError(
            f"--tool-radius {process.tool_radius:g} mm is too large for the shape: a tooth needs 2R + C = "
            f"{process.min_tooth_width:.4g} mm, more than the shape's bounding-box diagonal {diagonal:.4g} mm; "
            "use a smaller tool"
        )
