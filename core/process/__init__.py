"""Fabrication processes a design is chosen for: "default" (the paper's construction) and "cnc3"
(every part cut alone on a 3-axis machine with a flat end mill; core.process.cnc3)."""

from core.process.options import PROCESSES, Process, make_process

__all__ = ["PROCESSES", "Process", "make_process"]
