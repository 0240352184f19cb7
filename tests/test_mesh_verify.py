"""Mesh parts verified like STEP parts (issue 11 item 3): STL and 3MF store single precision, which tilts the
normals of the planar contact faces; core.io.mesh_planes puts them back on common planes, so the verdict and
the motion are the STEP's.

The assembly is built here with manifold3d, by hand: a ball (1,280 triangles) cut into three wedges around
an axis, one per direction d_k (120 degrees apart), and one rectangular bar per pair (i, j) along d_i - d_j,
crossing their common plane and given to part i.  The bars' sides slide along d_i - d_j, so each pair can
only move along d_i - d_j: by construction (independently of the design code) the only motion is every part
along its own d_k.  Without one bar, pairs (1, 2) keep two degrees of freedom: not unique.  The whole is
turned to a generic attitude and moved 600 mm from the origin, where float32 rounds vertices by 3e-5 mm.
"""

from __future__ import annotations

import json

import build123d as bd
import manifold3d as mf
import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from core.io.mesh_export import write_mesh_3mf, write_mesh_stl
from core.io.mesh_parts import manifold_of, triangles_of
from core.io.mesh_planes import SNAP_LIMIT, snap_planar_faces
from core.io.mesh_solids import solid_from_part_mesh
from tests.cli_run import run_cli

ANGLES = np.radians([90.0, 210.0, 330.0])
TURN = Rotation.from_euler("xyz", [23, 41, 17], degrees=True).as_matrix()
FAR = np.array([600.0, 400.0, 300.0])


def _half_space(n: np.ndarray, big: float = 500.0) -> mf.Manifold:
    """{x : n.x >= 0} within a 1 km box."""
    n = n / np.linalg.norm(n)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, n)
    rot = Rotation.from_rotvec(axis / np.linalg.norm(axis) * np.arccos(n @ z)).as_matrix()
    box = mf.Manifold.cube((2 * big, 2 * big, 2 * big)).translate((-big, -big, 0.0))
    return box.transform(np.hstack([rot, np.zeros((3, 1))]))


def _wedges(bars: tuple[bool, bool, bool]) -> tuple[list[tuple[np.ndarray, np.ndarray]], np.ndarray]:
    """The three parts (double precision, mm) and their directions (see the module doc)."""
    d = np.column_stack([np.cos(ANGLES), np.sin(ANGLES), np.zeros(3)])
    s = trimesh.creation.icosphere(3, radius=30.0)
    ball = manifold_of(np.asarray(s.vertices), np.asarray(s.faces))
    parts = []
    for i in range(3):
        g = ball
        for j in range(3):
            if j != i:
                g = g ^ _half_space(d[i] - d[j])
        parts.append(g)
    for k, (i, j) in enumerate(((0, 1), (1, 2), (2, 0))):
        if bars[k]:
            u = (d[i] - d[j]) / np.linalg.norm(d[i] - d[j])
            frame = np.column_stack([u, np.cross(u, [0.0, 0.0, 1.0]), [0.0, 0.0, 1.0]])
            at = 14.0 * (d[i] + d[j]) / np.linalg.norm(d[i] + d[j])
            bar = mf.Manifold.cube((12.0, 5.0, 6.0), center=True).transform(np.hstack([frame, at[:, None]])) ^ ball
            parts[i], parts[j] = parts[i] + bar, parts[j] - bar
    out = []
    for g in parts:
        v, f = triangles_of(g)
        out.append((v @ TURN.T + FAR, f))
    return out, d @ TURN.T


def _files(tmp_path, bars):
    """STEP (the double-precision triangles as B-rep faces), STL and 3MF of one assembly, and a directions file."""
    parts, dirs = _wedges(bars)
    labels = [f"part_{k + 1}" for k in range(3)]
    bd.export_step(
        bd.Compound([solid_from_part_mesh(v, f, lab) for (v, f), lab in zip(parts, labels)]),
        str(tmp_path / "assembly.step"),
    )
    stls = write_mesh_stl(parts, labels, tmp_path)
    write_mesh_3mf(parts, labels, [(1.0, 0.0, 0.0)] * 3, tmp_path)
    (tmp_path / "dirs.json").write_text(json.dumps({"directions": dirs.tolist()}))
    return {
        "STEP": [str(tmp_path / "assembly.step")],
        "STL": [str(p) for p in stls],
        "3MF": [str(tmp_path / "assembly.3mf")],
    }, str(tmp_path / "dirs.json")


def _verify(capsys, files, dirs):
    rc, out, err = run_cli(capsys, "verify", *files, "--directions", dirs, "--json")
    assert "Traceback" not in err
    return rc, json.loads(out)


def _unit_motion(rep) -> np.ndarray:
    m = np.asarray(rep["motion"], dtype=float)
    return m / np.linalg.norm(m)


def test_curved_parts_verdict_and_motion_agree_step_stl_3mf(tmp_path, capsys):
    files, dirs = _files(tmp_path, (True, True, True))
    got = {kind: _verify(capsys, paths, dirs) for kind, paths in files.items()}
    for kind, (rc, rep) in got.items():
        assert rc == 0 and rep["unique_coordinate_motion"] and rep["matches_directions"], (kind, rep["reason"])
        assert rep["contacts"]["blocking"] == 0
    step = _unit_motion(got["STEP"][1])
    for kind in ("STL", "3MF"):
        assert np.abs(_unit_motion(got[kind][1]) - step).max() < 1e-5, kind


def test_blocked_parts_are_not_unique_from_stl_and_step(tmp_path, capsys):
    files, dirs = _files(tmp_path, (False, True, True))
    for kind in ("STEP", "STL"):
        rc, rep = _verify(capsys, files[kind], dirs)
        assert rc == 1 and not rep["unique"] and rep["dof"] == 2, (kind, rep["reason"])
        assert rep["reason"].startswith("not unique"), (kind, rep["reason"])


def test_snapped_faces_are_planar_and_without_snap_float32_deadlocks():
    """The snap moves vertices by at most SNAP_LIMIT tolerances and puts mating faces on one plane (30x
    flatter than float32 left them); the
    same float32 triangles unsnapped read as a deadlock (the tilted normals), which is what it fixes."""
    from core.verifier import verify

    parts, dirs = _wedges((True, True, True))
    single = [(v.astype(np.float32).astype(float), f) for v, f in parts]
    snapped, rep = snap_planar_faces(single)
    assert rep.mated_planes >= 6 and rep.vertices_kept == 0  # three cone planes + the bars' sides, mated
    moved = 0
    for (v0, _), (v1, _) in zip(single, snapped):
        assert np.linalg.norm(v1 - v0, axis=1).max() <= SNAP_LIMIT * rep.tolerance
        moved += int((np.linalg.norm(v1 - v0, axis=1) > 0).sum())
    assert (
        rep.vertices_moved >= moved > 0 and rep.max_move <= SNAP_LIMIT * rep.tolerance
    )  # (moves below float ulp count too)
    # each cone plane (through FAR, normal TURN (d_i - d_j)): its vertices in both parts now fit one plane
    for i, j in ((0, 1), (1, 2), (2, 0)):
        n = TURN @ np.array([np.cos(ANGLES[i]) - np.cos(ANGLES[j]), np.sin(ANGLES[i]) - np.sin(ANGLES[j]), 0.0])
        n /= np.linalg.norm(n)
        residual = {}
        for name, ps in (("snapped", snapped), ("float32", single)):
            pts = np.vstack([ps[k][0][np.abs((ps[k][0] - FAR) @ n) < 2 * rep.tolerance] for k in (i, j)])
            assert len(pts) >= 10
            c = pts - pts.mean(axis=0)
            residual[name] = np.abs(c @ np.linalg.svd(c, full_matrices=False)[2][2]).max()
        # (the ball's poles lie on all three cone planes, which fitted apart no longer share a line: 1e-7 there)
        assert residual["snapped"] < 1e-6 < residual["float32"] and residual["snapped"] < residual["float32"] / 30
    raw = verify([solid_from_part_mesh(v, f, "raw") for v, f in single], directions=dirs)
    assert raw.deadlock or not raw.unique_coordinate_motion
    fixed = verify([solid_from_part_mesh(v, f, "snapped") for v, f in snapped], directions=dirs)
    assert fixed.unique_coordinate_motion and fixed.matches_directions


@pytest.mark.parametrize("bad", ["open", "two shells"])
def test_broken_part_meshes_are_refused_in_one_line(tmp_path, capsys, bad):
    parts, dirs = _wedges((True, True, True))
    v, f = parts[0]
    if bad == "open":
        f = f[1:]
    else:
        v, f = np.vstack([v, v + 100.0]), np.vstack([f, f + len(v)])
    paths = write_mesh_stl([(v, f), *parts[1:]], ["p1", "p2", "p3"], tmp_path)
    rc, out, err = run_cli(capsys, "verify", *map(str, paths))
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert ("open boundary" if bad == "open" else "several shells") in err
