"""`coordasm` command line.  Each subcommand lives in its own module with `register(subparsers)`.

Exit status: 0 success, 1 a "no" verdict or a failed design, 2 bad input (one line on stderr).
"""
from __future__ import annotations

import argparse
import importlib
import sys

from core.errors import InputError

# module name -> registers one subcommand; a module missing here is simply not offered
SUBCOMMAND_MODULES = ["verify_cmd", "design_cmd", "demo_cmd", "render_cmd", "stability_cmd", "cnc3_cmd"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="coordasm",
        description="Design and verify coordinate-motion assemblies (parts that come apart by one motion only).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMAND_MODULES:
        try:
            module = importlib.import_module(f"core.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"core.cli.{name}":
                continue
            raise
        module.register(sub)
    return parser



def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "handler", None):
        parser.print_help()
        return 2
    try:
        return int(args.handler(args))
    except InputError as exc:
        print(f"coordasm {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
