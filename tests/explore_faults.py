"""Fault injection for the exploration tests: a Dask worker plugin under which one candidate kills its
worker process every time it runs (what a kernel crash does), imported by the workers by name."""

from __future__ import annotations

import json
import os
from pathlib import Path

from distributed.diagnostics.plugin import WorkerPlugin


class CrashOneCandidate(WorkerPlugin):
    """The first candidate any worker starts becomes the victim (claimed through a file in `folder`, so all
    workers agree); every run of it appends a line to folder/attempts and then ends the process with
    os._exit, as a segfault in OCCT would.  The other candidates run normally."""

    def __init__(self, folder: str):
        self.folder = folder

    def setup(self, worker) -> None:
        import core.explore.task as task

        original = getattr(task.run_candidate, "__wrapped__", task.run_candidate)
        folder = Path(self.folder)

        def run_candidate(payload, design_kwargs, export=True):
            me = json.dumps(design_kwargs, sort_keys=True, default=str)
            try:
                fd = os.open(folder / "victim", os.O_WRONLY | os.O_CREAT | os.O_EXCL)
                os.write(fd, me.encode())
                os.close(fd)
            except FileExistsError:
                pass
            if (folder / "victim").read_text() == me:
                with open(folder / "attempts", "a") as f:
                    f.write(f"{os.getpid()}\n")
                os._exit(1)
            return original(payload, design_kwargs, export)

        run_candidate.__wrapped__ = original
        task.run_candidate = run_candidate
