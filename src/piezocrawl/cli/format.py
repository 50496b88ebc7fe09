"""How the command line prints: numbers, tables, JSON, and one-line errors and warnings."""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence

import numpy as np

from ..errors import PlausibilityWarning


def error_line(message: str) -> str:
    """The one line a command prints on stderr for a usage or input error."""
    return f"piezocrawl: error: {message}"


def print_json(data) -> None:
    """``data`` as indented JSON (numpy arrays and scalars as lists and numbers)."""
    print(json.dumps(data, indent=2, allow_nan=False, default=_json_default))


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj)}")


def format_number(value: float, decimals: int, round_off: float = 0.0) -> str:
    """``value`` with ``decimals`` decimals, or in scientific notation when that would hide it.

    Fixed point keeps a column easy to read for ordinary magnitudes; a value
    below ``10**-decimals`` (which would print as 0.000) or of 10^7 and more
    switches to ``decimals`` significant decimals in ``e`` notation. A magnitude
    of at most ``round_off`` (in the printed unit) is floating-point noise around
    zero, not a small value: it prints as an unsigned 0 (so does -0.0).
    """
    magnitude = abs(value)
    if magnitude <= round_off or magnitude == 0:
        return f"{0.0:.{decimals}f}"
    if not np.isfinite(value) or 10.0**-decimals <= magnitude < 1e7:
        return f"{value:.{decimals}f}"
    return f"{value:.{decimals}e}"


# Relative size below which a printed result is round-off of a zero: measured
# against the problem's own scale (the strip length, the largest force), 1e-12 is
# ten times the solver's height tolerance (1e-13 of the length) and far below its
# force-balance tolerance (1e-9 of the weight), so nothing the solver resolves is
# hidden; an end clearance of 2e-20 m on a 0.5 m strip is not a clearance. A value
# small in absolute terms (a 1 nm wide strip's 7e-9 N) is kept: its scale is small too.
ROUND_OFF = 1e-12


def format_table(headers: Sequence[str], rows: Sequence[Sequence[str]], indent: str = "  ") -> str:
    """Text table whose column widths come from the content.

    Columns are separated by at least two spaces whatever the magnitudes, so
    cells never run together; text columns are left-aligned, the others
    (numbers) right-aligned. The first column is always text; another
    column is numeric when every cell but the placeholders "" and "-" parses
    as a number.
    """
    n = len(headers)
    for r in rows:
        if len(r) != n:
            raise ValueError(f"table row has {len(r)} cells, header has {n}")
    widths = [max([len(headers[j])] + [len(r[j]) for r in rows]) for j in range(n)]

    def numeric(j: int) -> bool:
        cells = [r[j] for r in rows if r[j] not in ("", "-")]
        try:
            [float(c) for c in cells]
        except ValueError:
            return False
        return bool(cells)

    right = [j > 0 and numeric(j) for j in range(n)]

    def line(cells: Sequence[str]) -> str:
        parts = [
            c.rjust(w) if r else c.ljust(w) for c, w, r in zip(cells, widths, right, strict=True)
        ]
        return (indent + "  ".join(parts)).rstrip()

    return "\n".join([line(headers)] + [line(r) for r in rows])


def one_line_warnings(previous):
    """A ``warnings.showwarning`` for the CLI: the package's own warnings as ``warning: ...``.

    Python's default format shows the module path and source line that raised the
    warning, which says nothing to someone who only wrote a robot file. Other
    categories (a library's DeprecationWarning) go to ``previous`` as before.
    """

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, PlausibilityWarning):
            print(f"warning: {message}", file=sys.stderr if file is None else file)
        else:
            previous(message, category, filename, lineno, file, line)

    return show
