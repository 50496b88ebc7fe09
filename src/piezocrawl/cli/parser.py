"""The argument parser's behaviour: defaults in the help, one-line usage errors,
and negative values that follow their option."""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence

from .format import error_line


def _informative(default) -> bool:
    # identity, not equality: 0 and 0.0 are real defaults, False (a flag) is not
    return not (
        default is None or default is False or default is argparse.SUPPRESS or default == []
    )


def _show_default(action: argparse.Action) -> None:
    """Append ``(default: ...)`` to an option's help when the default says something.

    Unlike argparse.ArgumentDefaultsHelpFormatter it leaves out defaults that
    carry no information (None, False, an empty list) and help texts that
    already state their default in words. An option without help gets the
    default as its help: argparse prints no line at all for it otherwise, so
    its default would stay hidden. argparse fills in ``%(default)s`` when it
    prints the help.
    """
    if not action.option_strings or not _informative(action.default):
        return
    if action.help is None:
        action.help = "(default: %(default)s)"
    elif action.help is not argparse.SUPPRESS and "default" not in action.help:
        action.help += " (default: %(default)s)"


class ExclusiveGroup:
    """A mutually exclusive group of a :class:`Parser` whose options the parser records."""

    def __init__(self, parser: Parser, group) -> None:
        self.parser = parser
        self.group = group

    def add_argument(self, *args, **kwargs) -> argparse.Action:
        """:meth:`argparse.ArgumentParser.add_argument`, in the group and in the registry."""
        return self.parser.record(self.group.add_argument(*args, **kwargs))


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose help shows defaults, whose usage errors are one line, and
    which records its options and sub-commands; sub-command parsers inherit the class.

    Attributes
    ----------
    options : list of argparse.Action
        Every option and positional argument added, in order (``-h`` first).
    commands : dict of str to Parser
        The sub-command parsers made by :meth:`add_command`, by name.
    """

    def __init__(self, *args, **kwargs):
        # before argparse's own __init__, which adds -h/--help through add_argument
        self.options: list[argparse.Action] = []
        self.commands: dict[str, Parser] = {}
        self._command_choices = None
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        """Print ``piezocrawl: error: ...`` and a pointer to the help, then exit with 2.

        argparse's own version prints the whole usage block first, which buries
        the one line that says what was wrong; ``--help`` shows the usage.
        """
        self.exit(2, error_line(f"{message} (see '{self.prog} --help')") + "\n")

    def record(self, action: argparse.Action) -> argparse.Action:
        """Register an action just added (here or in a group) and show its default."""
        _show_default(action)
        self.options.append(action)
        return action

    def add_argument(self, *args, **kwargs) -> argparse.Action:
        return self.record(super().add_argument(*args, **kwargs))

    def add_mutually_exclusive_group(self, **kwargs) -> ExclusiveGroup:
        """argparse's group, wrapped so that its options are recorded too."""
        return ExclusiveGroup(self, super().add_mutually_exclusive_group(**kwargs))

    def add_command(self, name: str, **kwargs) -> Parser:
        """A sub-command's parser (``piezocrawl NAME ...``); ``args.command`` is its name."""
        if self._command_choices is None:
            self._command_choices = self.add_subparsers(dest="command", required=True)
        parser = self._command_choices.add_parser(name, **kwargs)
        self.commands[name] = parser
        return parser

    def value_options(self) -> list[str]:
        """Option strings that take a value (``--volts``, not the flag ``--json``)."""
        return [opt for a in self.options if a.nargs != 0 for opt in a.option_strings]


# A value as users type it that argparse would take for an option: a negative
# number, or a list or pair starting with one (-100,300,...  -250:5  -1e3).
_NEGATIVE_VALUE = re.compile(r"-(\d|\.\d|inf\b|nan\b)", re.IGNORECASE)


def _value_options(parser: Parser) -> dict[str, list[str]]:
    """Option strings that take a value, per sub-command ('' for the top level)."""
    out = {"": parser.value_options()}
    for name, sub in parser.commands.items():
        out[name] = sub.value_options()
    return out


def join_negative_values(argv: Sequence[str], parser: Parser) -> list[str]:
    """Rewrite ``--opt -100,300`` as ``--opt=-100,300`` for every value-taking option.

    argparse treats a token starting with ``-`` as an option unless it is a
    plain negative number, so ``--volts -100,300,0,0,0`` and ``--mass -250:5``
    failed with "expected one argument". Abbreviated options (``--vol``) are
    resolved as argparse would: a unique prefix of a value-taking option.
    """
    options = _value_options(parser)
    current = options[""]
    out: list[str] = []
    tokens = list(argv)
    i = 0
    while i < len(tokens):
        token = tokens[i]
        out.append(token)
        if token == "--":
            out.extend(tokens[i + 1 :])
            break
        if token in options and token != "" and current is options[""]:
            current = options[token]
        elif (
            token.startswith("--")
            and "=" not in token
            and i + 1 < len(tokens)
            and _NEGATIVE_VALUE.match(tokens[i + 1])
        ):
            matches = [o for o in current if o == token] or [
                o for o in current if o.startswith(token)
            ]
            if len(matches) == 1:
                out[-1] = f"{token}={tokens[i + 1]}"
                i += 1
        i += 1
    return out
