"""Separating steps (core/realize/thin_steps.py): a plate cut by two 45 degree cone planes, whose middle part
would keep two acute wedges along the top face.  The thin share is measured here with trimesh's own sampler
and ray caster (not the project's thin rule), the contacts are classified by core.verify, and the step's
position is computed by hand."""

from __future__ import annotations

import build123d as bd
import numpy as np
import pytest
import trimesh

import core
from core.fabrication.thickness import default_tau
from core.model.cones import cone_partition
from core.model.interface import InterfaceModel, PairInterface, ReferenceSphere
from core.realize import realize
from core.realize.thin_steps import WIDEN, plan_steps

# plate 60 x 40 x 10 around the origin; the middle part (+z) is the V z >= |x| between two 45 degree planes
DIRS = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])


def _plate() -> bd.Solid:
    return bd.Solid.make_box(60.0, 40.0, 10.0).moved(bd.Location((-30.0, -20.0, -5.0)))


def _bare() -> tuple[InterfaceModel, object]:
    part = cone_partition(DIRS, [0.0, 0.0, 0.0])
    pairs = [PairInterface(i, j, part.pair_normal(i, j), []) for i, j in part.pairs]
    return InterfaceModel(DIRS, ReferenceSphere(np.zeros(3), 4.0), pairs), part


def _thin_share(solid: bd.Solid, tau: float, n: int = 1500) -> float:
    """Area share of `solid`'s surface whose wall, along the inward normal, is thinner than tau (mm):
    trimesh's area-weighted sampler on a tessellation, rays cast against the exact B-rep (OCCT)."""
    from OCP.gp import gp_Dir, gp_Lin, gp_Pnt
    from OCP.IntCurvesFace import IntCurvesFace_ShapeIntersector

    verts, tris = solid.tessellate(1e-3)
    mesh = trimesh.Trimesh(np.array([tuple(v) for v in verts]), np.array(tris), process=True)
    pts, face = trimesh.sample.sample_surface(mesh, n, seed=7)
    normals = mesh.face_normals[face] * (1.0 if mesh.volume > 0 else -1.0)
    rays = IntCurvesFace_ShapeIntersector()
    rays.Load(solid.wrapped, 1e-7)
    skip = 1e-5
    thin = 0
    for p, nrm in zip(pts, normals):
        rays.Perform(gp_Lin(gp_Pnt(*map(float, p)), gp_Dir(*map(float, -nrm))), skip, tau)
        thin += rays.NbPnt() > 0
    return thin / n


def test_the_step_lies_where_the_wedge_is_1_25_tau_thick_and_has_no_blocking_face():
    plate = _plate()
    tau = default_tau(plate.bounding_box().diagonal)
    _, part = _bare()
    steps = plan_steps(plate, part, tau)
    # by hand: the middle part (index 1) loses both top corners, one to each side part
    assert sorted((s.loser, s.gainer) for s in steps) == [(1, 0), (1, 2)]
    for s in steps:
        side = 1.0 if s.gainer == 0 else -1.0
        # the step plane is vertical (normal along -+x, towards the middle part) at |x| = 5 - 1.25 tau
        assert s.normals[0] == pytest.approx([-side, 0.0, 0.0], abs=1e-9)
        assert -s.offsets[0] == pytest.approx(5.0 - WIDEN * tau * 1.0, abs=1e-6)  # cot 45 = 1
        rel = DIRS[s.loser] - DIRS[s.gainer]
        assert np.all(s.normals @ rel >= -1e-12)  # every new face separates or slides


def test_steps_remove_the_wedges_thin_share_counted_independently():
    plate = _plate()
    tau = default_tau(plate.bounding_box().diagonal)
    model, _ = _bare()
    before = realize(plate, model, allow_thin=True, thin_repairs=0, motion_check=False)  # no pre-screen: no steps
    after = realize(plate, model, thin_repairs=0, motion_check=False)
    assert not before.model.steps and len(after.model.steps) == 2
    assert after.checks["thin_prescreen"]["separating_steps"]["steps"] == 2
    shares_before = [_thin_share(p, tau) for p in before.parts]
    shares_after = [_thin_share(p, tau) for p in after.parts]
    # the V part: strips tau wide on its top face and on both cone faces (about 23 % of its area)
    assert shares_before[1] > 0.15
    assert max(shares_after) <= 0.0 + 0.02  # the input box has no thin wall
    # the parts still tile the plate, and the step faces separate under the requested motion
    assert sum(p.volume for p in after.parts) == pytest.approx(plate.volume, rel=1e-9)
    report = core.verify(after.parts, directions=DIRS.tolist())
    counts = report.contact_counts()
    requested = counts.get("requested", counts)
    assert requested["blocking"] == 0 and requested["separating"] > 0


def test_the_bare_cones_plan_is_made_once_per_design_and_measures_its_steps():
    from core.realize import thin_steps

    plate = _plate()
    tau = default_tau(plate.bounding_box().diagonal)
    _, part = _bare()
    plan = thin_steps.bare_plan(plate, part, tau)
    assert plan.bare_fails and len(plan.steps) == 2  # the two 45 deg wedges of the middle part
    assert thin_steps.bare_plan(plate, part, tau) is plan  # every candidate shares it
    # the steps clear the wedges (the test above counts that with trimesh and OCCT rays)
    assert plan.stepped_ok and plan.stepped_excess == thin_steps.stepped_bare_excess(plate, part, plan.steps, tau)
