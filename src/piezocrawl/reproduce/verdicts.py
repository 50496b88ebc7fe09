"""A claim of the paper and how our values are judged against it.

Each claim keeps its kinds of values apart: the paper's printed value (a model
number of the paper, or a measurement), the closed form (the paper's formulas,
errata corrected, e.g. the seesaw), and the exact model (the exact solver of the
same beam model, or the gait simulated on it). The verdict is computed from those
values and the claim's stated threshold (:data:`THRESHOLDS`); no verdict is typed in.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

from ..errors import ConfigError

PARTLY_RELATIVE = 0.25
APPROX_RELATIVE = 0.10
THRESHOLDS = (
    "reproduced: within half a unit of the paper's last printed significant digit "
    "(141.9 mm: +-0.05 mm; 70 %: +-5 %), or within "
    f"{APPROX_RELATIVE:.0%} for a value the paper gives as approximate (~); for a range, "
    "inside it (with the same margin). Partly: within "
    f"{PARTLY_RELATIVE:.0%} relative. A model number of the paper is judged on the exact "
    "model where there is one (else the closed form): reproduced / partly reproduced / not "
    "reproduced, or 'formula reproduces, exact model disagrees (or partly)' when only the "
    "closed form is within the threshold. A measurement: model agrees / partly agrees / "
    "disagrees with experiment. Not computable: the model lacks an input. Our values are "
    "shown with one digit more than the paper prints, and with as many more as it takes "
    "for the shown (rounded) value to get the same verdict as the unrounded one."
)


class Verdict(StrEnum):
    """Every verdict :func:`verdict` gives, model claims first, best first."""

    REPRODUCED = "reproduced"
    PARTLY = "partly reproduced"
    FORMULA_EXACT_PARTLY = "formula reproduces, exact model partly"
    FORMULA_ONLY = "formula reproduces, exact model disagrees"
    NOT_REPRODUCED = "not reproduced"
    AGREES = "model agrees with experiment"
    PARTLY_AGREES = "model partly agrees with experiment"
    FORMULA_AGREES = "formula agrees with experiment, exact model disagrees"
    DISAGREES = "model disagrees with experiment"
    NOT_COMPUTABLE = "not computable"


VERDICTS = tuple(Verdict)


class PaperKind(StrEnum):
    """What the paper's number is: a number of its model, or a measurement."""

    MODEL = "model"
    EXPERIMENT = "experiment"


class Agreement(StrEnum):
    """How close one of our values is to the paper's (see :data:`THRESHOLDS`)."""

    WITHIN = "reproduced"
    PARTLY = "partly"
    OUTSIDE = "not"


@dataclass(frozen=True)
class Threshold:
    """How close counts as reproduced, and why."""

    why: str
    relative: float | None = None
    """Relative tolerance; None: half a unit of the paper's last printed digit."""


PRINTED = Threshold(why="the paper prints the value to this precision")
APPROXIMATE = Threshold(
    why="the paper gives the value as approximate (~)", relative=APPROX_RELATIVE
)


def printed_tolerance(printed: str) -> float:
    """Half a unit in the last significant digit of a printed number ('70' -> 5)."""
    digits = printed.lstrip("+-")
    if "." in digits:
        return 0.5 * 10.0 ** -len(digits.split(".")[1])
    stripped = digits.rstrip("0")
    return 0.5 * 10.0 ** (len(digits) - len(stripped)) if stripped else 0.5


def printed_decimals(printed: str) -> int:
    """Digits after the decimal point of a printed number ('141.9' -> 1, '70' -> 0)."""
    return len(printed.split(".")[1]) if "." in printed else 0


Value = Callable[[str], float | None]
"""One of our values for a preset name, SI (a named function of :mod:`.quantities`)."""


@dataclass(frozen=True, kw_only=True)
class Claim:
    """One row of the claims table: the paper's value, ours, and how they are judged."""

    key: str
    claim: str
    """The claim, in words."""
    paper: str
    """The paper's statement of the value, as printed."""
    paper_value: str | tuple[str, str]
    """The paper's number (or range) in ``unit``, as printed, for the verdict."""
    paper_kind: PaperKind
    cites: tuple[str, ...]
    """Where the paper states it (figures, equations)."""
    unit: str
    """The unit the paper gives the value in (see :data:`UNIT_SCALES`)."""
    threshold: Threshold = PRINTED
    closed_form: Value | None = None
    """The paper's closed form (errata corrected), SI."""
    exact: Value | None = None
    """The exact model (exact solver / gait on it), SI."""
    exact_note: str = ""
    """What the exact value is, where the column header does not say it all."""
    reason: str | Callable[[], str] = ""
    errata: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        # the threshold must say what the paper's wording says: '~' is approximate
        if ("~" in self.paper) != (self.threshold is APPROXIMATE):
            raise ConfigError(
                f"claim {self.key!r}: threshold must be APPROXIMATE exactly when the paper's "
                f"value {self.paper!r} is marked '~'"
            )
        if self.unit not in UNIT_SCALES:
            raise ConfigError(
                f"claim {self.key!r}: unit {self.unit!r}: allowed {', '.join(UNIT_SCALES)}"
            )

    @property
    def scale(self) -> float:
        """SI -> ``unit``."""
        return UNIT_SCALES[self.unit]

    def interval(self) -> tuple[float, float, float]:
        """(lo, hi, tolerance) of the paper's value in ``unit``."""
        printed = self.paper_value if isinstance(self.paper_value, tuple) else (self.paper_value,)
        lo, hi = float(printed[0]), float(printed[-1])
        if self.threshold.relative is not None:
            return lo, hi, self.threshold.relative * abs(hi + lo) / 2
        return lo, hi, max(printed_tolerance(v) for v in printed)


UNIT_SCALES = {
    "": 1.0,
    "%": 100.0,
    "mm": 1e3,
    "mm/s": 1e3,
    "um": 1e6,
    "mJ": 1e3,
    "V": 1.0,
    "Hz": 1.0,
    "deg": 1.0,
}
"""The units a claim may be stated in, as factors from SI (a ratio for '' and '%')."""


def agreement(claim: Claim, value: float | None) -> Agreement | None:
    """How close a value in the claim's unit is to the paper's; None if absent."""
    if value is None or not math.isfinite(value):
        return None
    lo, hi, tol = claim.interval()
    off = 0.0 if lo <= value <= hi else min(abs(value - lo), abs(value - hi))
    if off <= tol:
        return Agreement.WITHIN
    if off <= PARTLY_RELATIVE * max(abs(lo), abs(hi)):
        return Agreement.PARTLY
    return Agreement.OUTSIDE


def verdict(claim: Claim, closed_form: float | None, exact: float | None) -> Verdict:
    """The verdict from the values (in the claim's unit) and :data:`THRESHOLDS`."""
    a_cf, a_ex = agreement(claim, closed_form), agreement(claim, exact)
    judged = a_ex if exact is not None else a_cf
    if claim.paper_kind == PaperKind.EXPERIMENT:
        if judged == Agreement.WITHIN:
            return Verdict.AGREES
        if judged == Agreement.PARTLY:
            return Verdict.PARTLY_AGREES
        if exact is not None and a_cf == Agreement.WITHIN:
            return Verdict.FORMULA_AGREES
        if judged is None:
            return Verdict.NOT_COMPUTABLE
        return Verdict.DISAGREES
    if judged == Agreement.WITHIN:
        return Verdict.REPRODUCED
    if exact is not None and a_cf == Agreement.WITHIN:
        if a_ex == Agreement.PARTLY:
            return Verdict.FORMULA_EXACT_PARTLY
        return Verdict.FORMULA_ONLY
    if judged == Agreement.PARTLY:
        return Verdict.PARTLY
    if judged is None:
        return Verdict.NOT_COMPUTABLE
    return Verdict.NOT_REPRODUCED


MIN_SIGNIFICANT = 4
MAX_DECIMALS = 12


def shown_value(claim: Claim, value: float | None) -> str:
    """``value`` (in the claim's unit, no unit appended) as the report prints it.

    One decimal more than the paper prints (at least 4 significant digits), and more
    until the rounded number gets the verdict of the unrounded one: a reader who
    re-judges the printed digits against the thresholds reaches the report's verdict
    (2.24999 against 3 +- 25 % is 'not reproduced'; printed as 2.25 it would read as
    exactly on the 'partly' boundary).
    """
    if value is None:
        return "n/a"
    if not math.isfinite(value):
        return str(value)
    printed = claim.paper_value if isinstance(claim.paper_value, tuple) else (claim.paper_value,)
    decimals = max(printed_decimals(v) for v in printed) + 1
    # significant digits of the value, but not of round-off far below the paper's digits
    scale = max(abs(value), claim.interval()[2])
    decimals = max(decimals, MIN_SIGNIFICANT - 1 - math.floor(math.log10(scale)))
    want = agreement(claim, value)
    text = f"{value:.{decimals}f}"
    while agreement(claim, float(text)) != want and decimals < MAX_DECIMALS:
        decimals += 1
        text = f"{value:.{decimals}f}"
    # round-off below the printed precision is zero, not "-0.000"
    return text.lstrip("-") if float(text) == 0.0 else text


def _value(fn: Value | None, preset: str, scale: float) -> float | None:
    if fn is None:
        return None
    v = fn(preset)
    return None if v is None else float(v) * scale


def judged_row(claim: Claim, presets: tuple[str, ...], report_preset: str) -> dict:
    """The claim with our values for each preset, as shown, and the verdicts (one
    report.json ``claims`` entry)."""
    closed = {p: _value(claim.closed_form, p, claim.scale) for p in presets}
    exact = {p: _value(claim.exact, p, claim.scale) for p in presets}
    verdicts = {p: verdict(claim, closed[p], exact[p]) for p in presets}
    shown = {
        "closed_form": {p: shown_value(claim, closed[p]) for p in presets},
        "exact": {p: shown_value(claim, exact[p]) for p in presets},
    }
    lo, hi, tol = claim.interval()
    return {
        "key": claim.key,
        "claim": claim.claim,
        "paper": claim.paper,
        "paper_value": [lo, hi] if lo != hi else lo,
        "paper_kind": claim.paper_kind,
        "tolerance": tol,
        "unit": claim.unit,
        "cites": list(claim.cites),
        "closed_form": closed,
        "exact": exact,
        "exact_note": claim.exact_note,
        "shown": shown,
        "ours": {p: exact[p] if exact[p] is not None else closed[p] for p in presets},
        "verdicts": verdicts,
        "verdict": verdicts[report_preset],
        "errata": list(claim.errata),
        "reason": claim.reason() if callable(claim.reason) else claim.reason,
    }
