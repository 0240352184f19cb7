"""Usage errors are one line on stderr and exit 2 (argparse alone prints its usage block plus a line)."""

from __future__ import annotations

import argparse
import sys


def one_line_usage_errors(parser: argparse.ArgumentParser, name: str) -> None:
    """Make `parser.error` print `coordasm NAME: error: MESSAGE (see coordasm NAME --help)` and exit 2."""
    prog = f"coordasm {name}".strip()

    def error(message: str):
        print(f"{prog}: error: {message} (see {prog} --help)", file=sys.stderr)
        sys.exit(2)

    parser.error = error  # type: ignore[method-assign]
