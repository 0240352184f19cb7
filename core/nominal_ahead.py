"""The nominal parts' verification made while the fillet stage waits for its last attempts (docs/design.md 17.19).

With a clearance, core.pipeline verifies the nominal parts after the final ones; they exist before the rounds
are made, and in the fillet stage's tail one attempt computes while a core idles.  realize() hands this
check to that stage (RealizeOptions.beside_rounds): the nominal parts are named as name_parts names them
(the report carries their labels) and verified as the pipeline would verify them; the pipeline takes the
report when its candidate's nominal parts are these very solids, and verifies them itself otherwise.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import build123d as bd

    from core.kinematics.motion import MotionReport


class NominalAhead:
    """Called by the fillet stage with the nominal parts; report_for(parts) then gives their report."""

    def __init__(self, directions: np.ndarray, curved: bool):
        self.directions, self.curved = directions, curved
        self.parts: list[bd.Solid] | None = None
        self.report: MotionReport | None = None
        self.error: Exception | None = None

    def __call__(self, parts: list[bd.Solid]) -> None:
        from core.realize.realization import name_solids
        from core.verifier import verify

        self.parts, self.report, self.error = list(parts), None, None
        name_solids(self.parts)
        try:
            self.report = verify(self.parts, directions=self.directions, gap=0.0, curved=self.curved)
        except Exception as exc:  # raised by report_for, where the serial verification would raise it
            self.error = exc

    def report_for(self, parts: list[bd.Solid]) -> MotionReport | None:
        """The report of these nominal parts when they are the ones verified here (else None)."""
        if self.parts is None or len(parts) != len(self.parts) or any(a is not b for a, b in zip(parts, self.parts)):
            return None
        if self.error is not None:
            raise self.error
        return self.report
