"""The work of one candidate, run inside a Dask worker: a full core.design on the shared shape.

The shape reaches each worker once (`ShapePayload`, the result of a `keep` task that every candidate
depends on) and is parsed once per worker process (`_SHAPES` cache).  A design that fails (no valid candidate, or input the pipeline
refuses for these directions) is a finished row with valid False and its reason; any other exception
propagates, so that Dask retries the task and the client records the error when the retries are spent.
"""

from __future__ import annotations

import os
import socket
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

PICTURE_SIZE = (480, 360)  # px, the exploded view shown on the contact sheet
_SHAPES: dict[str, Any] = {}  # digest -> shape given to core.design, per worker process


@dataclass(frozen=True)
class ShapePayload:
    """The shape as sent to the workers.

    kind: "brep" (data is OCCT BREP text of one solid, mm) or "mesh" (data is the mesh file's bytes,
    suffix its type; the worker loads it exactly as `design` would, with `units` and `mesh_faces`).
    digest: SHA-256 of the source (file bytes or built-in name), to tell shapes apart on resume.
    """

    kind: str
    data: bytes
    digest: str
    suffix: str = ".brep"
    units: str = "mm"


def keep(payload: ShapePayload) -> ShapePayload:
    """The payload as a task's result: workers fetch it from one another, and when every worker holding it
    died the scheduler recomputes it from this task (scattered data would be lost, and with it every
    candidate still to run)."""
    return payload


def _shape_of(payload: ShapePayload) -> Any:
    """The core.design shape argument for the payload: a Solid (BREP) or a mesh file path, cached."""
    key = f"{payload.kind}:{payload.digest}"
    if key in _SHAPES:
        return _SHAPES[key]
    folder = Path(tempfile.mkdtemp(prefix="coordasm-explore-shape-"))
    path = folder / f"shape{payload.suffix}"
    path.write_bytes(payload.data)
    if payload.kind == "brep":
        import build123d as bd

        shape = bd.import_brep(str(path)).solids()[0]
    else:
        shape = str(path)  # core.design prepares the mesh (decimation, repair) itself, as `design` does
    _SHAPES[key] = shape
    return shape


def _files_of(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def run_candidate(payload: ShapePayload, design_kwargs: dict[str, Any], export: bool = True) -> dict[str, Any]:
    """One complete design.  Returns {"metrics", "time" (s, wall in the worker), "cpu" (s), "worker",
    "files" ({name: bytes} of the exported design folder, valid designs only), "picture" (PNG bytes)}."""
    import build123d  # noqa: F401  (imported before the clock: the times measure the design, not imports)

    import core.render  # noqa: F401
    from core.errors import InputError
    from core.explore.metrics import metrics_of
    from core.kinematic_design.kinematic import design_kinematic  # noqa: F401
    from core.pipeline import DesignFailed, design
    from core.realize import realize  # noqa: F401
    from core.verifier import verify  # noqa: F401

    t0, c0 = time.perf_counter(), time.process_time()
    shape = _shape_of(payload)
    kwargs = dict(design_kwargs)
    if payload.kind == "mesh":
        kwargs.setdefault("units", payload.units)
    files: dict[str, bytes] = {}
    picture = None
    try:
        result = design(shape, **kwargs)
        metrics = metrics_of(result.record, result.valid, result.reason)
    except DesignFailed as exc:
        metrics = metrics_of(exc.result.record, False, str(exc))
        result = None
    except InputError as exc:
        metrics = metrics_of({}, False, f"refused: {exc}")
        result = None
    if result is not None and export:
        with tempfile.TemporaryDirectory(prefix="coordasm-explore-") as tmp:
            out = Path(tmp) / "design"
            result.export(out)
            files = _files_of(out)
            from core.render import render_exploded

            png = Path(tmp) / "exploded.png"
            render_exploded(result.parts, result.directions, png, width=PICTURE_SIZE[0], height=PICTURE_SIZE[1])
            picture = png.read_bytes()
    return {
        "metrics": metrics,
        "time": time.perf_counter() - t0,
        "cpu": time.process_time() - c0,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
        "files": files,
        "picture": picture,
    }
