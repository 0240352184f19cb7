"""Keep kernel chatter off stdout: OCCT's STEP reader prints `**** ERR StepFile` lines with C++ std::cout,
which would break `--json` output.  `kernel_stdout_to_stderr()` points file descriptor 1 at stderr while a
reader runs (the Python-level sys.stdout is flushed first, so nothing of ours is reordered)."""

from __future__ import annotations

import contextlib
import os
import sys
from typing import Iterator


@contextlib.contextmanager
def kernel_stdout_to_stderr() -> Iterator[None]:
    """Within the block, anything written to fd 1 (C or C++ code) goes to fd 2 instead.  The kernel writes
    to the process's fd 1 whatever Python's sys.stdout is, so the descriptors are used directly."""
    with contextlib.suppress(AttributeError, ValueError):
        sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        _flush_c_stdout()
        os.dup2(saved, 1)
        os.close(saved)


def _flush_c_stdout() -> None:
    """Flush the C library's stdout buffer (C++ std::cout is synced with it) before fd 1 is restored."""
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None).fflush(None)
