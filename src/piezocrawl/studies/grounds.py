"""The ground of a study's row from its settings (``ground``, ``ground_modulus``,
``ground_step``): the one place a sweep, an optimisation and a re-solve of an optimum's
written files build it (:func:`settings_ground`; an optimisation's ``summary.json``
``resolve`` has the three settings)."""

from __future__ import annotations

from ..errors import ConfigError
from ..ground import Foundation, paper_rig
from ..robot import Robot
from ..sensitivity import stepped_ground


def settings_ground(settings, robot: Robot):
    """The solver's ``ground`` for a study's settings ``ground`` (``"flat"`` or
    ``"rig"``), ``ground_modulus`` and ``ground_step`` (None: the rigid flat ground); an
    optimisation's ``summary.json`` ``resolve`` has the three, to re-solve its best
    design with."""
    lo, hi = -robot.total_length / 2, robot.total_length / 2
    ground = paper_rig(robot.total_length) if settings["ground"] == "rig" else None
    if settings["ground_modulus"] > 0:
        if ground is not None:
            raise ConfigError("ground_modulus: a foundation replaces the ground; use ground = flat")
        ground = Foundation(settings["ground_modulus"])
    if settings["ground_step"] != 0:
        if isinstance(ground, Foundation):
            raise ConfigError("ground_step: not on a foundation (ground_modulus > 0)")
        ground = stepped_ground(ground, 0.0, settings["ground_step"], (lo, hi))
    return ground
