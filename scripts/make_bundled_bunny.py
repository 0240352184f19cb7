"""Make Resources/examples/bunny.obj, the mesh `coordasm demo` designs from.

The Stanford bunny (../shared/data/meshes/stanford-bunny.obj, metres, 69,451 triangles, 5 holes in its
base) is repaired by core.io.mesh (holes filled), scaled to millimetres, decimated to 3,000 triangles,
and written as a small OBJ (coordinates rounded to 1 micrometre).  The written file is read back and must
be closed, free of self-intersections, and keep the volume within 1e-5.

    .venv/bin/python scripts/make_bundled_bunny.py [SOURCE] [--faces 3000]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core.geometry.self_intersection import count_self_intersections  # noqa: E402
from core.io.mesh import boundary_edge_count, prepare_mesh, read_mesh, signed_volume  # noqa: E402

DEFAULT_SOURCE = ROOT.parent / "shared" / "data" / "meshes" / "stanford-bunny.obj"
TARGET = ROOT / "Resources" / "examples" / "bunny.obj"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source", nargs="?", default=str(DEFAULT_SOURCE))
    ap.add_argument("--faces", type=int, default=3000)
    ap.add_argument("--out", default=str(TARGET))
    args = ap.parse_args()
    v, f, report = prepare_mesh(args.source, units="m", mesh_faces=args.faces)
    lines = [
        "# Stanford bunny (Stanford 3D Scanning Repository), holes filled and decimated by CoordAsm",
        f"# scripts/make_bundled_bunny.py: {report.faces_in} -> {len(f)} triangles, millimetres",
        *(f"v {x:.4f} {y:.4f} {z:.4f}" for x, y, z in v.tolist()),
        *(f"f {a} {b} {c}" for a, b, c in (f + 1).tolist()),
    ]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    v2, f2 = read_mesh(str(out))
    vol, vol2 = signed_volume(v, f), signed_volume(v2, f2)
    n_cross, _ = count_self_intersections(v2, f2)
    if boundary_edge_count(f2) or n_cross or abs(vol2 - vol) > 1e-5 * vol:
        print(
            f"written mesh is not clean: {boundary_edge_count(f2)} boundary edges, {n_cross} crossings, "
            f"volume {vol2} vs {vol}",
            file=sys.stderr,
        )
        return 1
    print(
        f"wrote {out}: {len(f2)} triangles, {len(v2)} vertices, volume {vol2:.1f} mm^3, "
        f"{out.stat().st_size / 1024:.0f} KB; {'; '.join(report.actions)}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
