"""The clearance parts' measured gaps run in a forked child beside the realization's later checks
(docs/design.md 17.10): the record is the serial measure, and no child outlives a realization that
stands, raises or is rebuilt by the thin rule."""

from __future__ import annotations

import multiprocessing as mp

import pytest
from side_task_spy import spy_side_tasks

from core.realize import RealizationError, realize
from core.realize import part_steps, realization
from core.realize.gaps import mating_gaps
from core.side_process import SideTask
from tests.example_model import tetra_sphere

C = 0.4


@pytest.fixture(scope="module")
def sphere4():
    return tetra_sphere()


def test_recorded_gaps_are_the_serial_measure_and_no_child_is_left(sphere4):
    shape, model = sphere4
    r = realize(shape, model, clearance=C)
    assert not mp.active_children()
    rec = r.checks["clearance"]
    assert list(rec) == ["clearance", "split_attempts", "mating_pairs", "min_gap", "max_gap", "tiling"]
    # every neighbouring pair of the tetrahedral partition mates; measured here in this process
    assert set(rec["mating_pairs"]) == {f"{a}-{b}" for a in range(1, 5) for b in range(a + 1, 5)}
    for key, got in rec["mating_pairs"].items():
        a, b = (int(x) - 1 for x in key.split("-"))
        g = mating_gaps(r.parts[a], r.parts[b], C, 1e-6 * 10 * shape.bounding_box().diagonal)
        assert got == {"faces": len(g), "min": min(g), "max": max(g)}
    # the planes are moved back by C / 2 each: every gap is C (by construction, to round-off)
    assert rec["min_gap"] == pytest.approx(C, abs=1e-6) and rec["max_gap"] == pytest.approx(C, abs=1e-6)


@pytest.fixture
def started(monkeypatch) -> list[SideTask]:
    """Every gap child the realization starts, in order (part_steps.SideTask spied on)."""
    return spy_side_tasks(monkeypatch, part_steps)


def test_a_stage_that_raises_stops_the_gap_child(sphere4, started, monkeypatch):
    shape, model = sphere4

    def refuse(ctx):
        raise RealizationError("refused on purpose after the clearance stage")

    monkeypatch.setattr(realization, "check_finite_motion", refuse)
    with pytest.raises(RealizationError, match="on purpose"):
        realize(shape, model, clearance=C)
    assert len(started) == 1 and started[0].proc is None  # cancelled (or never forked: one core)
    assert not mp.active_children()


def test_a_thin_rebuild_stops_the_replaced_parts_gap_child(sphere4, started, monkeypatch):
    shape, model = sphere4
    alive_at_rebuild: list[bool] = []
    real_check = realization.check_thickness

    def rebuild_once(ctx, rebuild):
        if len(started) == 1:  # the first realization: rebuild it as the thin rule does
            return rebuild(ctx.model, ctx.opts)
        alive_at_rebuild.append(started[0].proc is not None)
        return real_check(ctx, rebuild)

    monkeypatch.setattr(realization, "check_thickness", rebuild_once)
    r = realize(shape, model, clearance=C)
    assert len(started) == 2 and alive_at_rebuild == [False]
    assert r.checks["clearance"]["mating_pairs"] and not mp.active_children()


def test_parts_that_stand_after_a_failed_rebuild_still_get_their_gaps(sphere4, started, monkeypatch):
    """allow_thin: the thin rule's rebuild fails and the first parts are kept; their gap child was
    cancelled for the rebuild, so the gaps are measured in the parent."""
    shape, model = sphere4

    def boom(*args):
        raise RealizationError("the rebuild failed on purpose")

    def rebuild_fails(ctx, rebuild):
        monkeypatch.setattr(realization, "realize_steps", boom)
        with pytest.raises(RealizationError, match="on purpose"):
            rebuild(ctx.model, ctx.opts)
        return None  # the unrepaired parts stand, as with allow_thin

    monkeypatch.setattr(realization, "check_thickness", rebuild_fails)
    r = realize(shape, model, clearance=C)
    assert len(started) == 1 and started[0].proc is None and not mp.active_children()
    rec = r.checks["clearance"]
    assert len(rec["mating_pairs"]) == 6 and rec["min_gap"] == pytest.approx(C, abs=1e-6)
