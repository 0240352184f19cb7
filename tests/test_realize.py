"""Realization: exact parts that tile the shape, fabrication checks, clearance, fillets, finite motion.

Models are built by hand (tests/example_model.py: ridge teeth fitted into their half-slabs),
so these tests do not depend on the kinematic search.
"""

from __future__ import annotations

import copy

import build123d as bd
import numpy as np
import pytest

from core.errors import InputError
from core.model.cones import cone_partition
from core.model.interface import InterfaceModel, PairInterface, ReferenceSphere
from core.realize import RealizationError, name_parts, realize
from tests.example_model import example_model
from core.realize.fabrication import plane_key_faces, small_dihedrals
from core.realize.fillet import fillet_part, outer_cut_edges
from core.realize.gaps import mating_gaps
from core.realize.motion_check import finite_motion
from core.realize.tiling import pairwise_overlaps, solid_report, tiling_check
from core.shapes import builtin_shape

TETRA = [[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]
OCTA = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]


def assert_tiles(parts, shape, rel=1e-6):
    """Volumes add up, each part is one valid closed solid, no two parts share volume (exact OCCT)."""
    vol = shape.volume
    for p in parts:
        r = solid_report(p)
        assert r["solids"] == 1 and r["shells"] == 1 and r["valid"] and r["closed"], r
        assert r["volume"] > 1e-3 * vol
    total = sum(p.volume for p in parts)
    assert abs(total - vol) / vol <= rel, (total, vol)
    overlaps = pairwise_overlaps(parts)
    assert max(overlaps.values(), default=0.0) <= rel * vol, overlaps


@pytest.fixture(scope="module")
def sphere4():
    shape = builtin_shape("sphere")
    model = example_model(shape, TETRA, teeth_per_pair=2)
    return shape, model, realize(shape, model, clearance=0.4)


def test_sphere_k4_tiles_and_has_teeth(sphere4):
    shape, model, r = sphere4
    assert sum(len(p.teeth) for p in r.model.pairs) == 12  # every hand-made tooth survived
    assert_tiles(r.nominal_parts, shape)
    assert r.checks["tiling"]["ok"] and abs(r.checks["tiling"]["volume_rel_error"]) < 1e-6
    # teeth make the parts more than plain cones: many more faces than 1 sphere patch + 3 planes
    assert all(len(p.faces()) > 10 for p in r.nominal_parts)
    assert all(p.label in ("", None) for p in r.parts)  # realize() neither names nor colours
    name_parts(r)
    assert [p.label for p in r.parts + r.nominal_parts] == [f"part {i}" for i in range(1, 5)] * 2
    assert len({str(p.color) for p in r.parts}) == 4
    assert set(r.timings) >= {"split", "tiling", "total"}
    assert set(r.checks["ran"]) >= {
        "teeth",
        "dihedral",
        "islands",
        "tiling",
        "thickness",
        "clearance",
        "finite_motion",
        "self_intersection",
    }
    assert r.checks["self_intersection"]["bad_parts"] == []


def test_sphere_k4_clearance_gap_is_exact(sphere4):
    shape, model, r = sphere4
    c = 0.4
    gaps = r.checks["clearance"]
    assert abs(gaps["min_gap"] - c) <= 1e-6 and abs(gaps["max_gap"] - c) <= 1e-6
    assert len(gaps["mating_pairs"]) == 6
    # measure independently: every facing planar face pair of neighbours is exactly c apart
    for a in range(4):
        for b in range(a + 1, 4):
            g = mating_gaps(r.parts[a], r.parts[b], c, 1e-6)
            assert g, (a, b)
            assert max(abs(x - c) for x in g) <= 1e-6
    for p in r.parts:
        assert solid_report(p)["solids"] == 1 and p.is_valid
    assert max(pairwise_overlaps(r.parts).values()) == pytest.approx(0.0, abs=1e-9 * shape.volume)
    lost = shape.volume - sum(p.volume for p in r.parts)
    assert 0 < lost < 0.05 * shape.volume
    # the clearance tiling record reuses the split's BRepCheck and volumes: a fresh check agrees
    fresh = tiling_check(r.parts, shape.volume, expect_full=False)
    assert {k: v for k, v in fresh.items() if k not in ("parts", "pairs_checked", "max_pair_overlap")} == {
        k: v for k, v in gaps["tiling"].items() if k not in ("pairs_checked", "max_pair_overlap")
    }


def test_sphere_k4_finite_motion_frees_and_reverse_collides(sphere4):
    shape, model, r = sphere4
    fm = r.checks["finite_motion"]
    assert fm["ok"] and not fm["collisions"]
    # the teeth interlock: parts come free only after moving at least the tooth depth
    assert fm["free_distance"] > 0.5 * min(t.depth for p in r.model.pairs for t in p.teeth)
    bad = finite_motion(r.nominal_parts, -np.asarray(TETRA, float), n_samples=3)
    assert not bad["ok"] and bad["collisions"]


def test_motion_stays_unique_along_the_first_part_of_the_path(sphere4):
    pytest.importorskip("core.contacts.planar")
    from core.realize.motion_check import path_uniqueness

    shape, model, r = sphere4
    s1 = r.checks["finite_motion"]["first_pair_free_at_s"]
    steps = path_uniqueness(r.nominal_parts, TETRA, [0.3 * s1])
    assert steps[0]["unique"] and steps[0]["dof"] == 1 and steps[0]["blocking"] == 0, steps
    # a wrong motion: swapping two directions is not in the null space of the sliding walls
    swapped = np.array(TETRA, float)[[1, 0, 2, 3]]
    moved_ok = path_uniqueness(r.nominal_parts, swapped, [0.0])[0]
    assert not moved_ok["unique"]


def test_sphere_k4_unique_coordinate_motion_on_realized_parts(sphere4):
    from core.verifier import verify

    shape, model, r = sphere4
    rep = verify(r.nominal_parts, directions=TETRA).to_dict()
    assert rep["unique_coordinate_motion"] is True, rep["reason"]
    assert rep["contacts"]["blocking"] == 0


def test_sphere_k6_tiles():
    shape = builtin_shape("sphere")
    r = realize(shape, example_model(shape, OCTA, teeth_per_pair=2), motion_check=False)
    assert sum(len(p.teeth) for p in r.model.pairs) == 24
    assert_tiles(r.nominal_parts, shape)
    assert r.checks["dihedral"]["repairs"] == []


def test_torus_k4_tiles():
    shape = builtin_shape("torus")
    model = example_model(shape, TETRA, teeth_per_pair=1, margin_frac=0.3)
    assert sum(len(p.teeth) for p in model.pairs) >= 4
    r = realize(shape, model, motion_check=False, allow_thin=True)
    assert_tiles(r.nominal_parts, shape)
    # the kinematic margin is below 2 % of the diagonal here: the tooth check lists the thin teeth
    assert r.checks["teeth"]["thin"] and r.checks["thickness"]["ran"]


def test_bowl_k4_tiles():
    shape = builtin_shape("bowl")
    model = example_model(shape, TETRA, teeth_per_pair=1, margin_frac=0.2, depth_frac=0.5, width_frac=0.3)
    assert sum(len(p.teeth) for p in model.pairs) >= 3
    # this hand-made model's centre sits in the bowl's base: the cone faces leave wedges there
    r = realize(shape, model, motion_check=False, allow_thin=True, thin_repairs=0)
    assert_tiles(r.nominal_parts, shape)
    assert r.checks["thickness"]["ok"] is False and r.checks["thickness"]["thin_parts"]


def _plain_model(directions, center, radius=5.0) -> InterfaceModel:
    part = cone_partition(directions, center)
    return InterfaceModel(
        directions,
        ReferenceSphere(center, radius),
        [PairInterface(i, j, part.pair_normal(i, j), []) for i, j in part.pairs],
    )


def _ushape() -> bd.Solid:
    base = bd.Solid.make_box(100, 20, 20).moved(bd.Location((-50, -10, 0)))
    p1 = bd.Solid.make_box(20, 20, 60).moved(bd.Location((-50, -10, 20)))
    p2 = bd.Solid.make_box(20, 20, 60).moved(bd.Location((30, -10, 20)))
    return (base + p1 + p2).solids()[0]


def test_islands_are_merged_with_and_without_clearance():
    shape = _ushape()
    model = _plain_model(OCTA, (0, 0, 10))  # the +z cone meets both pillar tops and a bit of the base
    r = realize(shape, model, clearance=0.4, motion_check=False, allow_thin=True, thin_repairs=0)  # islands only
    merged = r.checks["islands"]["merged"]
    assert len(merged) == 2 and all(m["from_part"] == 5 for m in merged)
    assert_tiles(r.nominal_parts, shape)
    for p in r.parts:
        assert solid_report(p)["solids"] == 1 and p.is_valid
    assert max(pairwise_overlaps(r.parts).values()) <= 1e-9 * shape.volume
    assert abs(r.checks["clearance"]["min_gap"] - 0.4) < 1e-6


def test_sharp_cone_wedge_is_rejected():
    # F_2 = {y >= 10 |x|}: its two cone faces meet at 11.4 deg < 18 deg
    shape = builtin_shape("sphere")
    model = _plain_model([[1, 0, 0], [0, 0.1, 0], [-1, 0, 0]], (0, 0, 0))
    with pytest.raises(RealizationError, match=r"meet at 11\.\d deg"):
        realize(shape, model, motion_check=False, allow_thin=True)
    # without allow_thin the wedge's thin material is predicted first, before any boolean
    with pytest.raises(RealizationError, match="predicted on a mesh split"):
        realize(shape, model, motion_check=False)


def test_dihedral_measure_on_known_solids():
    box = bd.Solid.make_box(10, 10, 10) - bd.Solid.make_box(5, 5, 20).moved(bd.Location((5, 5, -1)))
    angles = sorted(d["angle_deg"] for d in small_dihedrals(box, [True] * len(box.faces()), 361))
    assert angles[0] == pytest.approx(90) and angles[-1] == pytest.approx(270)
    wedge = bd.Solid.extrude(bd.Face(bd.Wire.make_polygon([(0, 0, 0), (10, 0, 0), (10, 1, 0)], close=True)), (0, 0, 5))
    small = small_dihedrals(wedge, [True] * len(wedge.faces()), 18)
    assert len(small) == 1 and small[0]["angle_deg"] == pytest.approx(np.degrees(np.arctan(0.1)))


def test_bad_teeth_are_repaired_or_dropped():
    shape = builtin_shape("sphere")
    model = example_model(shape, TETRA, teeth_per_pair=1)
    pair = model.pairs[0]
    good = pair.teeth[0]
    big = copy.deepcopy(good)
    big.depth = 60.0  # far out of its half-slab: pokes into a third cone
    big.center = big.center + 0.0
    pair.teeth = [big]
    far = model.pairs[1]
    t = copy.deepcopy(far.teeth[0])
    t.owner = 3 if 3 not in (far.i, far.j) else 2  # not a part of this pair
    far.teeth.append(t)
    twin = copy.deepcopy(model.pairs[2].teeth[0])  # exactly on top of its pair's first tooth
    model.pairs[2].teeth.append(twin)
    r = realize(shape, model, motion_check=False)
    rep = r.checks["teeth"]
    assert any(s["pair"] == [pair.i + 1, pair.j + 1] and s["after"][2] < 60 for s in rep["shrunk"])
    reasons = " | ".join(d["reason"] for d in rep["dropped"])
    assert "owner" in reasons and "overlaps" in reasons
    assert_tiles(r.nominal_parts, shape)
    # the shrunk tooth now sits in its half-slab
    part = cone_partition(r.model.directions, r.model.sphere.center)
    p0 = r.model.pairs[0]
    other = p0.j if p0.teeth[0].owner == p0.i else p0.i
    assert part.in_half_slab(other, p0.teeth[0].owner, p0.tooth_vertices(p0.teeth[0]), tol=1e-9).all()


def test_fillet_rounds_outer_cut_edges():
    shape = builtin_shape("box")
    model = _plain_model(TETRA, (0, 0, 0))
    r = realize(shape, model, fillet=2.0, motion_check=False)
    f = r.checks["fillet"]
    assert f["filleted_edges"] > 0
    for p, nom in zip(r.parts, r.nominal_parts):
        assert solid_report(p)["solids"] == 1 and p.is_valid
        assert p.volume < nom.volume
        assert any(face.geom_type != bd.GeomType.PLANE for face in p.faces())  # the rounds
    assert max(pairwise_overlaps(r.parts).values()) <= 1e-9 * shape.volume


def test_milling_rounds_concave_edges_and_their_mates():
    shape = builtin_shape("sphere")
    model = example_model(shape, TETRA, teeth_per_pair=1)
    for pair in model.pairs[2:]:  # two teeth keep the fillets (and this test) quick
        pair.teeth = []
    c, rm = 0.4, 1.5
    r = realize(shape, model, clearance=c, mill_radius=rm, motion_check=False)
    m = r.checks["milling"]
    assert m["pairs"] > 0 and m["convex_rounded"] > 0 and m["concave_rounded"] > 0
    assert m["overlap_after"] <= 1e-9 * shape.volume
    seen = set()
    for p in r.parts:
        assert solid_report(p)["solids"] == 1 and p.is_valid
        radii = {round(f.radius, 6) for f in p.faces() if f.geom_type == bd.GeomType.CYLINDER}
        assert radii <= {round(rm, 6), round(rm - c, 6)}
        seen |= radii
    assert seen == {round(rm, 6), round(rm - c, 6)}  # concave rounds at r, their mates at r - c
    assert max(pairwise_overlaps(r.parts).values()) <= 1e-9 * shape.volume


def test_fillet_part_reports_skipped_edges():
    shape = builtin_shape("box")
    r = realize(shape, _plain_model(TETRA, (0, 0, 0)), motion_check=False)
    p = r.nominal_parts[0]
    # cut faces of a box part: the planes through the centre (the box's own faces are off-centre)
    planes = [
        (np.asarray(n, float) / np.linalg.norm(n), 0.0) for n in (np.subtract(TETRA[0], TETRA[k]) for k in (1, 2, 3))
    ]
    is_cut = plane_key_faces(p, planes, 1e-6)
    assert sum(is_cut) == 3
    edges = outer_cut_edges(p, is_cut)
    assert len(edges) >= 6
    # a radius larger than the part cannot work: every edge is skipped and the part is unchanged
    out, info = fillet_part(p, edges, 500.0, time_limit=5.0, budget=5.0)
    assert info["filleted"] == 0 and len(info["skipped"]) == len(edges)
    assert out.volume == pytest.approx(p.volume)


def test_failed_split_is_retried_general_fuse_commons_fuzzy_then_with_a_moved_centre(monkeypatch):
    import core.realize.split_steps as rr

    calls = []
    real_split = rr.split_shape

    def flaky(shape, model, part, lo, hi, clearance, method="general_fuse", fuzzy=0.0, corner=0.0):
        pieces, planes = real_split(shape, model, part, lo, hi, clearance, method, fuzzy, corner)
        calls.append((model.sphere.center.copy(), method, fuzzy))
        if len(calls) <= 4:  # OCCT's silent failure: one part comes back empty, four times
            pieces[1] = bd.Compound([])
        return pieces, planes

    monkeypatch.setattr(rr, "split_shape", flaky)
    shape = builtin_shape("sphere")
    r = realize(shape, _plain_model(TETRA, (0, 0, 0)), motion_check=False)
    att = r.checks["split_attempts"]
    assert [a["ok"] for a in att] == [False, False, False, False, True]
    assert [c[1] for c in calls] == ["splitter", "general_fuse", "common", "common", "common"]
    assert [c[2] > 0 for c in calls] == [False, False, False, True, False]
    assert np.allclose(calls[0][0], calls[3][0]) and np.linalg.norm(calls[4][0] - calls[0][0]) > 0
    assert np.allclose(r.model.sphere.center, calls[4][0])
    assert_tiles(r.nominal_parts, shape)


def test_vase_spline_surface_splits_into_sound_parts():
    """Vase (tetrahedral, the search's first candidate): OCCT's general fuse and plain Commons lose two
    parts on the spline-revolved face; the fuzzy Common must give four sound parts that tile it."""
    import json
    from pathlib import Path

    from core.realize.booleans import volume

    shape = builtin_shape("vase")
    model = InterfaceModel.from_dict(
        json.loads((Path(__file__).parent / "data" / "vase_tetra4_model.json").read_text())
    )
    r = realize(shape, model, motion_check=False)
    att = r.checks["split_attempts"]
    assert att[-1]["ok"] and att[-1]["fuzzy"] > 0
    assert len(r.nominal_parts) == 4
    assert abs(sum(volume(p) for p in r.nominal_parts) - volume(shape)) <= 1e-6 * volume(shape)
    assert r.checks["tiling"]["ok"] and r.checks["tiling"]["max_pair_overlap"] <= 1e-6 * volume(shape)


def test_bad_inputs():
    shape = builtin_shape("sphere")
    model = _plain_model(TETRA, (0, 0, 0))
    with pytest.raises(InputError, match="clearance"):
        realize(shape, model, clearance=-1)
    with pytest.raises(InputError, match="fillet"):
        realize(shape, model, fillet=float("nan"))
    with pytest.raises(InputError, match="outside the shape"):
        realize(shape, _plain_model(TETRA, (80, 0, 0)))
    with pytest.raises(InputError, match="one solid"):
        realize(bd.Compound([shape, shape.moved(bd.Location((200, 0, 0)))]), model)
    wrong = _plain_model(OCTA, (0, 0, 0))
    wrong.pairs.append(PairInterface(0, 1, [1, 0, 0], []))  # +x and -x cones are not neighbours
    with pytest.raises(RealizationError, match="not neighbours"):
        realize(shape, wrong)
    assert not issubclass(RealizationError, InputError) and issubclass(RealizationError, RuntimeError)


def _self_intersecting_solid(offset=(5, 5, 5)) -> bd.Solid:
    """One 'solid' whose shell is the faces of two overlapping boxes: faces cross in their interiors."""
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Shell, TopoDS_Solid

    a = bd.Solid.make_box(10, 10, 10)
    b = bd.Solid.make_box(10, 10, 10).moved(bd.Location(offset))
    builder, shell, solid = BRep_Builder(), TopoDS_Shell(), TopoDS_Solid()
    builder.MakeShell(shell)
    for f in a.faces() + b.faces():
        builder.Add(shell, f.wrapped)
    builder.MakeSolid(solid)
    builder.Add(solid, shell)
    return bd.Solid(solid)


def test_self_crossing_screen_passes_sound_parts_and_flags_crossing_faces():
    """The tessellation screen that decides where OCCT's exact self-interference test must run."""
    from core.geometry.tessellation import PartMesh, merged_tessellation, to_manifold
    from core.realize.tiling import mesh_self_crossings

    sound = bd.Solid.make_torus(20, 8) & bd.Solid.make_box(40, 60, 40).moved(bd.Location((0, -30, -20)))
    assert mesh_self_crossings(to_manifold(sound, 0.05))["crossing_pairs"] == 0
    assert (
        mesh_self_crossings(to_manifold(sound, 0.05), plane_key_faces(sound, [(np.array([1.0, 0, 0]), 0.0)], 1e-6))[
            "crossing_pairs"
        ]
        == 0
    )
    # (offset off the diagonals: the triangles of each box face must cross, not just touch at edges)
    bad = _self_intersecting_solid((5, 3.7, 2.9))
    mesh = PartMesh(*merged_tessellation(bad, 0.01))  # not watertight: no manifold
    every = mesh_self_crossings(mesh)["crossing_pairs"]
    assert every > 0 and mesh_self_crossings(mesh, [True] * 12)["crossing_pairs"] == every  # each pair once
    # both boxes' faces on the input surface: the crossings are the input's own, not looked for
    assert mesh_self_crossings(mesh, [False] * 12)["crossing_pairs"] == 0
    # the second box's faces on cut planes: new crossings, the exact test must run
    assert mesh_self_crossings(mesh, [False] * 6 + [True] * 6)["crossing_pairs"] > 0


def test_self_interference_ignores_touching_faces_and_finds_real_crossings():
    """Pumpkin (octahedral, a candidate the search once ranked first): OCCT flags a cut plane and a
    sphere lobe that only touch along their shared edge; the classified check must accept the parts,
    and a solid whose faces really cross must still be refused."""
    import json
    from pathlib import Path

    from core.realize.tiling import self_interference, self_intersection_free

    shape = builtin_shape("pumpkin")
    model = InterfaceModel.from_dict(
        json.loads((Path(__file__).parent / "data" / "pumpkin_octa6_model.json").read_text())
    )
    r = realize(shape, model, motion_check=False, self_check=True, allow_thin=True, thin_repairs=0)
    assert_tiles(r.nominal_parts, shape)
    raw = [self_intersection_free(p) for p in r.parts]
    assert not all(raw)  # the false positive this guards against is still there in OCCT
    si = r.checks["self_intersection"]
    assert si["bad_parts"] == [] and si["parts_checked_exactly"] == [1, 2, 3, 4, 5, 6]
    assert sum(v["touching"] for v in si["per_part"].values()) >= sum(not x for x in raw)
    assert all(v["real"] == 0 for v in si["per_part"].values())

    bad = _self_intersecting_solid()
    rep = self_interference(bad, None, 1e-5 * bad.bounding_box().diagonal)
    assert not rep["ok"] and rep["real"] > 0
    # the same crossing counts as inherited when the input surface already had it (allowed mesh input)
    # (this hand-made shell is also BRepCheck-invalid: that status stays a real defect)
    rep = self_interference(bad, bad, 1e-5 * bad.bounding_box().diagonal)
    assert rep["inherited"] >= 12 and "SelfIntersect" not in rep["statuses"]


def test_clearance_on_a_torus_with_six_spread_directions():
    """Shifted by the clearance, 4+ cone planes no longer meet at C and left 3e-6 mm edges there that
    OCCT turned into invalid regions (two parts came out empty); the apex cap removes them."""
    import json
    from pathlib import Path

    from OCP.BRepCheck import BRepCheck_Analyzer

    from core.realize.primitives import cone_solid

    shape = builtin_shape("torus")
    model = InterfaceModel.from_dict(
        json.loads((Path(__file__).parent / "data" / "torus_spread6_model.json").read_text())
    )
    part = cone_partition(model.directions, model.sphere.center)
    bb = shape.bounding_box()
    lo, hi = np.array(tuple(bb.min)) - 20, np.array(tuple(bb.max)) + 20
    for i in range(model.n_parts):
        cone = cone_solid(part, i, lo, hi, 0.1)
        assert BRepCheck_Analyzer(cone.wrapped).IsValid()
        assert min(e.length for e in cone.edges()) > 1e-3
    # the subject is the clearance split: this candidate's cone faces graze the tube (thin wedges)
    r = realize(shape, model, clearance=0.2, motion_check=False, allow_thin=True, thin_repairs=0)
    cl = r.checks["clearance"]
    assert (
        cl["tiling"]["ok"]
        and cl["min_gap"] == pytest.approx(0.2, abs=1e-9)
        and cl["max_gap"] == pytest.approx(0.2, abs=1e-9)
    )
    assert len(r.parts) == 6 and all(len(p.solids()) == 1 for p in r.parts)


def test_raw_edge_and_face_indices_agree_with_build123d():
    """two_face_edges indexes edges() and faces() as build123d does, degenerated pole edges left out."""
    from core.geometry.topology import raw_faces, two_face_edges

    part = bd.Solid.make_sphere(20) & bd.Solid.make_box(40, 40, 40).moved(bd.Location((0, -20, -20)))
    edges, faces = part.edges(), part.faces()
    assert [f.IsSame(g.wrapped) for f, g in zip(raw_faces(part), faces)] == [True] * len(faces)
    found = list(two_face_edges(part))
    assert found and all(edges[k].wrapped.IsSame(e) for k, e, _, _ in found)
    for k, e, a, b in found:  # both faces really hold the edge
        for i in (a, b):
            assert any(x.wrapped.IsSame(e) for x in faces[i].edges())


def test_a_thin_repair_that_drops_the_lock_is_refused_before_the_rebuild():
    """unlocks(): Algorithm 1 on the repaired model's teeth.  Plain cones (every tooth dropped) leave
    the sphere's 4 parts free to deviate; the full hand-made model does not; a log without drops is
    not tested at all."""
    import copy

    from core.kinematic_design.kinematic import verify_result_model
    from core.realize.thin_repair import unlocks

    shape = builtin_shape("sphere")
    model = example_model(shape, TETRA, teeth_per_pair=2)
    assert verify_result_model(shape, model)["unique_coordinate_motion"]
    bare = copy.deepcopy(model)
    for p in bare.pairs:
        p.teeth.clear()
    dropped = [{"pair": [1, 2], "tooth": 0, "action": "dropped (pulling it back would leave it thinner than tau)"}]
    assert "not unique" in unlocks(shape, bare, dropped)
    assert unlocks(shape, model, dropped) is None
    assert unlocks(shape, bare, [{"pair": [1, 2], "tooth": 0, "action": "pulled back by 1 mm"}]) is None
