"""The results table: DIR/results.parquet (pyarrow) and DIR/results.csv, one row per finished candidate.

Every write makes new files next to the old ones and moves them in with os.replace, so a reader (or a
run killed mid-write) only ever sees a complete table.  Columns: the candidate's parameters, then the
metrics (core.explore.metrics.METRIC_TYPES), then how the run went.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from core.errors import InputError
from core.explore.metrics import METRIC_TYPES

PARAM_TYPES: dict[str, str] = {
    "id": "str",
    "parts": "int",
    "source": "str",
    "directions": "str",
    "seed": "int",
    "max_faces": "int",
    "options": "str",
    "shape_digest": "str",
}
RUN_TYPES: dict[str, str] = {
    "status": "str",  # "done" (a finished design, valid or not) or "failed" (crashed; see error)
    "error": "str",
    "time": "float",  # s, wall time of the task in its worker
    "cpu": "float",  # s, CPU time of the task in its worker
    "worker": "str",  # host:pid of the worker that ran it
    "folder": "str",  # the design folder (valid designs), relative to DIR
}
COLUMNS: dict[str, str] = {**PARAM_TYPES, **METRIC_TYPES, **RUN_TYPES}
PARQUET, CSV = "results.parquet", "results.csv"


def _schema():
    import pyarrow as pa

    types = {"bool": pa.bool_(), "int": pa.int64(), "float": pa.float64(), "str": pa.string()}
    return pa.schema([(name, types[t]) for name, t in COLUMNS.items()])


def param_columns(candidate, shape_digest: str) -> dict[str, Any]:
    """The parameter columns of a candidate (core.explore.candidates.Candidate)."""
    return {
        "id": candidate.id,
        "parts": candidate.parts,
        "source": candidate.source,
        "directions": json.dumps(candidate.params()["directions"]),
        "seed": candidate.seed,
        "max_faces": candidate.max_faces,
        "options": json.dumps(dict(candidate.options), sort_keys=True),
        "shape_digest": shape_digest,
    }


class ResultsTable:
    """Rows of one exploration folder, written through on every `add`."""

    def __init__(self, folder: str | os.PathLike):
        self.folder = Path(folder)
        self.rows: list[dict[str, Any]] = []

    @property
    def ids(self) -> set[str]:
        return {r["id"] for r in self.rows}

    def load(self, shape_digest: str) -> None:
        """Read the rows already in the folder (for --resume); refuse a table of another shape."""
        import pyarrow.parquet as pq

        path = self.folder / PARQUET
        if not path.exists():
            return
        try:
            rows = pq.read_table(path).to_pylist()
        except Exception as exc:  # pyarrow raises ArrowInvalid / OSError for damaged files
            raise InputError(f"cannot read {path} ({exc}); remove it or start with another --out") from None
        other = {r.get("shape_digest") for r in rows} - {shape_digest}
        if other:
            raise InputError(f"{path} holds results of another shape; give another --out folder to explore this one")
        self.rows = [{c: r.get(c) for c in COLUMNS} for r in rows]

    def add(self, row: dict[str, Any]) -> None:
        self.rows.append({c: row.get(c) for c in COLUMNS})
        self.write()

    def write(self) -> None:
        import pyarrow as pa
        import pyarrow.csv as pcsv
        import pyarrow.parquet as pq

        self.folder.mkdir(parents=True, exist_ok=True)
        table = pa.Table.from_pylist(self.rows, schema=_schema())
        for name, writer in ((PARQUET, pq.write_table), (CSV, pcsv.write_csv)):
            tmp = self.folder / f".{name}.tmp"
            writer(table, str(tmp))
            os.replace(tmp, self.folder / name)
