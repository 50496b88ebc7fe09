"""Command-line interface: ``piezocrawl laminate|shape|...``.

One module per command (:mod:`.laminate`, :mod:`.shape`, :mod:`.gait`,
:mod:`.reproduce`, :mod:`.fit`), each adding its sub-command to the parser; :mod:`.options`
holds the options several commands share, :mod:`.files` the checks of the
files they read and write, :mod:`.format` how numbers, tables and warnings are
printed and :mod:`.parser` how the argument parser behaves.
"""

from __future__ import annotations

import os
import sys
import warnings
from collections.abc import Sequence

from ..errors import PiezocrawlError
from . import (
    dynamics,
    fit,
    gait,
    laminate,
    optimize,
    reproduce,
    serve,
    shape,
    sobol,
    sweep,
    sweep_plot,
)
from .files import check_out_dir, check_paths, check_plot_path
from .format import ROUND_OFF, error_line, format_number, format_table, one_line_warnings
from .laminate import laminate_report
from .parser import Parser, join_negative_values

__all__ = [
    "ROUND_OFF",
    "build_parser",
    "check_out_dir",
    "check_plot_path",
    "command_options",
    "format_number",
    "format_table",
    "join_negative_values",
    "laminate_report",
    "main",
]


def build_parser() -> Parser:
    """The ``piezocrawl`` parser with its sub-commands, one per command module."""
    from .. import __version__

    parser = Parser(
        prog="piezocrawl",
        description="Quasi-static model of piezoelectric inchworm robots (Zheng et al.).",
        epilog="Documentation: docs/cli.md, docs/robot-file.md and docs/gait-file.md "
        "in the source repository.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")

    commands = (laminate, shape, gait, dynamics, reproduce, fit, sweep, sweep_plot, sobol, serve,
                optimize)
    for command in commands:
        command.add_command(parser)
    return parser


def command_options() -> dict[str, list[str]]:
    """Every option string of every sub-command, by command name (``-h`` included).

    For the docs' check that docs/cli.md documents each option: argparse itself
    has no public way to list them.
    """
    parser = build_parser()
    return {
        name: [opt for action in sub.options for opt in action.option_strings]
        for name, sub in parser.commands.items()
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``piezocrawl ARGV...``; returns the exit code (0, or 2 for an error).

    Usage errors exit through :class:`SystemExit` with code 2, as argparse's do.
    """
    # catch_warnings restores showwarning on the way out: a Python caller of
    # main() (or of anything else) keeps the normal warnings
    with warnings.catch_warnings():
        warnings.showwarning = one_line_warnings(warnings.showwarning)
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    raw = sys.argv[1:] if argv is None else argv
    args, unknown = parser.parse_known_args(join_negative_values(raw, parser))
    if unknown:
        # the top-level parser would report them and point at its own --help; the
        # options that do exist are the sub-command's
        parser.commands[args.command].error(f"unrecognized arguments: {' '.join(unknown)}")
    try:
        check_paths(args)
        code = args.func(args)
        sys.stdout.flush()
        return code
    except PiezocrawlError as exc:
        print(error_line(str(exc)), file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader went away (``piezocrawl ... | head``): stop quietly, and keep
        # the interpreter's final flush from complaining on stderr
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
