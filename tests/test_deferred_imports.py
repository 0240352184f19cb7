"""core.deferred_imports: build123d loads without the packages a design never uses, its namespace is a plain
build123d's, and every deferred path still works (STL detector, DXF and SVG export and import, the pretty
printer, the glTF material check, requests), each checked against hand-made answers.

Each check runs in a fresh interpreter (the test session has build123d loaded already).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# what `import build123d` loaded before the hook (and scikit-learn's scipy.stats), none used by a design
DEFERRED = ["sklearn", "scipy.stats", "ezdxf", "svgpathtools", "requests", "threejs_materials", "IPython"]
DEFERRED += ["build123d.exporters"]

LOADED = f"""
import sys
print(sorted(m for m in {DEFERRED!r} if m in sys.modules))
print(sorted(n for n, m in sys.modules.items() if type(m).__name__ == "_Placeholder"))
"""


def _run(script: str, stdin: str = "") -> list[str]:
    out = subprocess.run(
        [sys.executable, "-c", script],
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT)},
        input=stdin,
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.splitlines()


def test_build123d_loads_without_the_deferred_packages():
    assert _run("import core, build123d" + LOADED) == ["[]", "[]"]


# every name of build123d's namespace, described by kind and qualified name (a repr for plain values)
NAMESPACE = """
import json, re, sys, types
if sys.argv[1:] == ["core"]:
    import core
import build123d
def describe(obj):
    if isinstance(obj, types.ModuleType):
        return "module " + obj.__name__
    if isinstance(obj, (type, types.FunctionType, types.BuiltinFunctionType)):
        return f"{type(obj).__name__} {getattr(obj, '__module__', '?')}.{getattr(obj, '__qualname__', '?')}"
    return type(obj).__qualname__ + " " + re.sub(r"0x[0-9a-f]+", "0x", repr(obj))
for name in json.loads(sys.stdin.read() or "[]"):
    getattr(build123d, name)
print(json.dumps({n: describe(v) for n, v in vars(build123d).items() if n != "__getattr__"}))
"""


def test_namespace_is_a_plain_build123d():
    plain = json.loads(_run(NAMESPACE)[0])
    out = subprocess.run(
        [sys.executable, "-c", NAMESPACE, "core"],
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT)},
        input=json.dumps(sorted(plain)),
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    deferred = json.loads(out.stdout)
    assert len(plain) > 400  # the whole public API, not an empty module
    assert deferred == plain


PATHS = """
import sys, tempfile
from pathlib import Path
import core, build123d as bd
tmp = Path(tempfile.mkdtemp())
from build123d import brep_from_stl
points = [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, 0.1, 0.0), (10.0, 0.0, 0.0), (10.1, 0.0, 0.0), (10.0, 0.1, 0.0)]
print(sorted(tuple(int(x) for x in m) for m in brep_from_stl._cluster_points(points, eps=0.5, min_samples=2)))
rect, circle = bd.Rectangle(40, 20), bd.Circle(5)
dxf = bd.ExportDXF()
dxf.add_shape([*rect.edges(), *circle.edges()])
dxf.write(tmp / "s.dxf")
print(sorted((e.geom_type.name, round(e.length, 6)) for s in bd.import_dxf(tmp / "s.dxf") for e in s.edges()))
svg = bd.ExportSVG()
svg.add_shape(rect.edges())
svg.write(tmp / "s.svg")
print(bd.import_svg_as_buildline_code(tmp / "s.svg")[0].count("    Line("), len(bd.import_svg(tmp / "s.svg").edges()))
print(str(bd.ShapeList([bd.Vertex(1, 2, 3)])))
from build123d import exporters3d
dxf_module = sys.modules["build123d.import_dxf"]  # build123d.import_dxf is the function of that name
import threejs_materials, requests, ezdxf.entities.boundary_paths as paths
print(isinstance(object.__new__(threejs_materials.PbrProperties), exporters3d.PbrProperties),
      isinstance(object(), exporters3d.PbrProperties), exporters3d.requests.post is requests.post,
      isinstance(paths.LineEdge(), dxf_module.LineEdge), isinstance(paths.ArcEdge(), dxf_module.LineEdge))
import sklearn.cluster
print(type(sklearn.cluster.DBSCAN).__name__, sklearn.cluster.DBSCAN.__module__.startswith("sklearn."))
"""


def test_deferred_paths_work():
    lines = _run(PATHS)
    assert lines[0] == "[(0, 0, 0, 1, 1, 1), (1, 1, 1, 0, 0, 0)]"  # DBSCAN: two clusters of three points each
    # the DXF read back: the 40 x 20 rectangle's four lines and the circle of radius 5 (2 pi 5 = 31.415927)
    assert lines[1] == str([("CIRCLE", 31.415927), ("LINE", 20.0), ("LINE", 20.0), ("LINE", 40.0), ("LINE", 40.0)])
    assert lines[2] == "4 4"  # the SVG's rectangle: four lines by svgpathtools, four edges by ocpsvg
    assert lines[3] == "[Vertex(1.0, 2.0, 3.0)]"  # ShapeList.__str__ through IPython's pretty printer
    assert lines[4] == "True False True True False"  # stand-ins answer isinstance as the real classes do
    assert lines[5] == "type True"  # after the import, sklearn.cluster is the real package (DBSCAN a class)


def test_cnc3_design_process_loads_none_of_them():
    """A whole `coordasm design joint_l --process cnc3` in one process: nothing deferred gets loaded."""
    argv = ["design", "joint_l", "--process", "cnc3", "--tool-radius", "3", "--clearance", "0.2", "--out"]
    script = f"import sys, tempfile\nfrom core.cli import main\nassert main({argv!r} + [tempfile.mkdtemp()]) == 0"
    assert _run(script + LOADED)[-2:] == ["[]", "[]"]


def test_hook_only_for_the_pinned_build123d(tmp_path):
    """Another build123d (no dist-info of the pinned version beside it) gets no hook; the pin is the one
    requirements.txt installs, so a version bump fails here until the tables are checked against it."""
    from importlib.machinery import ModuleSpec

    from core.deferred_imports import PINNED, _is_pinned

    package = tmp_path / "build123d"
    package.mkdir()
    spec = ModuleSpec("build123d", None, origin=str(package / "__init__.py"))
    assert not _is_pinned(spec)
    (tmp_path / "build123d-0.11.0.dist-info").mkdir()
    assert not _is_pinned(spec)
    (tmp_path / f"build123d-{PINNED}.dist-info").mkdir()
    assert _is_pinned(spec)
    assert f"build123d=={PINNED}" in (ROOT / "requirements.txt").read_text().splitlines()
