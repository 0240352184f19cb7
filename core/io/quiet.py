"""Keep kernel chatter off the terminal: OCCT's STEP reader prints `**** ERR StepFile` lines with C++ std::cout,
which would break `--json` output and the one-line rule for errors.  `kernel_chatter()` points file descriptor 1
at a temp file while a reader runs and hands back what the kernel said, so a refusal can quote its first error
in its one line (the Python-level sys.stdout is flushed first, so nothing of ours is reordered or lost).
COORDASM_DEBUG=1 also copies the chatter to stderr."""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
from dataclasses import dataclass, field
from typing import Iterator

_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_SAID_MAX = 160  # characters of the kernel's first error quoted in a message


@dataclass
class Chatter:
    """What C or C++ code wrote to fd 1 inside `kernel_chatter()`, one cleaned line per entry."""

    lines: list[str] = field(default_factory=list)

    def said(self) -> str:
        """'; the STEP reader said: ...' with the kernel's first error line, or '' when it said nothing."""
        errors = [ln for ln in self.lines if "ERR" in ln] or self.lines
        if not errors:
            return ""
        text = errors[0]
        return "; the reader said: " + (text if len(text) <= _SAID_MAX else text[: _SAID_MAX - 3] + "...")


@contextlib.contextmanager
def kernel_chatter() -> Iterator[Chatter]:
    """Within the block, anything written to fd 1 (C or C++ code) is captured instead of printed.  The
    kernel writes to the process's fd 1 whatever Python's sys.stdout is, so the descriptors are used directly."""
    with contextlib.suppress(AttributeError, ValueError):
        sys.stdout.flush()
    chatter = Chatter()
    saved = os.dup(1)
    with tempfile.TemporaryFile() as sink:
        try:
            os.dup2(sink.fileno(), 1)
            yield chatter
        finally:
            _flush_c_stdout()
            os.dup2(saved, 1)
            os.close(saved)
            sink.seek(0)
            text = sink.read().decode("utf-8", "replace")
            chatter.lines = [_clean(ln) for ln in text.splitlines() if _clean(ln)]
            if os.environ.get("COORDASM_DEBUG") and text:
                sys.stderr.write(text)


def _clean(line: str) -> str:
    """A kernel line without colour codes and the `****` frame."""
    return " ".join(_ANSI.sub("", line).strip().strip("*").split())


def _flush_c_stdout() -> None:
    """Flush the C library's stdout buffer (C++ std::cout is synced with it) before fd 1 is restored."""
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None).fflush(None)
