"""``piezocrawl reproduce``: every model figure and number of the paper, as a report."""

from __future__ import annotations

from ..config import PRESETS
from .parser import Parser

DEFAULT_SAMPLES = 0
"""``--bands``'s default, :data:`piezocrawl.reproduce.bands.DEFAULT_SAMPLES` (not imported
here: the command line loads the report's modules only when the command runs)."""


def cmd_reproduce(args) -> int:
    """Write the paper's figures and the report to ``--out`` and print its summary."""
    from ..reproduce import run

    data = run(
        args.out,
        preset=args.preset or "paper",
        quick=args.quick,
        force=args.force,
        progress=not args.no_progress,
        hypotheses=args.hypotheses,
        bands=args.bands,
        seed=args.seed,
    )
    print(
        f"wrote {len(data['figures'])} figures, report.html, report.md and report.json "
        f"to {args.out}"
    )
    print(data["summary"])
    if "bands" in data:
        b = data["bands"]
        print(f"bands: {b['samples']} samples (seed {b['seed']}), "
              f"{len(b['failures'])} failed")
    if "hypotheses" in data:
        print("hypotheses: " + data["hypotheses"]["verdict"]["headline"])
    return 0


def add_command(parser: Parser) -> None:
    """The ``piezocrawl reproduce`` sub-command and its options."""
    p = parser.add_command(
        "reproduce",
        help="every model figure and number of the paper, beside ours, as PNGs and an HTML report",
    )
    p.add_argument(
        "--out", required=True, metavar="DIR", help="directory for the figures and reports"
    )
    p.add_argument(
        "--preset",
        choices=PRESETS,
        default="paper",
        help="robot of the figures (the claims table shows both presets)",
    )
    p.add_argument("--quick", action="store_true", help="coarser sweeps (under 20 s)")
    p.add_argument(
        "--hypotheses",
        choices=("quick", "coarse", "full"),
        default=None,
        help="grid of the 'which hypothesis explains the experiment' section "
        "(default: left out; its gaits on the force rig and the foundation take "
        "minutes, ~15 for coarse; full: every range finely)",
    )
    p.add_argument(
        "--bands",
        type=int,
        default=DEFAULT_SAMPLES,
        metavar="N",
        help="Monte Carlo samples of the uncertainty bands on the main predictions (about "
        "1 s of CPU each; default 0: no bands; 64 is a useful first look)",
    )
    p.add_argument(
        "--seed", type=int, default=0, metavar="S", help="seed of the bands' sample (default 0)"
    )
    p.add_argument("--force", action="store_true", help="overwrite a non-empty DIR")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_reproduce)
