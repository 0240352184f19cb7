"""The cnc3 checker of a held node starts on the final parts as soon as they stand, beside the nominal build
(docs/design.md 17.17): it is forked between the clearance build and the nominal one, gives the same verdict
as the checker run in this process afterwards, and no child outlives a nominal build that raises."""

from __future__ import annotations

import multiprocessing as mp

import numpy as np
import pytest

import core
from core.fabrication.cnc3 import check_assembly
from core.joints import held_design
from core.joints.gallery import GALLERY
from core.joints.held_node import HeldNodeError

CNC3 = {"clearance": 0.2, "process": "cnc3", "tool_radius": 3.0}


def _spy(monkeypatch, events: list, fail_nominal: bool = False) -> list:
    """Record the builds (by clearance) and the checker's start in order; optionally fail the nominal build."""
    checks: list = []
    build, start = held_design.held_node_parts, held_design.held_check

    def spied_build(joint, min_feature, tool_radius=0.0, clearance=0.0, **kw):
        events.append(("build", clearance))
        if fail_nominal and clearance == 0.0:
            raise HeldNodeError("the nominal build failed (test)")
        return build(joint, min_feature, tool_radius, clearance, **kw)

    def spied_start(node, shape, process):
        events.append(("checker", None))
        checks.append(start(node, shape, process))
        return checks[-1]

    monkeypatch.setattr(held_design, "held_node_parts", spied_build)
    monkeypatch.setattr(held_design, "held_check", spied_start)
    return checks


def test_checker_starts_between_the_builds_and_gives_the_serial_verdict(monkeypatch):
    events: list = []
    checks = _spy(monkeypatch, events)
    res = core.design(GALLERY["joint_post4_held"](), **CNC3)
    assert events == [("build", 0.2), ("checker", None), ("build", 0.0)]
    assert checks[0].task is not None and checks[0].task.from_child  # the verdict came from the child
    assert not mp.active_children()
    # the same report as the checker run here, after the design, on the same final parts and setups
    setups = [m["setups"] for m in res.machining.per_part]
    here = check_assembly(list(res.parts), res.shape, setups, 3.0, 0.2)
    assert res.record["machining"]["check"] == here.to_dict()
    assert here.ok and all(np.isfinite(m["cut_area"]) and m["cut_area"] > 0 for m in res.machining.per_part)


def test_a_failing_nominal_build_stops_the_checker(monkeypatch):
    events: list = []
    checks = _spy(monkeypatch, events, fail_nominal=True)
    with pytest.raises(HeldNodeError, match="nominal build failed"):
        core.design(GALLERY["joint_post4_held"](), **CNC3)
    assert events == [("build", 0.2), ("checker", None), ("build", 0.0)]
    assert checks[0].task is not None and checks[0].task.proc is None  # cancelled: its child killed and joined
    assert not mp.active_children()
