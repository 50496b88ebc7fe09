"""piezocrawl: quasi-static design and prediction of piezoelectric inchworm robots.

The pipeline follows the paper (Zheng et al.): :mod:`~piezocrawl.laminate`
(section properties) -> :mod:`~piezocrawl.robot` (segments, voltages) ->
:mod:`~piezocrawl.closed_forms` (the paper's formulas) and the exact contact
solver. The model, its conventions and the paper's errata are written out in
``docs/model.md`` of the source repository; robot and gait files and the command
line in ``docs/robot-file.md``, ``docs/gait-file.md`` and ``docs/cli.md``.
"""

from .config import load_robot
from .equilibrium import BALANCE_TOLERANCE, ClampReaction, Contact, Equilibrium
from .errors import (
    ConfigError,
    NoEquilibriumError,
    PiezocrawlError,
    PlausibilityWarning,
    VoltageRatingError,
)
from .gait import load_gait, paper_gait, simulate_gait
from .laminate import Laminate, Layer
from .robot import ActuatorType, Payload, Robot, Segment
from .solver import solve, solve_many


def _installed_version() -> str:
    """The version of the installed distribution; a source tree run without installing
    has no metadata, hence the fallback."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("piezocrawl")
    except PackageNotFoundError:
        return "0+unknown"


__version__ = _installed_version()

__all__ = [
    "BALANCE_TOLERANCE",
    "ActuatorType",
    "ClampReaction",
    "ConfigError",
    "Contact",
    "Equilibrium",
    "Laminate",
    "Layer",
    "NoEquilibriumError",
    "Payload",
    "PiezocrawlError",
    "PlausibilityWarning",
    "Robot",
    "Segment",
    "VoltageRatingError",
    "load_gait",
    "load_robot",
    "paper_gait",
    "simulate_gait",
    "solve",
    "solve_many",
]
