"""The argument parser's behaviour: defaults in the help, one-line usage errors,
and negative values that follow their option."""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence


class DefaultsHelpFormatter(argparse.HelpFormatter):
    """Append ``(default: ...)`` to an option's help when the default says something.

    Unlike argparse.ArgumentDefaultsHelpFormatter it leaves out defaults that
    carry no information (None, False, an empty list) and help texts that
    already state their default in words.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if action.option_strings and "default" not in text and _informative(action.default):
            text += " (default: %(default)s)"
        return text


def _informative(default) -> bool:
    # identity, not equality: 0 and 0.0 are real defaults, False (a flag) is not
    return not (
        default is None or default is False or default is argparse.SUPPRESS or default == []
    )


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose help shows defaults and whose usage errors are one line;
    sub-command parsers inherit the class."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", DefaultsHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        """Print ``piezocrawl: error: ...`` and a pointer to the help, then exit with 2.

        argparse's own version prints the whole usage block first, which buries
        the one line that says what was wrong; ``--help`` shows the usage.
        """
        self.exit(2, f"piezocrawl: error: {message} (see '{self.prog} --help')\n")

    def add_argument(self, *args, **kwargs):
        action = super().add_argument(*args, **kwargs)
        # argparse prints no line at all for an option without help, so its
        # default would stay hidden
        if action.help is None and action.option_strings and _informative(action.default):
            action.help = "(default: %(default)s)"
        return action


_NEGATIVE_VALUE = re.compile(r"-(\d|\.\d|inf\b|nan\b)", re.IGNORECASE)


def _value_options(parser: argparse.ArgumentParser) -> dict[str, list[str]]:
    """Option strings that take a value, per sub-command ('' for the top level)."""

    def taking(p: argparse.ArgumentParser) -> list[str]:
        return [
            opt for a in p._actions if a.nargs != 0 and a.option_strings for opt in a.option_strings
        ]

    out = {"": taking(parser)}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                out[name] = taking(sub)
    return out


def join_negative_values(argv: Sequence[str], parser: argparse.ArgumentParser) -> list[str]:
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
