"""``piezocrawl sweep``: a design study from a spec file, written as one table."""

from __future__ import annotations

import signal
from pathlib import Path

from ..errors import PiezocrawlError
from .files import check_text_file
from .parser import Parser


def cmd_sweep(args) -> int:
    """Load the spec, run the sweep, print where the table is and how many rows failed."""
    from ..studies import load_spec
    from ..studies.runner import run_sweep

    check_text_file(args.spec, "SPEC", "TOML")
    if args.workers is not None and args.workers < 1:
        raise PiezocrawlError(f"--workers: allowed an integer >= 1, got {args.workers}")
    if args.chunk is not None and args.chunk < 1:
        raise PiezocrawlError(f"--chunk: allowed an integer >= 1, got {args.chunk}")
    if args.scheduler is not None and "://" not in args.scheduler:
        raise PiezocrawlError(
            f"--scheduler: expected an address such as tcp://HOST:PORT, got {args.scheduler!r}"
        )
    spec = load_spec(args.spec)
    # SIGTERM (a batch system's kill, `timeout`) ends the sweep as Ctrl-C does, through
    # the runner's clean-up: its workers stop, the written chunks stay for --resume
    previous = signal.signal(signal.SIGTERM, _terminated)
    try:
        done = run_sweep(
            spec,
            Path(args.out_file),
            resume=args.resume,
            force=args.force,
            workers=args.workers,
            chunk=args.chunk,
            scheduler=args.scheduler,
            progress=not args.quiet,
        )
    except KeyboardInterrupt:
        print(f"interrupted; the finished chunks are kept: run again with --resume to "
              f"finish {args.out_file}")
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    resumed = f", {done.resumed_chunks} resumed" if done.resumed_chunks else ""
    print(
        f"{done.rows} configurations in {done.chunks} chunks{resumed}; "
        f"{done.failed_rows} failed (success false, with their message); written: {done.out}"
    )
    return 0


def _terminated(signum, frame):
    raise KeyboardInterrupt


def add_command(parser: Parser) -> None:
    """The ``piezocrawl sweep`` sub-command and its options."""
    p = parser.add_command(
        "sweep", help="a design study: many configurations from a spec, one table"
    )
    p.add_argument("spec", metavar="SPEC.toml", help="the study's spec (docs/studies.md)")
    p.add_argument(
        "--out",
        dest="out_file",
        metavar="TABLE",
        required=True,
        help="the table to write: TABLE.parquet or TABLE.csv",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="keep the finished chunks of an interrupted sweep of the same spec",
    )
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="run the chunks on this running Dask scheduler instead of local processes",
    )
    p.add_argument(
        "--workers", type=int, metavar="N", help="local processes (default: the CPU count)"
    )
    p.add_argument(
        "--chunk", type=int, metavar="N", help="configurations per chunk (default: the spec's)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--force",
        action="store_true",
        help="overwrite an existing table (and, without --resume, an unfinished sweep's parts)",
    )
    p.set_defaults(func=cmd_sweep)
