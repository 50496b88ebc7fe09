"""Unit handling at the edges of the package.

Everything inside piezocrawl is SI (m, N, kg, V, Pa). Config files and the
Python API may give quantities as strings with units (``"50.8 um"``,
``"203 GPa"``, ``"5 g"``, ``"1.3 ppm/V"``); they are parsed by pint here and
nowhere else. Plain numbers are taken to be in SI units already.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache
from typing import Annotated, Any

import pint
from pydantic import AfterValidator, BeforeValidator


@lru_cache(maxsize=1)
def ureg() -> pint.UnitRegistry:
    """The package's single unit registry (created on first use: pint is slow to load)."""
    registry = pint.UnitRegistry()
    if "ppm" not in registry:  # older pint releases lack it
        registry.define("ppm = 1e-6")
    return registry


def to_si(value: Any, unit: str) -> float:
    """Convert ``value`` (a number in SI units or a string such as ``"50.8 um"``) to ``unit``.

    Raises ``ValueError`` with a message that says what was expected.
    """
    if isinstance(value, bool):
        raise ValueError(f"expected a quantity in {unit}, got a boolean")
    if isinstance(value, int | float):
        number = float(value)
    elif isinstance(value, str):
        text = value.strip()
        if not text:
            raise ValueError(f"expected a quantity in {unit}, got an empty string")
        reg = ureg()
        try:
            quantity = reg.Quantity(text)
        except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError) as exc:
            raise ValueError(f"cannot read {value!r} as a quantity in {unit}: {exc}") from None
        except Exception as exc:  # pint raises assorted errors on malformed input
            raise ValueError(f"cannot read {value!r} as a quantity in {unit}: {exc}") from None
        try:
            number = float(quantity.to(unit or "dimensionless").magnitude)
        except pint.errors.DimensionalityError:
            raise ValueError(
                f"bad unit in {value!r}: expected a quantity convertible to {unit} "
                f"(dimension {reg.Quantity(1, unit or 'dimensionless').dimensionality}), "
                f"got dimension {quantity.dimensionality}"
            ) from None
    else:
        raise ValueError(f"expected a number or a string with units in {unit}, got {value!r}")
    if not math.isfinite(number):
        raise ValueError(f"must be a finite number in {unit}, got {number}")
    return number


def _range_checker(
    unit: str, gt: float | None, ge: float | None, lt: float | None, le: float | None
) -> Callable[[float], float]:
    parts = []
    if gt is not None:
        parts.append(f"> {gt:g} {unit}")
    if ge is not None:
        parts.append(f">= {ge:g} {unit}")
    if lt is not None:
        parts.append(f"< {lt:g} {unit}")
    if le is not None:
        parts.append(f"<= {le:g} {unit}")
    allowed = " and ".join(parts)

    def check(value: float) -> float:
        bad = (
            (gt is not None and not value > gt)
            or (ge is not None and not value >= ge)
            or (lt is not None and not value < lt)
            or (le is not None and not value <= le)
        )
        if bad:
            raise ValueError(f"out of range: allowed {allowed}, got {value:g} {unit}")
        return value

    return check


def Quantity(  # noqa: N802 - reads as a type in annotations
    unit: str,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> Any:
    """An annotated float field that accepts numbers (SI) or unit strings, with a range check."""
    return Annotated[
        float,
        BeforeValidator(lambda v: to_si(v, unit)),
        AfterValidator(_range_checker(unit, gt, ge, lt, le)),
    ]
