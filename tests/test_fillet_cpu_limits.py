"""Fillets are bounded by CPU time, not wall time (issue 10 item 6, docs/design.md section 17.3): a loaded
machine (children waiting for a core, a wall clock racing ahead of the CPU) rounds the same edges as a
quiet one, a runaway attempt is still stopped at its CPU limit, and a part that fails at r goes on at r/2
while the others still run."""

from __future__ import annotations

import time

import build123d as bd
import numpy as np
import pytest

import core.realize.attempts as attempts
from core.realize.fillet import fillet_parts

# a 1 mm plate (whole sets fail at r, which gives its 8 long edges r/2 for want of room, and at r/2,
# then edge by edge: some rounds fit, some do not) and a
# block (r changes its volume too much, r/2 rounds every edge): every branch of the stage
PLATE, BLOCK = bd.Box(10, 10, 1).solids()[0], bd.Box(10, 8, 6).solids()[0]


def _outcome(parts=(PLATE, BLOCK), **kw):
    """fillet_parts on the test parts: per part, the record without CPU seconds, and the volumes (mm^3)."""
    out, infos = fillet_parts(list(parts), [list(range(12))] * len(parts), 1.2, **kw)
    for info in infos:
        for a in info["attempts"]:
            a.pop("seconds")
    return infos, [round(p.volume, 9) for p in out]


def test_descheduled_children_round_the_same_edges(monkeypatch):
    """Each child loses 1.6 s of wall time before it computes (as if waiting for a core): more than
    its 1 s limit, which a wall clock would have spent; under the CPU limit nothing changes."""
    quiet = _outcome(parts=(BLOCK,), time_limit=1.0, budget=20.0)
    real = attempts.fillet_shape

    def descheduled(*args):
        time.sleep(1.6)
        return real(*args)

    monkeypatch.setattr(attempts, "fillet_shape", descheduled)
    loaded = _outcome(parts=(BLOCK,), time_limit=1.0, budget=20.0)
    assert loaded == quiet
    assert quiet[0][0]["filleted"] == 12 and [a["status"] for a in quiet[0][0]["attempts"]][-1] == "ok"


def test_a_racing_wall_clock_changes_nothing(monkeypatch):
    """Every clock of the parent runs 1000x fast (wall time racing past the CPU time): with a wall-clock
    limit or budget each attempt would be out of time at once; the edges rounded stay the quiet ones."""
    quiet = _outcome(parts=(PLATE,), time_limit=2.0, budget=4.0)
    t0 = {f: getattr(time, f)() for f in ("monotonic", "perf_counter", "time")}
    for f, start in t0.items():
        real = getattr(time, f)
        monkeypatch.setattr(time, f, lambda real=real, start=start: start + 1000.0 * (real() - start))
    loaded = _outcome(parts=(PLATE,), time_limit=2.0, budget=4.0)
    assert loaded == quiet
    plate = quiet[0][0]
    assert 0 < plate["filleted"] < 12 and plate["skipped"]  # the edge-by-edge branch ran, with failures


def test_a_runaway_attempt_stops_at_its_cpu_limit_and_spends_the_budget(monkeypatch):
    """A fillet that never ends is stopped by the kernel at 1 CPU second; the stage charges it and,
    with its 1.5 s budget spent by the second attempt, skips the remaining edges."""

    def runaway(*args):
        while True:
            pass

    monkeypatch.setattr(attempts, "fillet_shape", runaway)
    c0 = time.process_time()
    (info,), (vol,) = _outcome(parts=(PLATE,), time_limit=1.0, budget=1.5)
    assert [a["status"] for a in info["attempts"]] == [attempts.CPU_LIMIT_STATUS]
    assert info["cpu_limit"] and info["filleted"] == 0 and vol == pytest.approx(PLATE.volume)
    reasons = [s["reason"] for s in info["skipped"]]
    assert reasons == [attempts.CPU_LIMIT_STATUS] + ["CPU budget spent"] * 11
    assert time.process_time() - c0 < 1.0  # the parent only waited


def test_a_part_that_fails_at_r_goes_on_at_half_r_without_waiting(monkeypatch, tmp_path):
    """BLOCK fails at r (its volume) while a slow part's attempt at r still runs (3 s asleep): BLOCK's r/2
    attempt starts before that one ends (design.md 17.13), and the records are those of the rounds one
    after the other (a budget 1 s short of knowing the r/2 round's limit before the r round ends)."""
    slow_part = bd.Box(30, 20, 10).solids()[0]
    log = tmp_path / "attempts.txt"
    real = attempts.fillet_shape

    def logged(part, edge_ids, radius):
        slow = part.bounding_box().size.X > 20
        with open(log, "a") as fh:
            fh.write(f"start {slow} {max(np.atleast_1d(radius))} {time.time()}\n")
        if slow:
            time.sleep(3.0)
        out = real(part, edge_ids, radius)
        with open(log, "a") as fh:
            fh.write(f"end {slow} {max(np.atleast_1d(radius))} {time.time()}\n")
        return out

    def events() -> dict[tuple[str, str, float], float]:
        rows = [line.split() for line in log.read_text().splitlines()]
        log.unlink()
        return {(what, slow, float(r)): float(t) for what, slow, r, t in rows}

    monkeypatch.setattr(attempts, "fillet_shape", logged)
    at_once = _outcome(parts=(BLOCK, slow_part), time_limit=20.0, budget=40.0)
    seen = events()
    assert seen[("start", "False", 0.6)] < seen[("end", "True", 1.2)]
    in_turn = _outcome(parts=(BLOCK, slow_part), time_limit=20.0, budget=39.0)
    seen = events()
    assert seen[("start", "False", 0.6)] > seen[("end", "True", 1.2)]
    assert at_once == in_turn
    (block, slow), _ = at_once
    assert [a["status"] for a in block["attempts"]][-1] == "ok" and block["radius"] == 0.6
    assert slow["radius"] == 1.2 and len(slow["attempts"]) == 1
