"""Mesh input: repair what is safe (holes, seams, duplicates, winding), refuse the rest by name, convert."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from core.errors import InputError
from core.geometry.self_intersection import count_self_intersections
from core.io.mesh import boundary_edge_count, load_mesh, prepare_mesh, read_mesh, signed_volume

MESHES = Path(__file__).resolve().parent / "data" / "meshes"
BUNNY = MESHES / "stanford-bunny-6k.obj"  # the scan decimated to 6k faces, its 5 holes (223 edges) kept
ROOT = Path(__file__).resolve().parents[1]


def _write(tmp_path: Path, name: str, vertices, faces) -> str:
    path = tmp_path / name
    trimesh.Trimesh(np.asarray(vertices, float), np.asarray(faces), process=False).export(str(path))
    return str(path)


def _ico(subdiv: int = 2, radius: float = 10.0):
    m = trimesh.creation.icosphere(subdiv, radius=radius)
    return np.array(m.vertices), np.array(m.faces)


def test_bunny_holes_filled_closed_and_volume_sane():
    v, f, rep = prepare_mesh(str(BUNNY), units="m", mesh_faces=2000)
    assert len(rep.holes_filled) == 5
    assert sum(h["edges"] for h in rep.holes_filled) == 223
    assert boundary_edge_count(f) == 0
    assert rep.decimated and rep.faces_out <= 1.1 * rep.target_faces
    assert count_self_intersections(v, f)[0] == 0
    # the bunny is about 155 x 154 x 121 mm; its closed volume is about 0.75 litres
    ext = np.ptp(v, axis=0)
    assert np.allclose(ext, [155.9, 153.9, 120.8], atol=1.0)
    assert 7.3e5 < rep.volume_mesh < 7.7e5
    assert abs(rep.volume_change_decimation) < 0.01
    assert any("filled 5 hole" in a for a in rep.actions)


def test_bundled_bunny_is_clean_and_converts():
    solid, rep = load_mesh(str(ROOT / "Resources" / "examples" / "bunny.obj"))
    assert rep.holes_filled == [] and not rep.decimated and rep.faces_out == 3000
    assert solid.is_valid
    assert abs(solid.volume - rep.volume_mesh) <= 1e-6 * rep.volume_mesh
    assert 7.3e5 < solid.volume < 7.7e5


def test_spot_seams_merged_and_loads():
    solid, rep = load_mesh(str(MESHES / "spot.obj"), units="cm", mesh_faces=3000)
    assert rep.merged_vertices > 0  # texture seams repeat vertices; merged, the surface is closed
    assert len(solid.faces()) == rep.faces_out
    assert abs(solid.volume - rep.volume_mesh) <= 1e-6 * rep.volume_mesh


def test_cow_tail_self_intersects_refused_unless_allowed():
    with pytest.raises(InputError, match=r"self-intersecting surface: \d+ triangle pair"):
        prepare_mesh(str(MESHES / "cow.obj"), units="cm", mesh_faces=None)
    solid, rep = load_mesh(str(MESHES / "cow.obj"), units="cm", mesh_faces=3000, allow_self_intersection=True)
    assert rep.self_intersections > 0 and any("crossing triangle" in a for a in rep.actions)
    assert abs(solid.volume - rep.volume_mesh) <= 1e-6 * rep.volume_mesh


def test_masked_crossing_search_finds_exactly_the_pairs_it_is_asked_for():
    """The realization's screen asks only for pairs with a cut-face triangle: on the cow's real
    crossings, a mask must give exactly the full search's pairs that touch it, each once."""
    from core.geometry.self_intersection import self_intersecting_pairs

    v, f = read_mesh(str(MESHES / "cow.obj"))
    every = self_intersecting_pairs(v, f)
    assert len(every) > 0
    as_set = lambda p: {tuple(sorted(x)) for x in p.tolist()}  # noqa: E731
    assert as_set(self_intersecting_pairs(v, f, among=np.ones(len(f), bool))) == as_set(every)
    assert len(self_intersecting_pairs(v, f, among=np.ones(len(f), bool))) == len(every)
    mask = np.zeros(len(f), bool)
    mask[np.unique(every[::3].ravel())] = True
    want = {p for p in as_set(every) if mask[p[0]] or mask[p[1]]}
    assert as_set(self_intersecting_pairs(v, f, among=mask)) == want
    assert len(self_intersecting_pairs(v, f, among=np.zeros(len(f), bool))) == 0


def test_open_mesh_refused_naming_boundary_edges(tmp_path):
    v, f = _ico(3)
    centroids = v[f].mean(axis=1)
    f = f[centroids[:, 2] < 4.0]  # cut a large cap off the top
    n_open = boundary_edge_count(f)
    assert n_open > 10
    path = _write(tmp_path, "open.ply", v, f)
    with pytest.raises(InputError, match=rf"open boundary of {n_open} edges"):
        load_mesh(path)


def test_small_hole_filled_keeps_volume(tmp_path):
    v, f = _ico(3)
    closed_vol = signed_volume(v, f)
    path = _write(tmp_path, "one_hole.obj", v, f[1:])  # one triangle missing
    solid, rep = load_mesh(path)
    assert len(rep.holes_filled) == 1 and rep.holes_filled[0]["edges"] == 3
    assert abs(solid.volume - closed_vol) <= 1e-9 * closed_vol


def test_stl_duplicates_inverted_winding(tmp_path):
    v, f = _ico(2)
    bad = np.concatenate([f[:, ::-1], f[:1, ::-1]])  # inside out, one triangle twice
    path = _write(tmp_path, "inverted.stl", v, bad)  # STL: every triangle has its own three vertices
    solid, rep = load_mesh(path)
    assert rep.merged_vertices > 0 and rep.duplicate_faces_removed == 1 and rep.inverted
    assert solid.volume > 0 and abs(solid.volume - signed_volume(v, f)) < 1e-6 * solid.volume


def test_inconsistent_winding_is_made_consistent(tmp_path):
    v, f = _ico(2)
    g = f.copy()
    g[::7] = g[::7, ::-1]  # every 7th triangle flipped
    solid, rep = load_mesh(_write(tmp_path, "mixed.obj", v, g))
    assert rep.winding_flipped_faces > 0
    assert abs(solid.volume - signed_volume(v, f)) < 1e-6 * solid.volume


def test_empty_and_faceless_files_refused(tmp_path):
    empty = tmp_path / "empty.stl"
    empty.write_bytes(b"")
    with pytest.raises(InputError, match="empty"):
        load_mesh(str(empty))
    faceless = tmp_path / "points.obj"
    faceless.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n")
    with pytest.raises(InputError, match="no triangles"):
        load_mesh(str(faceless))
    with pytest.raises(InputError, match="does not exist"):
        load_mesh(str(tmp_path / "missing.stl"))


def test_self_intersecting_mesh_refused(tmp_path):
    v, f = _ico(2)
    top = int(np.argmax(v[:, 2]))
    v[top] = [1.3, -0.9, -25.0]  # pull the north pole through the south side (off the symmetry planes)
    with pytest.raises(InputError, match="self-intersecting surface"):
        load_mesh(_write(tmp_path, "poked.obj", v, f))


def test_several_shells_refused(tmp_path):
    v, f = _ico(1)
    v2 = np.concatenate([v, v + [40.0, 0, 0]])
    f2 = np.concatenate([f, f + len(v)])
    with pytest.raises(InputError, match=r"several shells \(2 separate"):
        load_mesh(_write(tmp_path, "two.obj", v2, f2))


def test_non_manifold_edge_refused(tmp_path):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, -1, 0], [0, 0, -1]], float) * 10
    tet1 = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
    tet2 = [[0, 1, 4], [0, 5, 1], [1, 5, 4], [0, 4, 5]]  # shares the edge 0-1 with tet1
    with pytest.raises(InputError, match="non-manifold surface: 1 edges"):
        load_mesh(_write(tmp_path, "bowtie.obj", v, tet1 + tet2))


def test_units_scale_volume(tmp_path):
    box = trimesh.creation.box((2.0, 3.0, 4.0))
    path = _write(tmp_path, "box.stl", box.vertices, box.faces)
    s_mm, _ = load_mesh(path)
    s_cm, rep = load_mesh(path, units="cm")
    s_in, _ = load_mesh(path, units="in")
    assert s_mm.volume == pytest.approx(24.0, rel=1e-9)
    assert s_cm.volume == pytest.approx(24.0e3, rel=1e-9) and rep.scale == 10.0
    assert s_in.volume == pytest.approx(24.0 * 25.4**3, rel=1e-9)
    with pytest.raises(InputError, match="unknown units"):
        load_mesh(path, units="furlong")


def test_read_mesh_round_trip_formats(tmp_path):
    v, f = _ico(1)
    for ext in ("stl", "obj", "ply"):
        vv, ff = read_mesh(_write(tmp_path, f"m.{ext}", v, f))
        assert len(ff) == len(f)
