"""A small cache of values derived from objects that never change.

Private module. A robot (a frozen pydantic model) and its segment table are never
modified, so what the solver derives from them (the piece layout, the voltage
conversion, the gait's natural frequencies) can be kept while the object lives.
Such objects are not hashable (they hold dicts and arrays), so an entry is keyed by
the object's ``id`` and holds it weakly: a hit is checked to be the same object, so
an ``id`` reused after the object was collected never returns another's value.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Hashable
from typing import Any


class ObjectCache:
    """Values per (object, key), at most ``size`` of them; the oldest go first."""

    def __init__(self, size: int):
        self.size = size
        self._items: dict[tuple[int, Hashable], tuple[weakref.ref, Any]] = {}

    def get(self, obj: object, key: Hashable, build: Callable[[], Any]) -> Any:
        """The value kept for ``obj`` and ``key``, else ``build()``, kept."""
        slot = (id(obj), key)
        hit = self._items.get(slot)
        if hit is not None and hit[0]() is obj:
            return hit[1]
        value = build()
        if len(self._items) >= self.size:
            self._items.pop(next(iter(self._items), None), None)  # another thread may have taken it
        self._items[slot] = (weakref.ref(obj), value)
        return value

    def clear(self) -> None:
        self._items.clear()
