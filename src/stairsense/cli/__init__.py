"""The ``stairsense`` command line: one module per subcommand.

Each subcommand module defines ``NAME``, ``HELP``, ``add_arguments(parser)`` and
``run(args) -> int``; add it to :data:`COMMANDS` to make it a subcommand. Only the chosen
subcommand's ``add_arguments`` runs (some import heavy modules for their choices: ``sim``
the simulator), so a command's process holds only what that command needs.

Mistakes in user input (bad files, bad arguments) print one line on stderr and exit with
code 2, never a traceback; set ``STAIRSENSE_TRACEBACK=1`` to see the traceback anyway.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from stairsense import __version__
from stairsense.cli import bench, demo, detect, evaluate, info, run, sim, train

PROG = "stairsense"
COMMANDS = (demo, sim, info, detect, run, evaluate, bench, train)
EXIT_OK, EXIT_FAILURE, EXIT_USAGE = 0, 1, 2


class UsageError(Exception):
    """A bad command line; ``str(err)`` is the one line to print."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse that reports a bad command line as one line instead of usage plus error."""

    def error(self, message):
        raise UsageError(f"{self.prog}: error: {' '.join(message.split())}")


def build_parser(command: str | None = None) -> ArgumentParser:
    """The parser of every subcommand, with the arguments of ``command`` only when given."""
    parser = ArgumentParser(
        prog=PROG,
        description="Real-time stair perception for depth cameras (Intel RealSense D435/D435i).",
        epilog=f"Run '{PROG} COMMAND --help' for a command's options.")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND",
                                     parser_class=ArgumentParser)
    for module in COMMANDS:
        sub = commands.add_parser(module.NAME, help=module.HELP,
                                  description=(module.__doc__ or "").replace("``", ""))
        if command in (None, module.NAME):
            module.add_arguments(sub)
        sub.set_defaults(run=module.run)
    return parser


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    traceback = os.environ.get("STAIRSENSE_TRACEBACK", "") not in ("", "0")
    try:
        argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
        # The first word that is no option names the subcommand (the top level has no
        # options that take values).
        parser = build_parser(next((a for a in argv if not a.startswith("-")), None))
        args = parser.parse_args(argv)
        if args.command is None:
            names = ", ".join(m.NAME for m in COMMANDS)
            raise UsageError(f"{PROG}: error: choose a command ({names}); see '{PROG} --help'")
        return int(args.run(args) or EXIT_OK)
    except UsageError as err:
        print(err, file=sys.stderr)
        return EXIT_USAGE
    except ValueError as err:  # InputError and other bad values (unknown presets, ...)
        if traceback:
            raise
        print(f"{PROG}: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # stdout closed early (``stairsense info ... | head``)
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silences the flush at exit
        return EXIT_FAILURE
    except OSError as err:  # files the commands write: permissions, full disk, ...
        if traceback:
            raise
        where = f"{err.filename}: " if err.filename else ""
        print(f"{PROG}: error: {where}{_one_line(err.strerror or err)}", file=sys.stderr)
        return EXIT_USAGE
    except ImportError as err:  # an optional extra that is not installed
        if traceback:
            raise
        print(f"{PROG}: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
