"""The ``jaxflutter`` command line: a thin layer over the public API.

Each sub-command lives in a module of this package that defines
``register(subparsers)``; it parses options into API calls and prints results.
Bad input ends in one line on stderr, ``jaxflutter <command>: error: <message>``,
and exit status 2, never a traceback; a result that could not be obtained (an
onset solve that did not converge) is exit status 1.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from collections.abc import Sequence

from .. import __version__

#: sub-command modules, in the order ``--help`` lists them.
COMMANDS = (
    "eig",
    "flutter",
    "vg",
    "sweep",
    "paper",
    "stiffness",
    "transfer",
    "simulate",
    "optimize",
)


class UsageError(Exception):
    """Bad command-line input: reported in one line with exit status 2."""

    def __init__(self, message: str, prog: str | None = None) -> None:
        super().__init__(message)
        self.prog = prog


#: what the library raises for input it cannot take (a value out of range, a number
#: that overflows, a file that cannot be read or written): one line, exit status 2.
#: Any other exception is a bug, and keeps its traceback.
INPUT_ERRORS = (ValueError, TypeError, OverflowError, FloatingPointError, OSError)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, as argparse does, no usage dump
        raise UsageError(message, self.prog)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="jaxflutter", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"jaxflutter {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as err:
            if err.name != f"{__name__}.{name}":
                raise
            continue
        module.register(sub)
    return parser


def _one_line(err: BaseException) -> str:
    text = " ".join(str(err).split())  # a library message may span lines
    return text or type(err).__name__


def _warning_printer(prog: str):
    """``warnings.showwarning`` for the command line: one line, no source line."""

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        print(f"{prog}: warning: {' '.join(str(message).split())}", file=sys.stderr)

    return show


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    prog = parser.prog
    try:
        args = parser.parse_args(argv)
        prog = f"{parser.prog} {args.command}"
        with warnings.catch_warnings():  # e.g. a RangeWarning: one line, like the errors
            warnings.showwarning = _warning_printer(prog)
            return int(args.run(args) or 0)
    except UsageError as err:
        print(f"{err.prog or prog}: error: {_one_line(err)}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into head: not an error
        return 0
    except INPUT_ERRORS as err:
        print(f"{prog}: error: {_one_line(err)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
