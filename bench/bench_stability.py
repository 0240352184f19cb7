"""Stability time against contact count: core.physics on a 15-part chain, 100 to 10,000 point contacts.

    .venv/bin/python bench/bench_stability.py [--quick] [--design 15]

The assembly: 15 unit-mass square pegs in a row, part a sitting in a blind square hole of part a+1 (open
along +z, the last part held), so the unique motion lifts every part, each faster than the next.  The side
walls have a 0.05 mm gap (play), the hole floors none; every peg may lift on its own (not a coordinate
motion: the numeric tilt search runs).  Row "20 deg": up tilted 20 degrees, the pegs rest racked in
their holes (mu* = 0).  Row "100 deg": gravity pulls the pegs sideways and out, mu* is searched; with 15
parts the carriers would have to rack, and mu* is "racking" (the model's limit, docs/design.md 10).  The
contact count grows by subdividing each face (as meshes and fine B-reps do).  Medians of 3 runs (1 run
above 2,000 contacts), one BLAS thread.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from core.kinematics.contact_set import PointContacts  # noqa: E402
from core.physics.setting import Setting  # noqa: E402
from core.physics.stability import analyse_setting  # noqa: E402

K = 15
SIDE_GAP = 0.05


def chain_setting(per_face: int, up, k: int = K) -> Setting:
    """k pegs in a row (the last one held), per_face x per_face contact points per face."""
    pos, nrm, pi, pj, gap = [], [], [], [], []
    g = np.linspace(-1, 1, max(per_face, 2))
    for a in range(k - 1):
        off = np.array([3.0 * a, 0, 0])
        for ax in (0, 1):
            for side in (-1, 1):
                for u in g:
                    for z in np.linspace(0, 2, max(per_face, 2)):
                        p = np.zeros(3)
                        p[ax], p[1 - ax], p[2] = side, u, z
                        n = np.zeros(3)
                        n[ax] = -side
                        pos.append(p + off), nrm.append(n), pi.append(a), pj.append(a + 1), gap.append(SIDE_GAP)
        for u in g:
            for v in g:
                pos.append(np.array([u, v, 0]) + off), nrm.append([0, 0, 1.0]), pi.append(a), pj.append(a + 1)
                gap.append(0.0)
    pc = PointContacts(np.array(pos), np.array(nrm), pi, pj)
    # bodies: parts 0..k-2 free, the last part is the support (body k-1)
    centroid = np.array([[3.0 * a, 0, 1.0] for a in range(k)])
    up = np.asarray(up, float) / np.linalg.norm(up)
    return Setting(
        k,
        np.arange(k - 1),
        [k - 1],
        False,
        np.ones(k),
        centroid,
        up,
        pc,
        np.array(gap),
        pc.part_i.copy(),
        pc.part_j.copy(),
        float(np.linalg.norm([3.0 * k, 2, 2])),
    )


def directions(k: int = K) -> np.ndarray:
    return np.array([[0, 0, float(k - 1 - a)] for a in range(k)])


def main() -> None:
    from threadpoolctl import threadpool_limits

    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="three sizes only")
    ap.add_argument(
        "--design",
        type=int,
        default=0,
        metavar="K",
        help="also a row for a real design: core.design('sphere', parts=K) (15 for the issue's target)",
    )
    args = ap.parse_args()
    sizes = [2, 4] if args.quick else [2, 4, 6, 10, 12]
    tilts = {"20 deg (mu* = 0)": 20.0, "100 deg (mu* > 0)": 100.0}
    print(
        f"{'contacts':>9} {'tilt':>18} {'total s':>8} {'motion':>7} {'lp':>6} {'friction':>8} {'tilt':>6} "
        f"{'play':>6} {'mu*':>8} {'holds':>5}"
    )
    with threadpool_limits(limits=1):
        for n in sizes:
            for name, deg in tilts.items():
                a = np.radians(deg)
                up = (np.sin(a), 0.0, np.cos(a))
                runs = []
                for _ in range(3 if n <= 6 else 1):
                    s = chain_setting(n, up)
                    t0 = time.perf_counter()
                    r = analyse_setting(s, directions(), 0.4, [f"part {k + 1}" for k in range(K)], t0, t0)
                    runs.append((time.perf_counter() - t0, r))
                med = statistics.median(t for t, _ in runs)
                r = runs[0][1]
                t = {k: statistics.median(rr.timings[k] for _, rr in runs) for k in r.timings}
                mu = _mu(r)
                print(
                    f"{r.n_contacts:>9} {name:>18} {med:>8.3f} {t['motion']:>7.3f} {t['frictionless']:>6.3f} "
                    f"{t['friction']:>8.3f} {t['tilt']:>6.3f} {t['play']:>6.3f} {mu:>8} {str(r.holds):>5}",
                    flush=True,
                )
        if args.design:
            design_row(args.design)


def _mu(r) -> str:
    """mu* for the table: 'racking' when the settled state cannot carry the moments (docs/design.md 10)."""
    if r.min_friction is not None:
        return f"{r.min_friction:.4f}"
    return "racking" if r.checks["settled_state_unbalanced"] else "none"


def design_row(k: int) -> None:
    """Stability of a real K-part sphere design, as the design computes it (reusing its verify's contacts)."""
    import core
    from core.physics.design_section import DEFAULT_UP, design_stability

    result = core.design("sphere", parts=k)
    parts, d = list(result.parts), result.directions
    runs = []
    for _ in range(3):
        t0 = time.perf_counter()
        r, support = design_stability(parts, d, DEFAULT_UP, 0.4, 0.0, contacts=result.report.detection)
        runs.append((time.perf_counter() - t0, r))
    r = runs[0][1]
    t = {key: statistics.median(rr.timings[key] for _, rr in runs) for key in r.timings}
    mu = _mu(r)
    name = f"sphere K={k} ({support})"
    print(
        f"{r.n_contacts:>9} {name:>18} {statistics.median(x for x, _ in runs):>8.3f} {t['motion']:>7.3f} "
        f"{t['frictionless']:>6.3f} {t['friction']:>8.3f} {t['tilt']:>6.3f} {t['play']:>6.3f} {mu:>8} "
        f"{str(r.holds):>5}   (total includes setup {t['setup']:.3f} s: geometry, floor, setting)",
        flush=True,
    )


if __name__ == "__main__":
    main()
