"""The kept candidate's stability section of a rounded design is computed in a forked child beside its
verifications (docs/design.md 17.19): the section is the one the parent computes after them (with the final
verification's contacts), the parts' meshes are dropped as the parent's stability stage drops them,
and no child outlives a candidate that is rejected."""

from __future__ import annotations

import multiprocessing as mp

import pytest
from side_task_spy import spy_side_tasks
from OCP.BRep import BRep_Tool
from OCP.TopLoc import TopLoc_Location

import core
from core import pipeline, side_process
from core.geometry.topology import raw_faces
from core.pipeline import DesignFailed


@pytest.fixture
def started(monkeypatch) -> list[side_process.SideTask]:
    """Every side task the design starts, in order (core.side_process.SideTask spied on)."""
    return spy_side_tasks(monkeypatch, side_process)


def _meshed_faces(parts) -> int:
    return sum(BRep_Tool.Triangulation_s(f, TopLoc_Location()) is not None for p in parts for f in raw_faces(p))


def test_the_side_section_is_the_serial_one(started, monkeypatch):
    """A rounded sphere's parts stand on the floor on curved faces (tessellated for the floor cloud in the
    child)."""
    rounded = dict(parts=6, clearance=0.2, fillet=1.0)
    side = core.design("sphere", **rounded)
    mine = [t for t in started if t.fn.__name__ == "planar_section"]
    assert len(mine) == 1 and mine[0].from_child
    monkeypatch.setattr(pipeline, "_start_stability", lambda run, real: None)  # the parent computes it
    serial = core.design("sphere", **rounded)
    got, want = (dict(r.record["stability"], timings=None) for r in (side, serial))
    assert got["support"] == "floor" and got == want
    # the parent's stability stage drops the parts' meshes, then meshes the curved faces that may touch
    # the floor for its floor cloud; the side process's caller drops them all
    assert _meshed_faces(side.parts) == 0 < _meshed_faces(serial.parts) <= 12
    assert not mp.active_children()


def test_plain_parts_keep_the_stability_in_the_parent(started):
    core.design("box", parts=3)
    assert not [t for t in started if t.fn.__name__ == "planar_section"]


def test_a_rejected_candidate_stops_its_stability_child(started, monkeypatch):
    monkeypatch.setattr(pipeline, "_stability_beside", lambda opts: True)  # a cheap design with the child
    monkeypatch.setattr(pipeline, "_accept", lambda *args, **kw: (False, "rejected on purpose"))
    with pytest.raises(DesignFailed, match="on purpose"):
        core.design("box", parts=3)
    mine = [t for t in started if t.fn.__name__ == "planar_section"]
    assert mine and all(t.proc is None for t in mine)  # cancelled (or never forked: one core)
    assert not mp.active_children()


def test_checks_that_raise_stop_the_stability_child(started, monkeypatch):
    def boom(*args, **kw):
        raise RuntimeError("the verification raised on purpose")

    monkeypatch.setattr(pipeline, "_stability_beside", lambda opts: True)
    monkeypatch.setattr(pipeline, "verify_candidate", boom)
    with pytest.raises(RuntimeError, match="on purpose"):
        core.design("box", parts=3)
    mine = [t for t in started if t.fn.__name__ == "planar_section"]
    assert len(mine) == 1 and mine[0].proc is None
    assert not mp.active_children()
