"""Sizes and counts the pipeline is known to handle; inputs outside them are refused up front.

* Shape size: the bounding-box diagonal in mm.  OCCT's tolerances are absolute (1e-7 mm confusion,
  1e-4 mm approximations), and the realization's mesh checks use fixed floors, so very small shapes cut
  into non-manifold parts and very large ones overflow the boolean and fillet code (StdFail_NotDone,
  Standard_NumericError).  Measured with bench/scale_range.py (a sphere, K = 3, full stage).
* Part count: the search and the realization grow with K (`--parts 1000` ran for minutes in silence).
  bench/parts_limit.py, kinematic stage on a sphere, 2 busy cores: K = 12 23 s, 20 39 s, 26 45 s; the full
  stage (realization of K parts and their verification) costs several times that, so K is capped at 20.
"""

from __future__ import annotations

from core.errors import InputError

MIN_DIAGONAL_MM = 1e-2
MAX_DIAGONAL_MM = 1e8
MAX_PARTS = 20


class ScaleError(InputError):
    """The shape is too small or too large for the kernel's tolerances."""


class PartCountError(InputError):
    """More parts than the kinematic stage can handle."""


def check_scale(diagonal_mm: float, what: str = "the shape") -> None:
    """Refuse a shape whose bounding-box diagonal (mm) lies outside [MIN_DIAGONAL_MM, MAX_DIAGONAL_MM]."""
    if not (MIN_DIAGONAL_MM <= diagonal_mm <= MAX_DIAGONAL_MM):
        raise ScaleError(
            f"{what} is {diagonal_mm:.3g} mm across (bounding-box diagonal); CoordAsm handles "
            f"{MIN_DIAGONAL_MM:g} to {MAX_DIAGONAL_MM:g} mm: scale it (or give --units) into that range"
        )


def check_part_count(k: int) -> None:
    """Refuse more than MAX_PARTS parts (directions)."""
    if k > MAX_PARTS:
        raise PartCountError(
            f"{k} parts asked for; the kinematic stage handles at most {MAX_PARTS} parts "
            "(more run for minutes); give fewer directions or a smaller --parts"
        )
