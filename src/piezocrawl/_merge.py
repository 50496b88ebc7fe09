"""The layout a watched Newton creeps to (issue #10): where ``_watch.watched_newton``
stopped because gaps close as at a double root, the features on either side of each
joined (:func:`merged`), and the mark a lean try's misfit puts on such a layout
(:class:`Merged`), so that the search's first round starts there
(``_relayout.relayout``); and the marks of a lean round that is not known
(:class:`Spent`, :class:`Crept`: ``_lean._round_of``'s).

Private module behind :mod:`piezocrawl._lean`; pure Python (``_watch`` is numba's,
imported with the first compiled solve).
"""

from __future__ import annotations

from ._beam import CLAMPED, FLAT, POINT, TIP, Feature

__all__ = ["Crept", "Merged", "Spent", "merged"]


class Merged(list):
    """A misfit's topology (``lean_result``'s ``misfit``) that is the merged layout of
    the start given (``merges`` of them, ``_lean._merged_try``): the search's first round
    reads it as the start (``_relayout.relayout``)."""

    merges = 1


def merged(features: list[Feature], mask: int, x0: float, x1: float):
    """The layout ``features`` creep to where the gaps of ``mask`` close
    (``_watch.gaps``: gap k before feature k, the last after the last feature): its two
    sides joined, a flat from the left one's start to the right one's end, a point at an
    end a tip there, a flat's edge at an end on it (a tip there dropped); bit nf + 1 + i
    (a flat i whose length Newton would cross) a point at the flat's middle; None where
    a side is a clamp."""
    nf = len(features)
    features = [Feature(POINT, 0.5 * (f.a + f.b), 0.5 * (f.a + f.b))
                if (mask >> (nf + 1 + i)) & 1 and f.kind == FLAT else f
                for i, f in enumerate(features)]
    out: list = [None]  # None: an end of the strip
    for k, f in enumerate([*features, None]):
        if not (mask >> k) & 1:
            out.append(f)
            continue
        left = out.pop()
        if left is None or left.kind == TIP:
            kind = f.kind if f is not None else None
            joined = (Feature(TIP, x0, x0) if kind == POINT else
                      Feature(FLAT, x0, f.b) if kind == FLAT else None)
        elif f is None or f.kind == TIP:
            joined = (Feature(TIP, x1, x1) if left.kind == POINT else
                      Feature(FLAT, left.a, x1) if left.kind == FLAT else None)
        else:
            joined = Feature(FLAT, left.a, f.b) if CLAMPED not in (left.kind, f.kind) else None
        if joined is None:
            return None
        out.append(joined)
    return [f for f in out if f is not None]


class Spent:
    """``_lean._round_of``'s answer where Newton ran out of a lean budget ``budget`` below
    the search's: the search's round would go on iterating, so it is not known."""

    __slots__ = ("budget",)

    def __init__(self, budget: int):
        self.budget = budget


class Crept(Spent):
    """``_lean._round_of``'s answer where the watch stopped Newton as creeping
    (``_watch.CREPT``): the search's unwatched Newton would go on from there, so its
    round is not known; ``_relayout.relayout`` sends such a start to the QP's start at
    once (``QP_AFTER_FAILURE``), as a lone start's spent budget."""

    __slots__ = ()
