"""A fillet child that judges, meshes and screens its result (docs/design.md 17.8) hands over what the
parent would compute on the fillet made in-process: OCCT's volume, the mesh to_manifold makes, the screen
of that mesh (and the solid carries that triangulation); a realization with rounds records the screens
of its final parts meshed afresh at the deflection of the parts before rounding.  The child makes no
manifold3d call (its TBB pool can hang in a forked child, docs/design.md 17.13)."""

from __future__ import annotations

import os

import build123d as bd
import numpy as np
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps

import core.geometry.tessellation as tessellation
from core.geometry.mass import mass_properties
from core.geometry.tessellation import ROUNDED_ANGLE, mesh_deflection, to_manifold
from core.realize.attempts import Attempt, fillet_shape
from core.realize.realization import realize
from core.realize.tiling import mesh_self_crossings
from core.shapes import builtin_shape
from tests.test_realize import TETRA, _plain_model

BLOCK = bd.Solid(bd.Box(30, 20, 10).wrapped)
TOP_EDGES = [k for k, e in enumerate(BLOCK.edges()) if e.center().Z > 4.9]


def _fresh(shape: bd.Shape) -> bd.Solid:
    """A deep copy without any triangulation or remembered mass properties."""
    return bd.Solid(BRepBuilderAPI_Copy(shape.wrapped, True, False).Shape())


def test_the_child_hands_over_the_solid_its_volume_mesh_and_screen():
    att = Attempt(BLOCK, TOP_EDGES, 2.0, 10.0, mesh_deflection=0.05)
    got, status, _ = att.finish()
    assert status == "ok" and att.mesh is not None
    here = fillet_shape(BLOCK, TOP_EDGES, 2.0).solids()[0]  # the same fillet made in this process
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(here.wrapped, props)
    again = GProp_GProps()
    BRepGProp.VolumeProperties_s(_fresh(got).wrapped, again)
    assert mass_properties(got)[0] == props.Mass() == again.Mass()
    # the rounds take (1 - pi/4) r^2 per mm of the 100 mm of top edges, counted twice within r of a corner
    assert 0 < (1 - np.pi / 4) * 2.0**2 * 100 - (BLOCK.volume - props.Mass()) < 4 * (1 - np.pi / 4) * 2.0**3
    mesh = to_manifold(here, 0.05, interior_angle=ROUNDED_ANGLE)
    carried = to_manifold(got, 0.05)  # the solid came with the child's triangulation: no new mesh
    for made in (att.mesh, carried):
        assert np.array_equal(made.vertices, mesh.vertices)
        assert np.array_equal(made.triangles, mesh.triangles)
        assert np.array_equal(made.face_ids, mesh.face_ids)
    assert att.mesh.manifold.volume() == mesh.manifold.volume()
    assert att.screen == mesh_self_crossings(mesh, None) == {"crossing_pairs": 0, "tested": "all pairs"}


def test_the_child_leaves_manifold3d_to_the_parent(monkeypatch):
    """manifold3d in a child raises there (it would be reported as a failed attempt); the parent builds
    the watertight mesh from the child's arrays, the same as to_manifold's."""
    parent, real = os.getpid(), tessellation.mf.Manifold

    def parent_only(*args, **kw):
        if os.getpid() != parent:
            raise AssertionError("manifold3d called in a fillet child")
        return real(*args, **kw)

    monkeypatch.setattr(tessellation.mf, "Manifold", parent_only)
    att = Attempt(BLOCK, TOP_EDGES, 2.0, 10.0, mesh_deflection=0.05)
    got, status, _ = att.finish()
    assert status == "ok" and att.mesh is not None and att.mesh.manifold is not None
    mesh = to_manifold(fillet_shape(BLOCK, TOP_EDGES, 2.0).solids()[0], 0.05, interior_angle=ROUNDED_ANGLE)
    assert np.array_equal(att.mesh.triangles, mesh.triangles)
    assert att.mesh.manifold.volume() == mesh.manifold.volume()


def test_a_rejected_result_brings_no_mesh():
    att = Attempt(BLOCK, TOP_EDGES, 500.0, 10.0, mesh_deflection=0.05)
    got, status, _ = att.finish()
    assert got is None and status in ("occt failed", "result not one valid solid")
    assert att.mesh is None and att.screen is None


def test_a_rounded_realization_records_the_screens_of_its_final_parts():
    r = realize(builtin_shape("box"), _plain_model(TETRA, (0, 0, 0)), fillet=2.0, motion_check=False)
    assert r.checks["fillet"]["filleted_edges"] > 0
    # the rounded parts are meshed at the deflection of the parts before rounding (no clearance: the nominal ones)
    deflection = mesh_deflection(r.nominal_parts)
    fresh = [to_manifold(_fresh(p), deflection, interior_angle=ROUNDED_ANGLE) for p in r.parts]
    screened = r.checks["self_intersection"]["screened"]
    assert screened == {str(i + 1): mesh_self_crossings(m, None) for i, m in enumerate(fresh)}


def test_a_fillet_child_starts_under_a_stdin_without_close(monkeypatch):
    """In FreeCAD's GUI sys.stdin has no close(): the child died at its start and every fillet counted as
    stopped at its CPU limit (core.side_process.start_forked)."""
    monkeypatch.setattr("sys.stdin", object())  # no close(), like FreeCAD's console stream
    res, status, _ = Attempt(BLOCK, TOP_EDGES, 2.0, 10.0).finish()
    assert status == "ok" and res is not None


def test_the_part_with_the_most_edges_is_rounded_first(monkeypatch):
    """The first attempts start in decreasing order of their edge counts (docs/design.md 17.25: the longest
    attempt, and a failure's r/2 retry after it, must not start last); each part gets its own result."""
    from core.realize import fillet

    started: list[int] = []
    real_attempt = fillet.Attempt

    def spy(part, edge_ids, *args, **kw):
        started.append(len(edge_ids))
        return real_attempt(part, edge_ids, *args, **kw)

    monkeypatch.setattr(fillet, "Attempt", spy)
    edges = [TOP_EDGES[:1], TOP_EDGES, TOP_EDGES[:2]]
    out, infos = fillet.fillet_parts([BLOCK] * 3, edges, 1.0, 10.0, 30.0)
    assert started == [4, 2, 1]
    assert [i["filleted"] for i in infos] == [1, 4, 2]
    for got, e in zip(out, edges):
        assert abs(got.volume - fillet_shape(BLOCK, e, 1.0).volume) <= 1e-9 * BLOCK.volume
