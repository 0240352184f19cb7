"""The verifier's verdict on every hand-built assembly of tests/assemblies.py, and its invariance.

Positive cases (a unique coordinate motion), negative cases (each for its own reason), and the
same verdict after scaling by 1e-3 and 1e3, moving 1e4 model sizes away, rotating (with the
directions), and a STEP write/read (which tilts walls by round-off).
"""

from __future__ import annotations

import functools

import build123d as bd
import numpy as np
import pytest

from core.errors import InputError
from core.verifier import verify
from tests.assemblies import ALL, Built, random_rotation, transformed

NAMES = list(ALL)


@functools.lru_cache(maxsize=None)
def built(name: str) -> Built:
    return ALL[name]()


def check(report, expected: dict) -> None:
    d = report.to_dict()
    for key, value in expected.items():
        if key == "unsupported":
            assert bool(d["unsupported_contacts"]) == value, d["reason"]
        else:
            assert d[key] == value, f"{key}: got {d[key]!r}, expected {value!r} ({d['reason']})"


def _size(b: Built) -> float:
    lo = np.min([np.array(tuple(s.bounding_box().min)) for s in b.solids], axis=0)
    hi = np.max([np.array(tuple(s.bounding_box().max)) for s in b.solids], axis=0)
    return float(np.linalg.norm(hi - lo))


@pytest.mark.parametrize("name", NAMES)
def test_verdict(name):
    b = built(name)
    report = verify(b.solids, b.directions)
    check(report, b.expected)
    if b.expected["unique_coordinate_motion"]:
        d = report.to_dict()
        assert d["contacts"]["blocking"] == 0 and d["contacts"]["separating"] > 0
        assert report.certificate.get("found") is True


def test_without_directions_the_motion_is_still_found():
    for name in ("three_part", "four_part", "example_3_4"):
        b = built(name)
        report = verify(b.solids)
        assert report.unique_coordinate_motion and report.matches_directions is None
        motion = np.asarray(report.to_dict()["motion"])
        # relative translations are parallel to t_i - t_K, rotations zero
        rel = b.directions[:-1] - b.directions[-1]
        for k in range(len(rel)):
            t = motion[k, :3]
            assert abs(t @ rel[k]) / (np.linalg.norm(t) * np.linalg.norm(rel[k])) == pytest.approx(1.0, abs=1e-6)
        assert np.abs(motion[:, 3:]).max() <= 1e-6 * np.abs(motion[:, :3]).max()


TRANSFORMS = {
    "scale_1e-3": dict(scale=1e-3),
    "scale_1e3": dict(scale=1e3),
    "far": dict(translation=(1e4, -2e4, 0.5e4)),  # in model sizes, scaled below
    "rotated": dict(rotation=random_rotation(3)),
}


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("how", list(TRANSFORMS))
def test_invariance(name, how):
    b = built(name)
    kw = dict(TRANSFORMS[how])
    if "translation" in kw:
        kw["translation"] = tuple(np.asarray(kw["translation"]) * _size(b))
    moved = transformed(b, **kw)
    check(verify(moved.solids, moved.directions), b.expected)


# OCCT's STEP writer corrupts spherical faces that are both rotated and far from the origin (the
# part comes back with a negative volume, which load_parts refuses): those move only one way.
CURVED = {"three_part_sphere"}


@pytest.mark.parametrize("name", NAMES)
def test_after_step_round_trip(name, tmp_path):
    # rotated and far away first, so that every wall comes back tilted by round-off
    far = 0.0 if name in CURVED else 1e4 * _size(built(name))
    b = transformed(built(name), rotation=random_rotation(7), translation=(far, 0.0, 0.0))
    path = tmp_path / f"{name}.step"
    bd.export_step(bd.Compound(children=b.solids, label=name), str(path))
    report = verify([path], b.directions)
    check(report, b.expected)
    assert report.extra["labels"] == [s.label for s in b.solids]


def test_corrupt_step_part_is_refused(tmp_path):
    b = transformed(built("three_part_sphere"), rotation=random_rotation(7), translation=(1e6, 3e6, 0.0))
    path = tmp_path / "corrupt.step"
    bd.export_step(bd.Compound(children=b.solids, label="corrupt"), str(path))
    with pytest.raises(InputError, match="not a valid closed solid"):
        verify([path])


def test_overlapping_parts_are_refused():
    b = built("square_peg")
    peg = b.solids[0].moved(bd.Location((3, 0, 0)))
    with pytest.raises(InputError, match="overlap"):
        verify([peg, b.solids[1]])


@pytest.mark.parametrize(
    "name, pair, axis",
    [
        ("three_part_open_slot", (0, 1), lambda d: np.array([0.5, np.sqrt(3) / 2, 0.0])),  # radial tooth
        ("four_part_open_slot", (1, 2), lambda d: np.cross(d[1] - d[2], d[0])),  # see assemblies
    ],
)
def test_open_slot_escapes_along_the_tooth(name, pair, axis):
    """The freed motion of an open slot is the key pair sliding along the tooth (plus separation)."""
    b = built(name)
    report = verify(b.solids, b.directions)
    esc = np.asarray(report.to_dict()["escaping_motion"])
    i, j = pair
    rel = esc[i, :3] - esc[j, :3]
    a = axis(b.directions)
    a = a / np.linalg.norm(a)
    n = b.directions[i] - b.directions[j]
    n = n / np.linalg.norm(n)
    assert np.abs(esc[:, 3:]).max() <= 1e-6 * np.abs(esc).max()  # no rotation
    assert abs(rel @ a) >= 0.5 * np.linalg.norm(rel)  # mostly along the tooth
    off = rel - (rel @ a) * a - (rel @ n) * n
    assert np.linalg.norm(off) <= 1e-6 * np.linalg.norm(rel)  # nothing else
