"""The overlap screen meshes a part whose rounds left um edges (core/contacts/overlap.py `_manifold`,
docs/design.md 17.22): part 2 of `design sphere --parts 6 --clearance 0.2 --fillet 1` rounded at 1 mm with its
last edge first (the order tried in 17.22; the stage rounds it at 0.5 mm; tests/data, binary B-rep as a fillet
child hands it over) has a cut face bounded by 1-3 um edges that BRepMesh leaves without triangles at the
screen's 0.1 mm / 0.5 rad, on the part and on a fresh copy, so the screen sent every pair of it to the exact
boolean (0.4 s each).  A copy without those edges meshes closed."""

from __future__ import annotations

import build123d as bd
import numpy as np
from rounded_part_data import rounded_part
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy

from core.contacts.overlap import _closed_mesh, _manifold, overlap_volumes


def test_a_part_with_um_edges_gets_a_closed_inscribed_screen_mesh(tmp_path):
    part = rounded_part(tmp_path)
    assert min(e.length for e in part.edges() if e.length > 0) < 0.005  # the um edges the rounds left
    centre = np.array(tuple(part.center()))
    copy = BRepBuilderAPI_Copy(part.wrapped, False, False).Shape()
    assert _closed_mesh(copy, centre, 0.1) is None  # what the screen met before its last copy
    mesh = _manifold(part.wrapped, centre, 0.1)
    assert mesh is not None
    # inscribed: a little less than the solid (chords inside the sphere), never more
    assert 0.97 * part.volume < mesh.volume() < part.volume


def test_the_screen_still_sends_a_real_overlap_to_the_boolean(tmp_path, monkeypatch):
    """The part and its copy moved 0.5 mm overlap by ~98 % of the part (the screen's meshes say so): the
    pair goes on to the exact boolean.  (OCCT's common of this pair comes back empty, 0 mm^3, so the
    boolean is replaced by a spy here: what is tested is that the screen does not decide it.)"""
    import core.contacts.overlap as overlap

    part = rounded_part(tmp_path)
    moved = part.moved(bd.Location((0.5, 0.0, 0.0)))
    calls = []
    monkeypatch.setattr(overlap, "_common_volume", lambda a, b, *_: calls.append((a, b)) or 1.0)
    assert overlap_volumes([part, moved], 1e-6, gap=0.2) == [(0, 1, 1.0)]
    assert len(calls) == 1
    centre = np.array(tuple(part.center()))
    screen = _manifold(part.wrapped, centre, 0.1) ^ _manifold(moved.wrapped, centre, 0.1)
    assert screen.volume() > 0.95 * part.volume
