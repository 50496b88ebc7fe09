"""What the explorer's server accepts: every bound on a request, named once.

A request outside them is refused with a 4xx JSON message naming the field and the
allowed range (:class:`RequestError`, a :class:`~piezocrawl.errors.ConfigError`); the
bounds keep one request's work small enough that a single user on a laptop cannot
starve the solver (a few milliseconds per state, a few seconds per gait).
"""

from __future__ import annotations

from ..errors import ConfigError

MAX_BODY_BYTES = 256 * 1024
"""Largest request body (JSON): room for a robot file and a custom gait table."""
MAX_TOML_CHARS = 64 * 1024
"""Largest robot file (TOML text, the presets are ~4 kB) or gait file."""
MAX_SEGMENTS = 40
"""Most segments in a robot (issue #10's largest benchmark robot has 40 actuators)."""
MAX_MASSES = 20
"""Most extra payload masses in one state."""
MAX_PAYLOAD_KG = 0.5
"""Heaviest extra payload, kg (the paper robot itself weighs ~43 g)."""
MAX_GAIT_STEPS = 32
"""Most steps in a custom gait."""
MAX_CYCLES = 10
"""Most gait cycles one request simulates (the Coulomb cycle repeats from the second)."""
SAMPLE_RANGE = (11, 2001)
"""Allowed numbers of shape samples a state response carries (default 401)."""
DEFAULT_SAMPLES = 401
FRAME_SAMPLES = 161
"""Shape samples per animation frame of a gait."""
MU_RANGE = (1e-3, 10.0)
"""Friction coefficients allowed (static and kinetic)."""
INCLINE_RANGE_DEG = (-45.0, 45.0)
GRAVITY_RANGE = (0.0, 100.0)
"""m/s^2 (0: the rest position without gravity)."""
MODULUS_RANGE = (1e4, 1e13)
"""Foundation modulus, N/m^3 (soft foam to stiffer than the steel-backed strip sees)."""
PROFILE_HEIGHT_LIMIT = 0.1
"""Largest floor height of a profile ground, m (either sign; the strip is 0.5 m long)."""
STIFFNESS_RANGE = (1.0, 1e9)
"""Spring stiffness of a scale of the force rig, N/m."""
STEP_TIME_RANGE = (1e-3, 1e4)
"""Seconds per gait step."""
STATE_TIME_LIMIT = 10.0
"""Seconds a state solve may take before it is abandoned (its worker restarted)."""
GAIT_TIME_LIMIT = 60.0
"""Seconds a gait simulation may take."""
MAX_WAITING = 512
"""Requests allowed to wait for a solver worker; beyond them the server answers 503."""
SMALL_SLOPE_LIMIT = 0.3
"""Largest slope, rad (~17 deg), up to which the small-slope beam model is trusted: the
reproduction report's threshold (``reproduce.figure_data``); beyond it the page warns."""


class RequestError(ConfigError):
    """A request the server refuses: ``field`` (the JSON path it names, ``""`` for the
    request as a whole), the HTTP ``status`` (400 malformed, 413 too large, 422 invalid
    value), ``fields`` (per-field messages, for a robot file's several errors)."""

    def __init__(self, message: str, field: str = "", status: int = 422, fields=()):
        super().__init__(message)
        self.field = field
        self.status = status
        self.fields = list(fields) or ([{"field": field, "message": message}] if field else [])


class SolveTimeout(RequestError):
    """A solve that took longer than its time limit (its worker was restarted)."""

    def __init__(self, seconds: float, what: str):
        super().__init__(
            f"{what} took longer than the time limit of {seconds:g} s and was stopped "
            "(the solver worker was restarted); try fewer cycles, fewer substeps or a "
            "simpler ground",
            status=504,
        )
