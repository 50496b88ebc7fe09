"""``piezocrawl reproduce``: every model figure and number of the paper beside ours.

Every number in the report is computed by the library's own functions (the
closed forms, the exact solver, the gait simulation); nothing is typed in but
the paper's printed values, quoted as the paper gives them. Figure and equation
numbers are those of the published paper's .tex, as IEEEtran numbers them
(:mod:`.paper_numbers`).

The pieces: :mod:`.scenarios` (each computation once per run, cached) and
:mod:`.quantities` (the named values the claims compare), :mod:`.claims` (the
claims table, data) and :mod:`.verdicts` (the ``Claim`` row and the verdicts
computed from each row's value and stated threshold), :mod:`.paper_numbers` and
:mod:`.errata`, :mod:`.figure_data` (what each figure shows) and the figures that
only draw it (:mod:`.figures`, :mod:`.figures_beam`, :mod:`.figures_motion`,
:mod:`.figures_common`), :mod:`.report` (Markdown and HTML) and :mod:`.run`, the
driver :func:`run`, which writes report.html, report.md and report.json.
Importing the package does not import matplotlib.

report.json keys: ``preset``, ``quick``, ``figures`` (file names), ``captions``,
``thresholds`` (the verdict rules, text), ``claims`` (see below), ``errata``
(``number``, ``where``, ``printed``, ``corrected``), ``gait_steps``
(``"direction/mode"`` -> the first cycle's steps, m), ``verdict_counts``
({preset: {verdict: number of claims}}, both presets) and ``summary`` (those
counts as text, one line per preset, the run's preset first). Each claim: ``key``,
``claim``, ``paper`` (as printed), ``paper_value`` (number or [lo, hi], in
``unit``), ``paper_kind`` ('model' or 'experiment'), ``tolerance``,
``unit``, ``cites`` (paper figures/equations), ``closed_form`` and ``exact``
({preset: value or None}), ``exact_note``, ``shown`` (``closed_form`` and ``exact``
as the tables print them: {preset: text}), ``ours`` (the value the verdict
judges: exact where there is one, else the closed form), ``verdicts``
({preset: verdict}), ``verdict`` (the run's preset), ``errata`` (numbers) and
``reason``.
"""

from __future__ import annotations

from .claims import PRESETS, claim_rows, claims
from .errata import errata_rows
from .figures import FIGURES
from .paper_numbers import EQUATIONS
from .paper_numbers import FIGURES as PAPER_FIGURES
from .run import REPORT_FILES, run, summary, verdict_counts

__all__ = [
    "run",
    "summary",
    "verdict_counts",
    "claim_rows",
    "claims",
    "errata_rows",
    "FIGURES",
    "PAPER_FIGURES",
    "EQUATIONS",
    "PRESETS",
    "REPORT_FILES",
]
