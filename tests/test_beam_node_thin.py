"""The built-in beam nodes the thin-material rule used to refuse (docs/design.md section 7, "Cone planes onto
concave edges" and "Teeth the clearance thins").

joint_post4 (a post split at the node, beams along +x and +y; 30 mm sections, tau 4.67 mm): around the
sphere rule's centre (2.6, 2.6, 2.5) the cone plane between the +x beam and the lower post, x + z = 5.1,
meets the beam's underside z = -15 at x = 20.1, 5.1 mm beyond the concave edge x = 15 where the beam
meets the post: a 45 degree wedge across the beam (and its twin under the +y beam).  The five planes x = y,
x = +-z, y = +-z pass through the concave edges they run beside only when the centre is the node (0, 0, 0),
by hand.  joint_tetra4 with a clearance of 0.2 mm: its teeth are 4.76 mm wide (the kinematic stage relaxed
its margin to tau / 2), built 4.56 mm, thinner than tau 4.66 mm; widened to 1.01 (tau + c) they keep tau.
The verdicts are checked with tests/test_thin_aware_centre.occt_thin_share, which shares nothing with the
design code (exact B-rep faces sampled in their own parameters, OCCT's ray/shape intersection).
"""

from __future__ import annotations

import numpy as np

import core
from core.fabrication.thickness import MAX_EXCESS, default_tau
from core.kinematic_design.edge_snap import concave_edges, snapped_centre
from core.model import sphere as sphere_rule
from core.model.cones import cone_partition
from core.model.interface import InterfaceModel, PairInterface, ReferenceSphere, Tooth
from core.model.shape_probe import ShapeProbe
from core.realize import realize
from core.realize.tooth_widening import WIDEN, built_too_thin, widen_thin_teeth
from core.shapes import builtin_directions, builtin_shape
from tests.test_thin_aware_centre import occt_thin_share


def _bare(directions, centre) -> InterfaceModel:
    part = cone_partition(directions, centre)
    return InterfaceModel(
        part.directions,
        ReferenceSphere(np.asarray(centre, float), 1.0),
        [PairInterface(i, j, part.pair_normal(i, j), []) for i, j in part.pairs],
    )


def _worst_excess(parts, shape, tau: float) -> float:
    """The independent sampler's largest part share over the input's own share."""
    return max(occt_thin_share(p, tau) for p in parts) - occt_thin_share(shape, tau)


def test_post4_cone_planes_move_onto_the_concave_edges_and_the_wedges_go():
    post4, dirs = builtin_shape("joint_post4"), np.array(builtin_directions("joint_post4"))
    tau = default_tau(post4.bounding_box().diagonal)
    probe = ShapeProbe.from_any(post4)
    # the concave edges, by hand: a beam's top and bottom meet the post's side (its other side is flush
    # with the post's), and the two beams meet along the post's corner x = y = 15
    mids = concave_edges(post4, probe, tau).mean(axis=1)
    want = [(0, 15, 15), (0, 15, -15), (15, 0, 15), (15, 0, -15), (15, 15, 0)]
    assert sorted(map(tuple, np.round(mids, 9) + 0.0)) == sorted(want)
    rule = sphere_rule.reference_sphere(probe).center
    assert np.linalg.norm(rule) > 3.0  # the rule's centre is off the node
    centre, pairs = snapped_centre(post4, probe, cone_partition(dirs, rule), rule, tau)
    assert centre is not None and np.allclose(centre, 0.0, atol=1e-9)
    assert len(pairs) == 5  # every plane but the two post halves' z = const one lies on an edge
    # the independent sampler on the bare cone faces' B-rep: wedges at the rule's centre, none at the node
    at_rule = realize(post4, _bare(dirs, rule), allow_thin=True, thin_repairs=0, motion_check=False)
    assert _worst_excess(at_rule.parts, post4, tau) > MAX_EXCESS
    at_node = realize(post4, _bare(dirs, centre), thin_repairs=0, motion_check=False)
    assert at_node.checks["thickness"]["ok"] and _worst_excess(at_node.parts, post4, tau) <= 0.005


def test_post4_design_is_valid_around_the_node_and_the_sampler_agrees():
    result = core.design("joint_post4", directions=builtin_directions("joint_post4"), clearance=0.2)
    assert result.valid and result.report.unique_coordinate_motion
    search = result.record["centre_search"]
    assert search["rule_excess"] > MAX_EXCESS and np.allclose(search["centre"], 0.0, atol=1e-9)
    assert search["tried"][-1]["onto_edges"] and search["tried"][-1]["excess"] <= 0.01
    assert result.record["thin_material"]["ok"]
    tau = result.record["thin_material"]["tau"]
    assert _worst_excess(result.parts, result.shape, tau) <= MAX_EXCESS


def test_no_concave_edge_no_move():
    box = builtin_shape("box")
    probe = ShapeProbe.from_any(box)
    dirs = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 0, 1.0]])
    centre = probe.centroid
    tau = default_tau(box.bounding_box().diagonal)
    assert len(concave_edges(box, probe, tau)) == 0
    assert snapped_centre(box, probe, cone_partition(dirs, centre), centre, tau) == (None, [])


def test_a_tooth_the_clearance_thins_is_widened_about_its_centre():
    dirs = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    part = cone_partition(dirs, np.zeros(3))
    tau, c = 4.66, 0.2
    thin = Tooth([0, 0, 0], [0, 1, 0], 2.38, 6.0, 4.66, owner=0)  # 4.76 wide, built 4.56 < tau
    thick = Tooth([0, 20, 0], [0, 1, 0], 2.45, 6.0, 4.66, owner=0)  # 4.90 wide, built 4.70
    assert built_too_thin(thin, tau, c) and not built_too_thin(thick, tau, c)
    model = InterfaceModel(dirs, ReferenceSphere(np.zeros(3), 1.0), [PairInterface(0, 1, [1, 0, 0], [thin, thick])])
    out = widen_thin_teeth(model, part, tau, c, margin=c)
    assert out is not None
    wide, kept = out[0].pairs[0].teeth
    assert np.isclose(2 * wide.half_u, WIDEN * (tau + c)) and wide.half_v == 6.0 and wide.depth == 4.66
    assert np.allclose(wide.center, 0.0) and kept.half_u == 2.45 and model.pairs[0].teeth[0].half_u == 2.38
    assert [e["tooth"] for e in out[1]] == [0] and out[1][0]["action"].startswith("widened")
    # a neighbour within the clearance of the wider footprint: kept thin, nothing to rebuild
    near = Tooth([0, 2.38 + 0.25 + 2.45, 0], [0, 1, 0], 2.45, 6.0, 4.66, owner=0)  # 0.25 apart, 0.18 once widened
    crowded = InterfaceModel(dirs, ReferenceSphere(np.zeros(3), 1.0), [PairInterface(0, 1, [1, 0, 0], [thin, near])])
    assert widen_thin_teeth(crowded, part, tau, c, margin=c) is None


def test_tetra4_with_clearance_is_valid_after_widening_and_the_sampler_agrees():
    dirs = builtin_directions("joint_tetra4")
    result = core.design("joint_tetra4", directions=dirs, clearance=0.2)
    assert result.valid and result.report.unique_coordinate_motion
    thick = result.record["realization"]["checks"]["thickness"]
    assert thick["ok"] and any(c["action"].startswith("widened") for r in thick["repairs"] for c in r["changes"])
    tau = thick["tau"]
    assert _worst_excess(result.parts, result.shape, tau) <= MAX_EXCESS
    # the same teeth unwidened: the sampler sees the thin teeth too
    unwidened = realize(result.shape, result.kinematic.model, clearance=0.2, allow_thin=True, thin_repairs=0)
    assert not unwidened.checks["thickness"]["ok"] and _worst_excess(unwidened.parts, result.shape, tau) > MAX_EXCESS
