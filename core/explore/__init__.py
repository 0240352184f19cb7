"""Explore the design space of a shape on Dask: many complete designs, ranked by objectives.

    result = core.explore("box", parts=[3, 4], out="out/box", budget=20, objectives="sliding_area,time")
    result.pareto[0]          # the best row; its design folder is result.folders[0]

Stages: candidates (core.explore.candidates) -> one task per candidate in a Dask worker (task:
core.design, export, picture) -> rows in DIR/results.parquet (table) as they arrive -> Pareto set over
the objectives (ranking) -> DIR/pareto/ folders and DIR/contact_sheet.png (sheet).
"""

from __future__ import annotations

import sys
import types

from core.explore.run import ExploreInterrupted, ExploreResult, explore

__all__ = ["explore", "ExploreResult", "ExploreInterrupted"]


class _CallablePackage(types.ModuleType):
    """`core.explore(...)` calls explore(): the package and the entry point share the name."""

    def __call__(self, *args, **kwargs) -> ExploreResult:
        return explore(*args, **kwargs)


sys.modules[__name__].__class__ = _CallablePackage
