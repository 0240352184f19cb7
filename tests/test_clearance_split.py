"""The clearance split made in a side process while the parent makes the nominal split (docs/design.md 17.25):
its pieces are the serial split's (the same solids to the last place but the unit vectors OCCT's reader
normalises again, the same BRepCheck facts, planes and attempts), the same bits whether or not a child made
them, and it is dropped, its child stopped, when the nominal split changed the model."""

from __future__ import annotations

import multiprocessing as mp
import os
import tempfile

import build123d as bd
import numpy as np
import pytest
from OCP.BRepTools import BRepTools

import core.side_process as side_process
from core.geometry.brep_bytes import from_bytes, to_bytes
from core.realize import realize
from core.realize.clearance_split import ClearanceAhead, clearance_split
from core.realize.context import RealizeOptions, drop_tooth
from core.realize.realization import start
from tests.example_model import tetra_sphere

CLEARANCE = 0.4


def _context():
    """A realization's context on the four-part sphere, before its splits."""
    return start(*tetra_sphere(), RealizeOptions(clearance=CLEARANCE))


def _serial(ctx):
    lo, hi = ctx.lo - ctx.pad, ctx.hi + ctx.pad
    return clearance_split(ctx.shape, ctx.model, ctx.part, lo, hi, CLEARANCE, ctx.diag, ctx.opts.tooth_corner)


def _dump(shape: bd.Shape) -> str:
    fd, path = tempfile.mkstemp(suffix=".brep")
    os.close(fd)
    try:
        BRepTools.Write_s(shape.wrapped, path)
        return open(path).read()
    finally:
        os.unlink(path)


def test_the_childs_pieces_are_the_serial_split():
    ctx = _context()
    ahead = ClearanceAhead(ctx)
    assert ahead.task is not None and ahead.task.proc is not None  # made in a forked child
    pieces, planes, attempts, checked = ahead.pieces_for(ctx)
    s_pieces, s_planes, s_attempts, s_checked = _serial(ctx)
    assert attempts == s_attempts and len(pieces) == len(s_pieces) == 4
    assert len(planes) == len(s_planes)
    assert all(np.array_equal(n, m) and d == e for (n, d), (m, e) in zip(planes, s_planes))  # (normal, offset)
    for got, want in zip(pieces, s_pieces):
        g, w = got.solids(), want.solids()
        assert len(g) == len(w) == 1
        assert checked[hash(g[0])] == s_checked[hash(w[0])]  # BRepCheck's verdict and the precise volume
        assert abs(g[0].volume - w[0].volume) <= 1e-12 * w[0].volume
        assert len(g[0].faces()) == len(w[0].faces()) and len(g[0].edges()) == len(w[0].edges())
    assert not mp.active_children()


def test_the_same_bits_without_a_child(monkeypatch):
    """A machine that cannot fork splits in the parent and hands the pieces over the same way: the design
    does not depend on the number of cores."""
    ctx = _context()
    forked = ClearanceAhead(ctx).pieces_for(ctx)[0]
    monkeypatch.setattr(side_process, "_can_fork", lambda: False)
    here = ClearanceAhead(ctx)
    assert here.task is not None and here.task.proc is None
    in_parent = here.pieces_for(ctx)[0]
    assert [_dump(a) for a in forked] == [_dump(b) for b in in_parent]


def test_dropped_when_the_nominal_split_changed_the_model():
    ctx = _context()
    ahead = ClearanceAhead(ctx)
    pair = next(k for k, p in enumerate(ctx.model.pairs) if p.teeth)
    ctx.model = drop_tooth(ctx.model, pair, 0)  # what a dihedral repair does: a new model
    assert ahead.pieces_for(ctx) is None
    assert not mp.active_children()


def test_a_realization_with_clearance_takes_the_childs_pieces(monkeypatch):
    shape, model = tetra_sphere()
    taken: list[bool] = []
    real_pieces_for = ClearanceAhead.pieces_for

    def spy(self, ctx):
        task = self.task
        out = real_pieces_for(self, ctx)
        taken.append(out is not None and task.from_child)
        return out

    monkeypatch.setattr(ClearanceAhead, "pieces_for", spy)
    r = realize(shape, model, clearance=CLEARANCE)
    assert taken == [True]
    assert r.checks["clearance"]["tiling"]["ok"] and len(r.parts) == 4
    assert not mp.active_children()
    taken.clear()
    realize(shape, model)  # no clearance: no second split
    assert taken == []


def test_bytes_keep_the_solids_order_and_shared_faces():
    from OCP.BRepAlgoAPI import BRepAlgoAPI_BuilderAlgo
    from OCP.TopTools import TopTools_ListOfShape

    args = TopTools_ListOfShape()
    for x in (0.0, 10.0):  # two touching boxes: the general fuse gives two solids sharing one face
        args.Append(bd.Box(10, 10, 10).moved(bd.Location((x, 0, 0))).wrapped)
    glued = BRepAlgoAPI_BuilderAlgo()
    glued.SetArguments(args)
    glued.Build()
    pair = bd.Compound(glued.Shape()).solids()
    solids = [pair[1], pair[0], bd.Solid(bd.Sphere(3).wrapped)]

    def tfaces(ss):
        return {f.wrapped.TShape() for s in ss for f in s.faces()}

    assert len(tfaces(pair)) == 11
    back = from_bytes(to_bytes(solids))
    assert [s.volume for s in back] == pytest.approx([s.volume for s in solids], rel=1e-12)
    assert np.allclose([tuple(s.center()) for s in back], [tuple(s.center()) for s in solids], atol=1e-12)
    assert len(tfaces(back[:2])) == 11
