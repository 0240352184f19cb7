"""core.deferred_imports: build123d loads without scikit-learn, and its STL detector's DBSCAN still works.

Run in a fresh interpreter (the test session has build123d loaded already).  The clusters are checked
against hand-made point sets (two blobs 10 mm apart), not against the code under test.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = """
import sys
import core, build123d
from build123d import brep_from_stl
assert "sklearn" not in sys.modules and "scipy.stats" not in sys.modules, "scikit-learn loaded with build123d"
assert "sklearn.cluster" not in sys.modules, "the placeholder outlived build123d's import"
points = [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, 0.1, 0.0), (10.0, 0.0, 0.0), (10.1, 0.0, 0.0), (10.0, 0.1, 0.0)]
masks = brep_from_stl._cluster_points(points, eps=0.5, min_samples=2)
print(sorted(tuple(int(x) for x in m) for m in masks))
import sklearn.cluster
print(type(sklearn.cluster.DBSCAN).__name__, sklearn.cluster.DBSCAN.__module__.startswith("sklearn."))
"""


def test_build123d_without_sklearn_and_dbscan_works():
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], cwd=ROOT, env={"PYTHONPATH": str(ROOT)}, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == "[(0, 0, 0, 1, 1, 1), (1, 1, 1, 0, 0, 0)]"  # two clusters of three points each
    assert lines[1] == "type True"  # after the import, sklearn.cluster is the real package (DBSCAN a class)
