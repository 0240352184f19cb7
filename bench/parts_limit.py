"""How the kinematic stage's time grows with the part count K (sphere, evenly spread directions, stage
"kinematic"); the bound core.limits.MAX_PARTS comes from this table.  Prints K, valid, median seconds.

    PYTHONPATH=. .venv/bin/python bench/parts_limit.py [K ...] [--repeat N]
"""

from __future__ import annotations

import statistics
import sys
import time


def main(argv: list[str]) -> None:
    import core
    from core import limits
    from core.pipeline import DesignFailed

    repeat = 1
    if "--repeat" in argv:
        i = argv.index("--repeat")
        repeat, argv = int(argv[i + 1]), argv[:i] + argv[i + 2 :]
    ks = [int(a) for a in argv]
    limits.MAX_PARTS = 10**6  # measure past the refusal
    print(f"{'K':>4} | {'valid':<5} | {'median s':>8}")
    for k in ks or [4, 8, 12, 16, 20, 24]:
        times, valid = [], None
        for _ in range(repeat):
            t = time.perf_counter()
            try:
                valid = core.design("sphere", parts=k, stage="kinematic").valid
            except DesignFailed:
                valid = False
            times.append(time.perf_counter() - t)
        print(f"{k:>4} | {str(valid):<5} | {statistics.median(times):>8.1f}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
