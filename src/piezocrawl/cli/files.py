"""The files a command reads and writes, checked before it computes anything."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..errors import ConfigError, PiezocrawlError


def check_text_file(path: str, option: str, kind: str) -> None:
    """Refuse a file that is not UTF-8 text before a parser trips over it.

    tomllib and csv only see decoded text; a binary file (a PNG passed by
    mistake) would otherwise end in a UnicodeDecodeError traceback.
    """
    target = Path(path)
    if not target.is_file():
        return  # the loaders say "neither a preset nor a file" in their own words
    try:
        target.read_bytes().decode("utf-8")
    except OSError as exc:
        raise ConfigError(f"{option}: cannot read {path}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{option}: {path} is not {kind} text (a binary file?): byte "
            f"0x{exc.object[exc.start]:02x} at offset {exc.start} is not UTF-8"
        ) from None


def _plot_formats() -> list[str]:
    """File extensions matplotlib's Agg canvas can write (png, pdf, svg, ...)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    return sorted(FigureCanvasAgg.get_supported_filetypes())


def _probe_writable_dir(directory: Path, option: str, path: str, verb: str = "write") -> None:
    """Create and remove a scratch file in ``directory``.

    ``os.access`` says yes to root even on read-only or virtual file systems
    (``/proc``), so only an actual write tells the truth.
    """
    try:
        fd, scratch = tempfile.mkstemp(dir=directory, prefix=".piezocrawl-probe-")
    except OSError as exc:
        raise PiezocrawlError(
            f"{option}: cannot {verb} {path}: directory {directory} is not writable "
            f"({exc.strerror})"
        ) from None
    os.close(fd)
    os.unlink(scratch)


def check_plot_path(path: str, force: bool) -> None:
    """Raise :class:`PiezocrawlError` if ``--plot path`` cannot be written.

    Checked before any computation: the extension must be one matplotlib
    writes, the directory must exist and be writable, and an existing file is
    only replaced with ``--force``.
    """
    target = Path(path)
    suffix = target.suffix.lower().lstrip(".")
    formats = _plot_formats()
    if suffix not in formats:
        raise PiezocrawlError(
            f"--plot: unsupported file type {target.suffix or '(none)'!r} in {path}; "
            f"allowed: {', '.join('.' + f for f in formats)}"
        )
    if target.is_dir():
        raise PiezocrawlError(f"--plot: {path} is a directory, not a file")
    directory = target.parent
    if not directory.is_dir():
        raise PiezocrawlError(f"--plot: cannot write {path}: directory {directory} does not exist")
    if target.exists() and not force:
        raise PiezocrawlError(f"--plot: {path} exists; pass --force to overwrite it")
    _probe_writable_dir(directory, "--plot", path)


def check_out_dir(path: str) -> None:
    """Raise :class:`PiezocrawlError` if the directory ``--out path`` cannot be created.

    The nearest existing ancestor must be a writable directory; an existing
    ``path`` must be a directory (whether it may be overwritten is the
    command's own rule).
    """
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise PiezocrawlError(f"--out: {path} is a file, not a directory")
    ancestor = target
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise PiezocrawlError(f"--out: cannot create {path}: {ancestor} is not a directory")
    _probe_writable_dir(ancestor, "--out", path, verb="create")


def check_paths(args) -> None:
    """Every input and output path of the command, checked before it computes anything."""
    gait = getattr(args, "gait", None)
    if gait:
        check_text_file(gait, "--gait", "TOML or CSV")
    if getattr(args, "plot", None):
        check_plot_path(args.plot, getattr(args, "force", False))
    if getattr(args, "out", None):
        check_out_dir(args.out)


def save_figure(path: str, make, force: bool) -> None:
    """Write a figure (format from its extension); replace a file only with --force."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    target = Path(path)
    if target.exists() and not force:
        raise PiezocrawlError(f"--plot: {path} exists; pass --force to overwrite it")
    fig = make()
    fig.savefig(target, dpi=150)
    plt.close(fig)
