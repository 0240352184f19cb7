"""The order OCCT is given a part's fillet edges (docs/design.md 17.22): a corpus of clearance parts just
before their rounds, each whole set tried in the listed order (the stage's only order), in other orders,
and with the last edge first (the second attempt measured and left out in 17.22), at several radii.

The corpus: `design SHAPE --parts K --clearance 0.2 --fillet 1` run until the rounds stage, whose parts and
`outer_cut_edges` are taken as the stage gets them.  Each attempt runs as the stage runs it (core.realize
.attempts.Attempt: a forked child under a CPU limit, judged as the stage judges), two at a time, with the
first attempt's radii (round_radii: r/2 where a round has no room).  Prints, per radius: parts rounded in
each order (+ gained / - lost against the listed order), the parts BRepCheck rejects in the listed order
and how many of them the last-edge-first order rounds, and the attempts' CPU.

Run:  PYTHONPATH=. .venv/bin/python bench/bench_fillet_order.py [--designs sphere:6,box:3] [--radii 0.5,1,2]
"""

from __future__ import annotations

import argparse
import time

import build123d as bd

import core
import core.realize.part_steps as part_steps
from core.realize.attempts import INVALID_STATUS, Attempt
from core.realize.round_room import round_radii

CORPUS = (
    "sphere:4,sphere:5,sphere:6,sphere:7,sphere:8,box:3,box:4,box:6,house:4,bowl:4,bowl:6,torus:4,vase:4,"
    "pumpkin:4,genus4:4,teddy:4"
)
CPU_LIMIT = 10.0  # s per attempt (the stage's is 20 s; the corpus's slow failures need not run that long)


class _Taken(BaseException):
    """Stops the design once the rounds stage has its parts (not an Exception: nothing may catch it)."""


def clearance_parts(shape: str, k: int) -> list[tuple[bd.Shape, list[int]]]:
    """The parts with edges to round and those edges, as the rounds stage of the design gets them."""
    taken: list[tuple[bd.Shape, list[int]]] = []
    real = part_steps.fillet_parts_meshed

    def take(parts, edge_lists, *args, **kwargs):
        taken.extend((p, e) for p, e in zip(parts, edge_lists) if e)
        raise _Taken

    part_steps.fillet_parts_meshed = take
    try:
        core.design(shape, parts=k, clearance=0.2, fillet=1.0)
    except _Taken:
        pass
    finally:
        part_steps.fillet_parts_meshed = real
    return taken


def orders(edges: list[int], part: bd.Shape) -> dict[str, list[int]]:
    lengths = {e: part.edges()[e].length for e in edges}
    return {
        "listed": list(edges),
        "reversed": edges[::-1],
        "shortest first": sorted(edges, key=lengths.__getitem__),
        "last edge first": edges[-1:] + edges[:-1],  # the chain closed one corner earlier
    }


def run_attempts(jobs: list[tuple], width: int = 2) -> list[tuple[str, float]]:
    """(part, order, radius of each edge) -> (status, CPU s) each, `width` children at a time."""
    results: list[tuple[str, float] | None] = [None] * len(jobs)
    running: list[tuple[int, Attempt]] = []
    todo = list(enumerate(jobs))
    while todo or running:
        while todo and len(running) < width:
            i, (part, order, radius_of) = todo.pop(0)
            running.append((i, Attempt(part, order, [radius_of[e] for e in order], CPU_LIMIT)))
        i, att = running.pop(0)
        _, status, sec = att.finish()
        results[i] = (status, sec)
    return [r for r in results if r is not None]


def outcomes(corpus: list[tuple[bd.Shape, list[int]]], radius: float) -> list[dict[str, tuple[str, float]]]:
    """Per part: order name -> (status, CPU s); orders equal to another are run once."""
    jobs, where = [], []
    for part, edges in corpus:
        radius_of = dict(zip(edges, round_radii(part, edges, radius)))
        seen: dict[tuple, int] = {}
        names = {}
        for name, order in orders(edges, part).items():
            if tuple(order) not in seen:
                seen[tuple(order)] = len(jobs)
                jobs.append((part, order, radius_of))
            names[name] = seen[tuple(order)]
        where.append(names)
    got = run_attempts(jobs)
    return [{name: got[j] for name, j in names.items()} for names in where]


def report(radius: float, rows: list[dict[str, tuple[str, float]]]) -> None:
    listed = [r["listed"][0] == "ok" for r in rows]
    print(f"r = {radius} mm: {len(rows)} parts")
    for name in rows[0]:
        ok = [r[name][0] == "ok" for r in rows]
        gained = sum(o and not lst for o, lst in zip(ok, listed))
        lost = sum(lst and not o for o, lst in zip(ok, listed))
        cpu = sum(r[name][1] for r in rows)
        print(f"  {name:15s} rounded {sum(ok):3d}  (+{gained} -{lost})  CPU {cpu:7.2f} s")
    rejected = [r for r in rows if r["listed"][0] == INVALID_STATUS]
    rescued = sum(r["last edge first"][0] == "ok" for r in rejected)
    print(f"  BRepCheck rejects {len(rejected)} in the listed order; the last edge first rounds {rescued} of them")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", default=CORPUS, help="SHAPE:K,... (default: the corpus of design.md 17.22)")
    ap.add_argument("--radii", default="0.5,1,2", help="mm, comma-separated")
    args = ap.parse_args()
    corpus: list[tuple[bd.Shape, list[int]]] = []
    t0 = time.process_time()
    for spec in args.designs.split(","):
        shape, k = spec.split(":")
        corpus.extend(clearance_parts(shape, int(k)))
    print(f"corpus: {len(corpus)} parts from {args.designs} ({time.process_time() - t0:.1f} s CPU to build)")
    for radius in (float(r) for r in args.radii.split(",")):
        report(radius, outcomes(corpus, radius))


if __name__ == "__main__":
    main()
