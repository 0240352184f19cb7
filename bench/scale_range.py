"""Which shape sizes the full pipeline handles: a built-in sphere scaled to bounding-box diagonals from
1e-3 to 1e8 mm, designed with K = 3 (full stage).  Prints one row per size: diagonal, outcome, seconds.
The limits in core/limits.py come from this table.

    PYTHONPATH=. .venv/bin/python bench/scale_range.py [DIAGONAL_MM ...]
"""

from __future__ import annotations

import sys
import time


def main(argv: list[str]) -> None:
    import core
    from core import limits
    from core.shapes import builtin_shape

    sizes = [float(x) for x in argv] or [1e-3, 1e-2, 1e-1, 1e2, 1e5, 1e6, 1e7, 1e8]
    base = builtin_shape("sphere")
    d0 = base.bounding_box().diagonal
    limits.MIN_DIAGONAL_MM, limits.MAX_DIAGONAL_MM = 0.0, float("inf")  # measure past the refusal
    print(f"{'diagonal mm':>12} | {'outcome':<60} | {'s':>6}")
    for diag in sizes:
        t = time.perf_counter()
        try:
            r = core.design(base.scale(diag / d0), parts=3)
            outcome = "valid" if r.valid else f"not valid: {r.reason}"
        except Exception as exc:  # the table records every kernel failure: that is what it measures
            outcome = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        print(f"{diag:>12.3g} | {outcome[:60]:<60} | {time.perf_counter() - t:>6.1f}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
