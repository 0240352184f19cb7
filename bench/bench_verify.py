"""Verify time against part count and contact count, split into contact detection and LP work.

    .venv/bin/python bench/bench_verify.py [--quick]

Table 1 (kinematics only, a load test): Algorithm 1 on point contacts of a K-part chain in which
each part sits in a blind square hole of the next; the contact count grows by subdividing each
contact face (as meshes and fine B-reps do).
Table 2 (B-rep): `core.verify` on sphere designs made by the pipeline (K = 3 ... 15 parts with a
unique coordinate motion), split into load, contact detection and kinematics.  Medians of 3 runs,
one BLAS thread (as core.verify runs).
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
from core.kinematics.motion import analyze  # noqa: E402


def chain_contacts(k: int, per_face: int) -> PointContacts:
    """Part a sits in a blind square hole of part a+1 (open along +z): a unique motion per pair."""
    pos, nrm, pi, pj = [], [], [], []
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
                        pos.append(p + off), nrm.append(n), pi.append(a), pj.append(a + 1)
        for u in g:
            for v in g:
                pos.append(np.array([u, v, 0]) + off), nrm.append([0, 0, 1.0]), pi.append(a), pj.append(a + 1)
    return PointContacts(np.array(pos), np.array(nrm), pi, pj)


def median_time(fn, runs: int = 3) -> float:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def table_kinematics(ks, per_faces) -> None:
    print("Algorithm 1 on point contacts (kinematics only), median of 3")
    print(f"{'K':>3} {'contacts':>9} {'columns':>8} {'time s':>9}  verdict")
    for k in ks:
        for pf in per_faces:
            c = chain_contacts(k, pf)
            rep = analyze(c, k)
            t = median_time(lambda: analyze(c, k))
            print(f"{k:>3} {len(c):>9} {6 * (k - 1):>8} {t:>9.4f}  unique={rep.unique} dof={rep.dof}")


def table_brep(ks) -> None:
    """core.verify on designed spheres (the pipeline's own output: unique coordinate motions)."""
    from core.pipeline import design
    from core.verifier import verify

    print("\ncore.verify on B-rep: sphere r=50 designs from core.design (K evenly spread), median of 3")
    print(
        f"{'K':>3} {'faces':>6} {'contacts':>9} {'load s':>8} {'contacts s':>11} {'kinematics s':>13} "
        f"{'total s':>8}  verdict"
    )
    for k in ks:
        result = design("sphere", parts=k, seed=0)
        parts, dirs = result.parts, result.record["directions"]
        runs = [verify(parts, directions=dirs).to_dict() for _ in range(3)]
        t = {key: statistics.median(r["timings"][key] for r in runs) for key in runs[0]["timings"]}
        faces = sum(len(p.faces()) for p in parts)
        print(
            f"{k:>3} {faces:>6} {runs[0]['contacts']['total']:>9} {t['load']:>8.4f} {t['contacts']:>11.4f} "
            f"{t['kinematics']:>13.4f} {t['total']:>8.4f}  {runs[0]['reason']}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer rows")
    args = ap.parse_args()
    from threadpoolctl import threadpool_limits

    ks = [3, 6, 15] if args.quick else [3, 6, 9, 12, 15]
    with threadpool_limits(limits=1):
        table_kinematics(ks, [2, 5, 12] if args.quick else [2, 4, 8, 14])
    table_brep(ks)


if __name__ == "__main__":
    main()
