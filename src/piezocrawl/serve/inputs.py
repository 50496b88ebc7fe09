"""A request's JSON read into checked, frozen inputs (:class:`StateRequest`,
:class:`GaitRequest`), every bad value refused with the field it names and its range.

The robot arrives as a preset name or as TOML text (an upload held in memory, never
a path): it is validated by :func:`piezocrawl.config.robot_from_dict` with the label
the user gave, so its errors read exactly as the command line prints them, and each
error line is mapped to the line of the text that holds the field
(:func:`field_lines`) for the page to show beside it.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
import warnings
from dataclasses import dataclass
from functools import lru_cache

from ..config import PRESETS, preset_path, robot_from_dict
from ..errors import ConfigError
from . import limits as lim
from .limits import RequestError

CLAMPS = (None, "left", "right", "both")
MODES = ("coulomb", "ideal")
GROUND_KINDS = ("flat", "rig", "platforms", "profile", "foundation")


def parse_body(body: bytes) -> dict:
    """The request body as a JSON object; NaN and Infinity literals are refused (JSON
    has no such numbers, Python's parser would accept them)."""
    if len(body) > lim.MAX_BODY_BYTES:
        raise RequestError(
            f"request body of {len(body)} bytes is over the limit of {lim.MAX_BODY_BYTES}",
            status=413,
        )

    def no_constant(name):
        raise ValueError(f"{name} is not a JSON number (give a finite number)")

    def bounded_int(text):
        # an integer past float's range becomes inf, which the number checks refuse
        # (math.isfinite raises on such an int instead of answering)
        return int(text) if len(text) <= 18 else float(text)

    try:
        data = json.loads(body.decode("utf-8"), parse_constant=no_constant, parse_int=bounded_int)
    except UnicodeDecodeError:
        raise RequestError("request body is not UTF-8 text", status=400) from None
    except ValueError as exc:
        raise RequestError(f"request body is not valid JSON: {exc}", status=400) from None
    except RecursionError:
        raise RequestError("request body is nested too deeply", status=400) from None
    if not isinstance(data, dict):
        raise RequestError("request body must be a JSON object", status=400)
    return data


def number(data: dict, key: str, lo: float, hi: float, unit: str, default=None,
           where: str = "", optional: bool = False) -> float | None:
    """``data[key]`` as a finite float in ``lo .. hi`` (``unit`` names it in the error)."""
    name = where + key
    u = f" {unit}" if unit else ""
    value = data.get(key, default)
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise RequestError(
            f"{name}: expected a number in {lo:g} .. {hi:g}{u}, got {value!r}", name
        )
    if not lo <= value <= hi:
        raise RequestError(f"{name}: {value:g}{u} is outside the allowed range "
                           f"{lo:g} .. {hi:g}{u}", name)
    return float(value)


def number_list(value, name: str, most: int) -> tuple[float, ...]:
    """A JSON array of at most ``most`` finite numbers."""
    if not isinstance(value, list):
        raise RequestError(f"{name}: expected a list of numbers, got {type(value).__name__}", name)
    if len(value) > most:
        raise RequestError(f"{name}: at most {most} values allowed, got {len(value)}", name)
    for k, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise RequestError(f"{name}[{k}]: expected a finite number, got {v!r}", f"{name}[{k}]")
    return tuple(float(v) for v in value)


def choice(data: dict, key: str, allowed: tuple, default):
    value = data.get(key, default)
    if value not in allowed or isinstance(value, bool):
        shown = ", ".join("null" if a is None else repr(a) for a in allowed)
        raise RequestError(f"{key}: allowed {shown}, got {value!r}", key)
    return value


def known_keys(data: dict, allowed: tuple, where: str = "") -> None:
    """Refuse a key the request format does not have (a typo would be ignored)."""
    for key in data:
        if key not in allowed:
            raise RequestError(
                f"{where}{key}: unknown field (allowed here: {', '.join(allowed)})", where + key
            )


# ---------------------------------------------------------------------------- robots
@dataclass(frozen=True)
class RobotSource:
    """A preset (``preset`` set) or a robot file's text and the name it is shown by."""

    preset: str | None = None
    text: str | None = None
    label: str = "robot.toml"


def robot_source(data: dict) -> RobotSource:
    """The ``robot`` field: ``{"preset": NAME}`` or ``{"toml": TEXT, "name": FILE}``."""
    spec = data.get("robot", {"preset": "paper"})
    if not isinstance(spec, dict):
        raise RequestError("robot: expected {\"preset\": NAME} or {\"toml\": TEXT}", "robot")
    known_keys(spec, ("preset", "toml", "name"), "robot.")
    if ("preset" in spec) == ("toml" in spec):
        raise RequestError("robot: give exactly one of preset or toml", "robot")
    if "preset" in spec:
        if spec["preset"] not in PRESETS:
            raise RequestError(
                f"robot.preset: allowed {', '.join(PRESETS)}, got {spec['preset']!r}",
                "robot.preset",
            )
        return RobotSource(preset=spec["preset"], label=f"preset {spec['preset']!r}")
    text, label = spec["toml"], spec.get("name", "robot.toml")
    if not isinstance(text, str):
        raise RequestError("robot.toml: expected the robot file's text", "robot.toml")
    if len(text) > lim.MAX_TOML_CHARS:
        raise RequestError(f"robot.toml: {len(text)} characters is over the limit of "
                           f"{lim.MAX_TOML_CHARS}", "robot.toml", status=413)
    if not isinstance(label, str) or not re.fullmatch(r"[\w .()+-]{1,80}", label):
        raise RequestError("robot.name: a file name of letters, digits and ._-+() "
                           "(at most 80)", "robot.name")
    return RobotSource(text=text, label=label)


@lru_cache(maxsize=32)
def load_source(source: RobotSource):
    """``(robot, warnings)`` of ``source``; a bad file raises :class:`RequestError`
    whose ``fields`` give each error line's field, message and line of the text."""
    text = preset_path(source.preset).read_text("utf-8") if source.preset else source.text
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = f"{source.label}: not valid TOML: {exc}"
        line = re.search(r"line (\d+)", str(exc))
        fields = [{"field": "", "message": message, "line": int(line[1]) if line else None}]
        raise RequestError(message, "robot.toml", fields=fields) from None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            robot = robot_from_dict(data, source.label)
        except ConfigError as exc:
            fields = error_fields(str(exc), text)
            raise RequestError(str(exc), "robot.toml", fields=fields) from None
    if len(robot.segments) > lim.MAX_SEGMENTS:
        raise RequestError(f"segments: {len(robot.segments)} segments is over the limit of "
                           f"{lim.MAX_SEGMENTS}", "robot.toml")
    return robot, tuple(str(w.message) for w in caught)


def error_fields(message: str, text: str) -> list[dict]:
    """Each ``  field.path: what`` line of a robot file's error, with the line of
    ``text`` that holds the field (or its nearest enclosing table; None if neither)."""
    lines = field_lines(text)
    out = []
    for row in message.splitlines()[1:]:
        match = re.match(r"^\s+([\w\[\].-]+): (.*)$", row)
        if not match:
            continue
        path = match[1]
        probe = path
        while probe and probe not in lines:
            shorter = re.sub(r"(\.[^.\[\]]+|\[\d+\])$", "", probe)
            probe = shorter if shorter != probe else ""
        out.append({"field": path, "message": row.strip(), "line": lines.get(probe)})
    return out


def field_lines(text: str) -> dict[str, int]:
    """Dotted field paths (``segments[1].length``) and the 1-based line that sets each,
    read from the text's table headers and ``key = value`` lines (enough for the
    flat files robots are; inline tables are located by their key)."""
    out: dict[str, int] = {}
    counts: dict[str, int] = {}
    prefix = ""
    for number_, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        header = re.match(r"^\[\[\s*([\w.\-\"]+)\s*\]\]", line)
        table = re.match(r"^\[\s*([\w.\-\"]+)\s*\]", line)
        if header:
            name = header[1].replace('"', "")
            counts[name] = counts.get(name, -1) + 1
            prefix = f"{name}[{counts[name]}]"
            out.setdefault(name, number_)
            out[prefix] = number_
        elif table:
            prefix = table[1].replace('"', "")
            out.setdefault(prefix, number_)
        elif (key := re.match(r"^([\w\-\"]+)\s*=", line)) is not None:
            name = key[1].replace('"', "")
            out[f"{prefix}.{name}" if prefix else name] = number_
    return out
