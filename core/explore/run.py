"""`core.explore`: run a budget of complete designs on Dask and rank them (see core/explore/__init__.py).

The client only generates candidates, sends the shape once, writes results as they arrive and ranks
them; every design (and its export and picture) runs in a worker (core.explore.task.run_candidate).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from core import api_args
from core.errors import InputError
from core.explore import ranking
from core.explore.candidates import Candidate, generate
from core.explore.progress import Progress
from core.explore.table import PARQUET, ResultsTable, param_columns
from core.explore.task import ShapePayload, keep, run_candidate

RETRIES = 2  # reruns of a task that raised (a worker that died is rerun by the scheduler)
DESIGNS, PARETO, SHEET = "designs", "pareto", "contact_sheet.png"
SHEET_SIZE = 8  # designs on the contact sheet
LARGE_GRAPH = 10_000_000  # bytes of graph besides the shape before Dask warns (its default threshold)


class ExploreInterrupted(KeyboardInterrupt):
    """Ctrl-C: the finished rows are in the table; `.result` says how far the run got."""

    def __init__(self, result: "ExploreResult"):
        super().__init__("interrupted")
        self.result = result


@dataclass
class ExploreResult:
    """What an exploration left in `out`: the table rows, the Pareto set (best first) and their folders.

    new / skipped / failed: candidates run now / found in the table (--resume) / that crashed.
    client_cpu: CPU seconds the client spent while the tasks ran; worker_cpu: the tasks' CPU seconds.
    """

    out: Path
    objectives: list[str]
    rows: list[dict[str, Any]]
    new: int
    skipped: int
    failed: int
    pareto: list[dict[str, Any]] = field(default_factory=list)
    folders: list[str] = field(default_factory=list)
    sheet: str | None = None
    wall: float = 0.0
    client_cpu: float = 0.0
    worker_cpu: float = 0.0
    interrupted: bool = False

    def to_dict(self) -> dict[str, Any]:
        return {
            "out": str(self.out),
            "objectives": self.objectives,
            "candidates": len(self.rows),
            "new": self.new,
            "skipped": self.skipped,
            "failed": self.failed,
            "valid": sum(1 for r in self.rows if r.get("valid")),
            "interrupted": self.interrupted,
            "table": str(self.out / PARQUET),
            "pareto": [{**r, "folder": f} for r, f in zip(self.pareto, self.folders)],
            "contact_sheet": self.sheet,
            "wall_s": self.wall,
            "client_cpu_s": self.client_cpu,
            "worker_cpu_s": self.worker_cpu,
        }


# ------------------------------------------------------------------------------------------ inputs


def _check_int_list(name: str, values, low: int) -> list[int]:
    vals = [values] if isinstance(values, (int, np.integer)) and not isinstance(values, bool) else list(values)
    if not vals or any(isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low for v in vals):
        raise InputError(f"{name} must be whole numbers >= {low}, got {values!r}")
    return [int(v) for v in vals]


def _design_options(process, tool_radius, up, friction, clearance: float, extra: dict[str, Any]) -> dict[str, Any]:
    """core.design options common to every candidate; refuses ones core.design lacks (api_args checks)."""
    from core.pipeline import OPTION_NAMES

    opts: dict[str, Any] = {"clearance": float(clearance)} if clearance else {}
    if not np.isfinite(clearance) or clearance < 0:
        raise InputError(f"--clearance must be a non-negative number of millimetres, got {clearance}")
    if process is not None:
        if process != "cnc3":
            raise InputError(f"--process {process!r}: the only process is cnc3")
        if tool_radius is None or not tool_radius > 0:
            raise InputError("--process cnc3 needs --tool-radius R with R > 0 (mm, the end mill's radius)")
        opts.update(process="cnc3", tool_radius=float(tool_radius))
    elif tool_radius is not None:
        raise InputError("--tool-radius needs --process cnc3")
    if up is not None:
        u = np.asarray(up, float)
        if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u) == 0:
            raise InputError(f"--up must be a non-zero direction X,Y,Z, got {up!r}")
        opts["up"] = [float(x) for x in u]
    if friction is not None:
        if not np.isfinite(friction) or friction < 0:
            raise InputError(f"--friction must be a number >= 0 (Coulomb mu), got {friction}")
        opts["friction"] = float(friction)
    opts.update(extra)
    api_args.unknown_options({k: v for k, v in opts.items() if k not in OPTION_NAMES}, OPTION_NAMES)
    return opts


def _digest(*chunks: bytes) -> str:
    h = hashlib.sha256()
    for c in chunks:
        h.update(c)
    return h.hexdigest()


def shape_payload(shape, units: str = "mm", mesh_faces: int | None = 5000) -> ShapePayload:
    """The payload the workers get: BREP text of the solid, or the mesh file's bytes.  The shape is loaded
    here once so that bad input is refused before any work."""
    import build123d as bd

    from core.io.shape_input import load_shape

    loaded = load_shape(shape, units=units, mesh_faces=mesh_faces)
    solid, info = loaded.solid, loaded.info
    if info["kind"] == "mesh":
        data = Path(info["source"]).read_bytes()
        return ShapePayload(
            "mesh",
            data,
            _digest(data, units.encode(), str(mesh_faces).encode()),
            Path(info["source"]).suffix.lower(),
            units,
        )
    with tempfile.TemporaryDirectory(prefix="coordasm-explore-") as tmp:
        p = Path(tmp) / "shape.brep"
        bd.export_brep(solid, str(p))
        data = p.read_bytes()
    if info["kind"] == "builtin":
        source = str(shape).encode()
    elif info["kind"] in ("step", "brep"):
        source = Path(info["source"]).read_bytes() + units.encode()
    else:
        source = data
    return ShapePayload("brep", data, _digest(source))


def _members(items, tool_radius: float | None, units: str) -> tuple[Any, np.ndarray, dict[str, Any]]:
    """(union solid, member axes, design options) of a joint of members, by core.joints: labels and colours
    per part and the reference sphere at the node, as `design` does for members."""
    from core.joints.design import members_of
    from core.joints.members import check_tool_fits, joint_from_members

    joint = joint_from_members(members_of(list(items), units))
    if tool_radius is not None:
        check_tool_fits(joint, float(tool_radius))
    opts: dict[str, Any] = {
        "labels": list(joint.labels),
        "colors": [list(c) if c is not None else None for c in joint.colors],
    }
    if joint.node is not None:
        opts["sphere"] = [float(x) for x in joint.node]
    return joint.shape, np.asarray(joint.directions, float), opts


# ---------------------------------------------------------------------------------------- outputs


def _write_folder(target: Path, files: dict[str, bytes]) -> None:
    """Write files into target atomically (temp folder, then rename)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}-", dir=target.parent))
    for name, data in files.items():
        (tmp / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp / name).write_bytes(data)
    if target.exists():
        shutil.rmtree(target)
    os.replace(tmp, target)


def _row(c: Candidate, digest: str, res: dict[str, Any] | None, error: str | None) -> dict[str, Any]:
    row = param_columns(c, digest)
    if res is None:
        row.update(status="failed", valid=False, error=error, reason=f"crashed: {error}")
        return row
    row.update(res["metrics"], status="done", time=res["time"], cpu=res["cpu"], worker=res["worker"])
    if res["files"]:
        row["folder"] = f"{DESIGNS}/{c.id}"
    return row


def _write_pareto(
    out: Path, rows: list[dict[str, Any]], objectives: list[str]
) -> tuple[list[dict], list[str], str | None]:
    """DIR/pareto/NN-ID/ design folders of the Pareto set, and DIR/contact_sheet.png of the best designs
    (the Pareto set, then the next fronts)."""
    from core.explore.sheet import contact_sheet

    def on_disk(r):
        return bool(r.get("folder")) and (out / r["folder"]).is_dir()

    ranked = [(r, n) for n, f in enumerate(ranking.fronts(rows, objectives), 1) for r in f if on_disk(r)]
    front = [r for r, n in ranked if n == 1]
    tmp = Path(tempfile.mkdtemp(prefix=f".{PARETO}-", dir=out))
    folders = []
    for n, r in enumerate(front, 1):
        name = f"{n:02d}-{r['id']}"
        shutil.copytree(out / r["folder"], tmp / name)
        folders.append(f"{PARETO}/{name}")
    if (out / PARETO).exists():
        shutil.rmtree(out / PARETO)
    os.replace(tmp, out / PARETO)
    pictures = [(r, n, out / r["folder"] / "exploded.png") for r, n in ranked]
    pictures = [x for x in pictures if x[2].is_file()][:SHEET_SIZE]
    sheet = str(contact_sheet(pictures, objectives, out / SHEET)) if pictures else None
    return front, folders, sheet


# -------------------------------------------------------------------------------------------- run


def _running(client, keys: set[str]) -> int:
    return sum(1 for ks in client.processing().values() for k in ks if k in keys)


def _queued(client, key: str, shape, design_kwargs: dict[str, Any]):
    """The future of run_candidate(shape, design_kwargs) as a queued task (section 13).

    Marked as a data producer, the task is root-ish: the scheduler keeps it queued until a worker has a free
    slot (`worker-saturation`, 1.0 on the local cluster) and ignores where `shape` lies.  A single-threaded
    worker then holds no candidate but the one it runs, so its death counts against that candidate alone
    (`client.submit` would assign every task at once, several per worker, all blamed for one crash)."""
    from dask.task_spec import Task, TaskRef

    task = Task(key, run_candidate, TaskRef(shape.key), design_kwargs, _data_producer=True)
    return client.get({key: task}, key, sync=False, retries=RETRIES, fifo_timeout="100 ms")


def _run_tasks(
    client,
    payload: ShapePayload,
    todo: list[Candidate],
    table: ResultsTable,
    out: Path,
    progress: Progress,
    objectives: list[str],
) -> tuple[int, float, bool]:
    """Submit every candidate, record each result as it arrives.  Returns (failed, worker CPU s, interrupted)."""
    import dask
    from distributed import as_completed

    tag = uuid.uuid4().hex[:8]  # keys unique per run: a resumed run never meets an old run's tasks
    # A computed result, not scattered data: the scheduler recomputes it when every worker holding it died.  The
    # shape is in this one task's spec on purpose, so a large mesh needs no "large graph" warning.
    with dask.config.set({"distributed.admin.large-graph-warning-threshold": len(payload.data) + LARGE_GRAPH}):
        shared = client.submit(keep, payload, key=f"coordasm-explore-shape-{tag}", pure=False)
    futures = {_queued(client, f"coordasm-explore-{c.id}-{tag}", shared, c.design_kwargs()): c for c in todo}
    keys = {f.key for f in futures}
    done = failed = 0
    cpu = 0.0
    try:
        progress.update(running=_running(client, keys))
        for fut in as_completed(futures):
            c = futures[fut]
            if fut.status == "finished":
                res = fut.result()
                cpu += res["cpu"]
                files = dict(res["files"])
                if res["picture"] is not None:
                    files["exploded.png"] = res["picture"]
                if files:
                    _write_folder(out / DESIGNS / c.id, files)
                table.add(_row(c, payload.digest, res, None))
                done += 1
            else:
                exc = fut.exception()
                failed += 1
                table.add(_row(c, payload.digest, None, f"{type(exc).__name__}: {exc}"))
            fut.release()
            b = ranking.best(table.rows, objectives)
            progress.update(
                done=done,
                failed=failed,
                running=_running(client, keys),
                best="-" if b is None else f"{b['id'][:8]} ({ranking.describe(b, objectives)})",
            )
    except KeyboardInterrupt:
        client.cancel(list(futures))
        return failed, cpu, True
    return failed, cpu, False


def explore(
    shape=None,
    members=None,
    *,
    parts=None,
    out,
    budget: int = 20,
    objectives=None,
    process: str | None = None,
    tool_radius: float | None = None,
    up=None,
    friction: float | None = None,
    clearance: float = 0.0,
    seeds=(0, 1),
    teeth=(3, 4),
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    resume: bool = False,
    rng_seed: int = 0,
    units: str = "mm",
    mesh_faces: int | None = 5000,
    progress: bool = True,
) -> ExploreResult:
    """Explore the designs of `shape` (or of `members`, 2-6 solids that meet): run `budget` complete designs
    on Dask and rank them.

    parts: part count K or a list of counts (members: their number, the default); budget: candidates in all (N >= 1);
    objectives: "sliding_area,time" style names (core.explore.ranking.OBJECTIVES); process/tool_radius
    (mm)/up/friction/clearance (mm): core.design options for every candidate; seeds, teeth: the kinematic seeds and
    teeth per pair (teeth_per_pair) to combine with the direction sets; workers: local worker processes
    (default: the cores); scheduler: tcp://HOST:PORT of a running cluster; client: an open
    distributed.Client to use instead; resume: skip candidates already in out/results.parquet.
    Writes out/results.parquet and .csv, out/designs/ID/ (every valid design), out/pareto/NN-ID/ (the
    Pareto set, best first) and out/contact_sheet.png.  Raises InputError on bad input before any work,
    ExploreInterrupted on Ctrl-C (every finished row kept).
    """
    t0 = time.perf_counter()
    ks, seeds_l, teeth_l, out = _checked_inputs(
        shape, members, parts, budget, seeds, teeth, workers, scheduler, out, resume
    )
    extra: dict[str, Any] = {}
    axes = None
    if members:
        shape, axes, extra = _members(members, tool_radius, units)
        if set(ks) != {len(axes)}:
            raise InputError(f"--parts must be {len(axes)} for {len(axes)} members (one part per member)")
    opts = _design_options(process, tool_radius, up, friction, clearance, extra)
    if mesh_faces != 5000:
        opts["mesh_faces"] = mesh_faces
    objs = ranking.parse_objectives(objectives, opts)
    payload = shape_payload(shape, units=units, mesh_faces=mesh_faces)
    cands = generate(
        ks, int(budget), seeds=seeds_l, max_faces=teeth_l, options=opts, member_axes=axes, rng_seed=rng_seed
    )
    table = ResultsTable(out)
    if resume:
        table.load(payload.digest)
    wanted = {c.id for c in cands}
    done_ids = table.ids & wanted
    table_before = list(table.rows)
    todo = [c for c in cands if c.id not in done_ids]
    bar = Progress(len(cands), skipped=len(done_ids), enabled=progress)
    bar.update(done=0)
    failed, wcpu, interrupted, ccpu = 0, 0.0, False, 0.0
    if todo:
        from core.explore.cluster import open_client

        c0 = time.process_time()
        if client is not None:
            failed, wcpu, interrupted = _run_tasks(client, payload, todo, table, out, bar, objs)
        else:
            with open_client(workers, scheduler) as cl:
                failed, wcpu, interrupted = _run_tasks(cl, payload, todo, table, out, bar, objs)
        ccpu = time.process_time() - c0
    else:
        table.write()
    bar.close()
    result = ExploreResult(
        out=out,
        objectives=objs,
        rows=[r for r in table.rows if r["id"] in wanted],
        new=len(table.rows) - len(table_before),
        skipped=len(done_ids),
        failed=failed,
        client_cpu=ccpu,
        worker_cpu=wcpu,
        interrupted=interrupted,
    )
    if interrupted:
        result.wall = time.perf_counter() - t0
        raise ExploreInterrupted(result)
    result.pareto, result.folders, result.sheet = _write_pareto(out, table.rows, objs)
    result.wall = time.perf_counter() - t0
    return result


def _checked_inputs(
    shape, members, parts, budget, seeds, teeth, workers, scheduler, out, resume: bool
) -> tuple[list[int], list[int], list[int], Path]:
    """explore()'s inputs checked before any work (InputError names the bad one): the part counts,
    seeds and teeth per pair as lists, and the output folder."""
    if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
        raise InputError(f"--budget must be a whole number of designs >= 1, got {budget!r}")
    if (shape is None) == (not members):
        raise InputError("give either a SHAPE or members (2-6 solids that meet), not both or neither")
    if parts is None and not members:
        raise InputError("--parts K[,K2...] is needed for a shape (members give one part each)")
    ks = _check_int_list("--parts", parts if parts is not None else len(members), 2)
    seeds_l = _check_int_list("--seeds", seeds, 0)
    teeth_l = [api_args.teeth_per_pair_value(t) for t in _check_int_list("--teeth", teeth, 0)]
    if scheduler is not None and workers is not None:
        raise InputError("give either --workers (a local cluster) or --scheduler (an existing one), not both")
    if scheduler is not None:
        from core.explore.cluster import check_scheduler

        check_scheduler(scheduler)
    elif workers is not None:
        from core.explore.cluster import check_workers

        check_workers(workers)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} exists and is not a folder; give a folder path")
    if (out / PARQUET).exists() and not resume:
        raise InputError(f"{out} already holds results; add --resume to continue it or give another --out")
    return ks, seeds_l, teeth_l, out
