"""`coordasm` command line.  Each subcommand lives in its own module with `register(subparsers)`.

Exit status: 0 success, 1 a "no" verdict or a failed design, 2 bad input (one line on stderr), 130 / 143
stopped by SIGINT / SIGTERM.  No traceback ever: an unexpected failure is one line and exit 1
(COORDASM_DEBUG=1 shows the traceback).
"""

from __future__ import annotations

import argparse
import atexit
import gc
import importlib
import os
import sys
from typing import NoReturn

from core.cli.usage import one_line_usage_errors
from core.errors import InputError

# module name -> registers one subcommand; a module missing here is simply not offered
SUBCOMMAND_MODULES = ["verify_cmd", "design_cmd", "demo_cmd", "render_cmd", "stability_cmd", "cnc3_cmd", "explore_cmd"]
_COMMAND_NAMES = {m.removesuffix("_cmd") for m in SUBCOMMAND_MODULES}  # the message prefix before parsing
GC_YOUNG, GC_OLDER = 20000, 20  # the `coordasm` process's cyclic-GC thresholds (console)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="coordasm",
        description="Design and verify coordinate-motion assemblies (parts that come apart by one motion only).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMAND_MODULES:
        try:
            module = importlib.import_module(f"core.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"core.cli.{name}":
                continue
            raise
        module.register(sub)
    for name, p in [("", parser), *sub.choices.items()]:
        one_line_usage_errors(p, name)
    return parser


def main(argv: list[str] | None = None) -> int:
    from core.cli.signals import Interrupted, install, stop_children

    install()
    argv = sys.argv[1:] if argv is None else list(argv)
    prog = f"coordasm {argv[0]}" if argv and argv[0] in _COMMAND_NAMES else "coordasm"
    try:
        parser = build_parser()
        args, extra = parser.parse_known_args(argv)
        if extra:  # said by the command's own parser, so the line names `coordasm design` and its --help
            _command_parser(parser, getattr(args, "command", None)).error(f"unrecognized arguments: {' '.join(extra)}")
        if not getattr(args, "handler", None):
            print(
                "coordasm: error: give a command: " + ", ".join(_commands(parser)) + " (see coordasm --help)",
                file=sys.stderr,
            )
            return 2
        prog = f"coordasm {args.command}"
        return int(args.handler(args))
    except InputError as exc:
        print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except Interrupted as exc:
        stop_children()
        print(f"{prog}: stopped by {exc}; nothing new was written", file=sys.stderr)
        return exc.code
    except BrokenPipeError:
        # the reader of stdout went away (e.g. `| head`): nothing more to say to anyone
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except Exception as exc:
        stopped = _interruption(exc)
        if stopped is not None:  # a signal inside C code (an extension's import) surfaces as its error
            stop_children()
            print(f"{prog}: stopped by {stopped}; nothing new was written", file=sys.stderr)
            return stopped.code
        if os.environ.get("COORDASM_DEBUG"):
            raise
        print(
            f"{prog}: failed: {type(exc).__name__}: {_one_line(exc)} (COORDASM_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        return 1


def console() -> NoReturn:
    """The `coordasm` command (pyproject's entry point): main() on sys.argv, then out of the process without
    the interpreter's teardown.  Freeing a design's OCCT shapes, meshes and modules one object at a time cost
    0.6-0.7 s CPU (1.5-2.7 s wall on a loaded machine) after everything was written (docs/design.md section
    17.9); the exit handlers still run and both streams are flushed.  Tests and scripts call main() instead."""
    # imports and a design allocate many short-lived wrappers (build123d shapes, vectors, records): at the
    # default 700 allocations per young collection the cyclic GC ran ~520 times, 0.25 s CPU (now 17, 0.07 s)
    gc.set_threshold(GC_YOUNG, GC_OLDER, GC_OLDER)
    code = main()
    try:
        sys.stdout.flush()
    except BrokenPipeError:  # as main() does: the reader of stdout went away, nothing more to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 1
    sys.stderr.flush()
    atexit._run_exitfuncs()  # multiprocessing's join of finished children, logging's flush
    os._exit(code)


def _interruption(exc: BaseException):
    """The Interrupted in exc's chain of causes, or None."""
    from core.cli.signals import Interrupted

    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, Interrupted):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _command_parser(parser: argparse.ArgumentParser, command: str | None) -> argparse.ArgumentParser:
    """The sub-parser of `command`, or `parser` itself when no command was given."""
    for action in parser._subparsers._group_actions if parser._subparsers and command else []:
        return action.choices[command]
    return parser


def _commands(parser: argparse.ArgumentParser) -> list[str]:
    for action in parser._subparsers._group_actions if parser._subparsers else []:
        return sorted(action.choices)
    return []


if __name__ == "__main__":  # pragma: no cover
    console()
