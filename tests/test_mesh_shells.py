"""Full-resolution mesh parts are one closed solid each (issue 11 item 2): the cut of the user's mesh joins a
part's teeth to it, and a part that stays in pieces refuses the design instead of writing a file `verify`
refuses.  Checked with trimesh volumes and generalized winding numbers, not with the cut's own manifold3d."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import build123d as bd
import manifold3d as mf
import numpy as np
import pytest
import trimesh

from core.io.mesh_export import write_mesh_3mf
from core.io.mesh_parts import SeveralShells, cut_full_mesh, mesh_outputs, triangles_of
from core.io.mesh_solids import mesh_part_triangles
from core.model.interface import InterfaceModel
from tests.test_mesh_full import _organic_mesh, _winding_numbers

DATA = Path(__file__).resolve().parent / "data"


def _box(lo, hi) -> bd.Solid:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return bd.Solid.make_box(*(hi - lo)).moved(bd.Location(tuple(lo)))


def test_teeth_that_touch_their_cone_by_round_off_stay_on_their_part(tmp_path):
    """The blob's seed-1 model (design.json "interface" of `design blob.stl --parts 3 --mesh-faces 2000
    --seed 1`, tests/data/blob_seed1_model.json): two teeth of part 1 meet its cone only to 1e-15 mm, and
    the cut gave part 1 two shells (main's shells [2, 1, 1] here, [2, 1, 2] in that design) although its B-rep
    part is one solid.  The teeth lie inside the blob at any resolution: 5,120 triangles reproduce it."""
    model = InterfaceModel.from_dict(json.loads((DATA / "blob_seed1_model.json").read_text()))
    src = trimesh.load(str(_organic_mesh(tmp_path / "blob.stl", subdiv=4)), force="mesh")
    v, f = np.asarray(src.vertices, dtype=float), np.asarray(src.faces, dtype=np.int64)
    # only the nominal parts' bounding box is used when no island needs an owner (asserted below)
    stand_ins = [_box(src.bounds[0], src.bounds[1])] * 3
    parts = cut_full_mesh(v, f, model, stand_ins)
    assert parts.islands_moved == []
    meshes = [trimesh.Trimesh(pv, pf) for pv, pf in zip(parts.vertices, parts.faces)]  # merges vertices
    for m in meshes:
        assert m.is_watertight and m.is_winding_consistent and m.volume > 0
        assert len(m.split(only_watertight=False)) == 1  # one shell per part
    assert abs(sum(m.volume for m in meshes) - src.volume) <= 1e-6 * src.volume
    # every point of the blob in exactly one part, no point outside it in any
    rng = np.random.default_rng(5)
    pts = rng.uniform(src.bounds[0], src.bounds[1], size=(200, 3))
    inside = np.array([_winding_numbers(pts, np.asarray(m.vertices), np.asarray(m.faces)) > 0.5 for m in meshes])
    assert inside.sum(axis=0).max() <= 1
    assert np.array_equal(inside.any(axis=0), _winding_numbers(pts, v, f) > 0.5)
    # and the teeth themselves are in: part 1 holds the centre of each of its teeth inside the blob
    centres = np.array([t.center - 0.5 * t.depth * p.normal for p in model.pairs for t in p.teeth if t.owner == 0])
    centres = centres[_winding_numbers(centres, v, f) > 0.5]
    assert len(centres) >= 2
    assert np.all(_winding_numbers(centres, np.asarray(meshes[0].vertices), np.asarray(meshes[0].faces)) > 0.5)
    # the 3MF writer (numpy buffers into lib3mf) stores exactly these triangles, read back by lib3mf
    labels = ["part_1", "part_2", "part_3"]
    write_mesh_3mf(list(zip(parts.vertices, parts.faces)), labels, [(1, 0, 0), (0, 1, 0), (0, 0, 1)], tmp_path)
    back = mesh_part_triangles(tmp_path / "assembly.3mf")
    assert [name for name, _, _ in back] == labels
    for (_, bv, bf), pv, pf in zip(back, parts.vertices, parts.faces):
        # 3MF stores the coordinates as decimal text of about 7 digits
        assert np.array_equal(bf, pf) and np.abs(bv - pv).max() <= 1e-6 * np.abs(pv).max()


def _u_shape() -> tuple[np.ndarray, np.ndarray]:
    """A U (mm): a 30 x 10 x 10 base and two 10 mm prongs up to z = 30."""
    base = mf.Manifold.cube([30, 10, 10])
    prongs = [mf.Manifold.cube([10, 10, 21]).translate([x, 0, 9]) for x in (0, 20)]
    return triangles_of(mf.Manifold.batch_boolean([base, *prongs], mf.OpType.Add))


def test_part_left_in_two_pieces_refuses_before_writing():
    """Two parts split at z = 20: part 1 (moving +z) gets both prong tips, and its B-rep stand-in (one slab over
    both tips) claims both, so part 1 stays in two solids: the design is refused, not fallen back from."""
    v, f = _u_shape()
    model = InterfaceModel.from_dict(
        {
            "directions": [[0, 0, 1], [0, 0, -1]],
            "sphere": {"center": [5.0, 5.0, 20.0], "radius": 2.0},
            "pairs": [{"i": 0, "j": 1, "normal": [0, 0, -1], "teeth": []}],
        }
    )
    nominal = [_box([0, 0, 20], [30, 10, 30]), _box([0, 0, 0], [30, 10, 20])]
    real = SimpleNamespace(model=model, nominal_parts=nominal, checks={})
    with pytest.raises(SeveralShells, match=r"part 1 comes out as 2 separate solids .* no file was written"):
        mesh_outputs((v, f), real, {"mesh": {"decimated": False}}, 0.0, 0.0)
