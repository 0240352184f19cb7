"""The cone centre chosen against thin material (core/kinematic_design/thin_aware.py).

A thick-walled cup (wall 16 mm, bottom 10 mm, tau 2.46 mm) cut by three vertical planes (planar3): the
sphere rule puts the centre in the wall, where two of the three cone planes cross the curved wall
obliquely and leave wedges; on the cup's axis they are meridian planes and meet every wall square.
The verdicts are checked with a sampler that shares nothing with the design code: points on the exact
B-rep faces (a grid in each face's own parameters, weighted by its area element), the inward normal
of the exact surface, and OCCT's ray/shape intersection for the wall thickness.
"""

from __future__ import annotations

import build123d as bd
import numpy as np
from OCP.BRepGProp import BRepGProp_Face
from OCP.BRepTools import BRepTools
from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
from OCP.gp import gp_Dir, gp_Lin, gp_Pnt, gp_Pnt2d, gp_Vec
from OCP.IntCurvesFace import IntCurvesFace_ShapeIntersector
from OCP.TopAbs import TopAbs_IN

import core
from core.fabrication.thickness import MAX_EXCESS, default_tau
from core.kinematic_design.thin_aware import centre_summary, thin_aware_centre
from core.model import sphere as sphere_rule
from core.model.cones import cone_partition
from core.model.interface import InterfaceModel, PairInterface, ReferenceSphere
from core.model.shape_probe import ShapeProbe
from core.realize import realize

PLANAR3 = np.array([[1.0, 0.0, 0.0], [-0.5, np.sqrt(3) / 2, 0.0], [-0.5, -np.sqrt(3) / 2, 0.0]])


def _cup(outer=40.0, inner=24.0, height=50.0, bottom=10.0) -> bd.Solid:
    return bd.Solid.make_cylinder(outer, height) - bd.Solid.make_cylinder(inner, height).moved(
        bd.Location((0, 0, bottom))
    )


def occt_thin_share(solid: bd.Solid, tau: float, grid: int = 16) -> float:
    """Share of `solid`'s area (mm^2 / mm^2) whose wall along the exact inward normal is thinner than
    tau mm: a grid x grid sample per face in its (u, v) range, kept inside the face's trim, weighted by
    |S_u x S_v| du dv; the thickness is OCCT's first ray hit from the point along the inward normal."""
    ix = IntCurvesFace_ShapeIntersector()
    ix.Load(solid.wrapped, 1e-7)
    size = solid.bounding_box().diagonal
    thin = total = 0.0
    for face in solid.faces():
        f = face.wrapped
        u0, u1, v0, v1 = BRepTools.UVBounds_s(f)
        du, dv = (u1 - u0) / grid, (v1 - v0) / grid
        prop, trim = BRepGProp_Face(f), BRepTopAdaptor_FClass2d(f, 1e-9)
        for u in u0 + du * (np.arange(grid) + 0.5):
            for v in v0 + dv * (np.arange(grid) + 0.5):
                if trim.Perform(gp_Pnt2d(u, v)) != TopAbs_IN:
                    continue
                p, n = gp_Pnt(), gp_Vec()
                prop.Normal(u, v, p, n)  # outward (the face's orientation applied), length = area element
                w = n.Magnitude() * du * dv
                if w <= 0:
                    continue
                inward = gp_Dir(-n.X(), -n.Y(), -n.Z())
                ix.Perform(gp_Lin(p, inward), 1e-6 * size, 2 * size)
                hits = [ix.WParameter(k) for k in range(1, ix.NbPnt() + 1)]
                hits = [h for h in hits if h > 1e-6 * size]
                total += w
                if hits and min(hits) < tau:
                    thin += w
    return thin / total


def _bare(centre) -> InterfaceModel:
    part = cone_partition(PLANAR3, centre)
    return InterfaceModel(
        part.directions,
        ReferenceSphere(np.asarray(centre, float), 1.0),
        [PairInterface(i, j, part.pair_normal(i, j), []) for i, j in part.pairs],
    )


def test_the_centre_leaves_the_wall_and_its_cone_faces_leave_no_wedges():
    cup = _cup()
    tau = default_tau(cup.bounding_box().diagonal)
    rule = sphere_rule.reference_sphere(ShapeProbe.from_any(cup)).center
    assert 24.0 < np.hypot(rule[0], rule[1]) < 40.0  # the rule's centre lies in the wall
    centre, log = thin_aware_centre(cup, cup, PLANAR3)
    assert centre is not None and np.hypot(centre[0], centre[1]) < 5.0 and 0.0 < centre[2] < 10.0
    assert log["rule_excess"] > 0.1 and log["tried"][-1]["excess"] <= 0.01
    assert centre_summary(log)[0].startswith("cone centre: moved to [")
    input_share = occt_thin_share(cup, tau)
    assert input_share < 0.005  # the cup itself is thick everywhere
    # the rule's centre: its cone faces leave wedges, seen by the independent sampler too
    at_rule = realize(cup, _bare(rule), allow_thin=True, thin_repairs=0, motion_check=False)
    assert max(occt_thin_share(p, tau) for p in at_rule.parts) - input_share > 0.08
    # the chosen centre: the final B-rep of its cone faces keeps the rule (the design's and the sampler's)
    moved = realize(cup, _bare(centre), thin_repairs=0, motion_check=False)
    assert moved.checks["thickness"]["ok"]
    for p in moved.parts:
        assert occt_thin_share(p, tau) - input_share <= MAX_EXCESS
    # the pipeline designs with it (and says so); a user's centre is never moved
    kin = core.design(cup, directions=PLANAR3, stage="kinematic")
    assert np.allclose(kin.record["sphere"]["center"], centre)
    assert np.allclose(kin.record["centre_search"]["centre"], centre)
    assert thin_aware_centre(cup, cup, PLANAR3, sphere=rule.tolist()) == (rule.tolist(), None)


def test_a_shape_no_centre_can_save_is_saved_by_separating_steps():
    """A box cut by the six axis directions' cones (the house's octa6): every cone plane meets the box's
    faces at 45 degrees wherever the centre is, so each cut leaves a strip tau wide on both faces of
    its acute side.  No centre passes and the rule's is kept; the separating steps
    (core/realize/thin_steps.py) then give the wedges to the neighbours and the design is valid."""
    box = bd.Solid.make_box(100.0, 60.0, 60.0)
    octa6 = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    centre, log = thin_aware_centre(box, box, octa6)
    assert centre is None and log["rule_excess"] > 0.05 and len(log["tried"]) >= 1
    assert all(t["clear_failure"] for t in log["tried"])
    result = core.design(box, directions=octa6, max_candidates=1, kinematic_retries=0)
    assert result.report.unique_coordinate_motion
    assert result.record["centre_search"]["centre"] is None
    assert "kept the rule's" in centre_summary(result.record["centre_search"])[0]
    assert result.realization.checks["thin_prescreen"]["separating_steps"]["built"]
    assert result.realization.model.steps and result.realization.checks["thickness"]["ok"]
