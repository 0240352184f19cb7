"""Run `coordasm` in-process for tests: (exit code, stdout, stderr), argparse's SystemExit included."""

from core.cli import main


def run_cli(capsys, *argv):
    try:
        rc = main(list(argv))
    except SystemExit as exc:  # argparse usage errors
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err
