"""Loading robots from TOML files and built-in presets, with clear validation errors."""

from __future__ import annotations

import tomllib
import warnings
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from ._validation import field_path, format_validation_error
from .errors import ConfigError, PlausibilityWarning
from .robot import Robot
from .units import Plausible, plausible_of, to_si

PRESETS = ("paper", "datasheet", "paper-packaged", "paper-imperfect", "measured")


def robot_from_dict(data: dict[str, Any], source: str = "<dict>") -> Robot:
    """Validate a parsed robot description; raise :class:`ConfigError` naming the fields.

    A valid value far outside what its field plausibly holds (a layer ``thickness =
    50.8``, i.e. metres) gets a :class:`~piezocrawl.errors.PlausibilityWarning` that
    names the field and the unit it probably meant.
    """
    try:
        robot = Robot.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, Robot, source)) from None
    for message in plausibility_messages(Robot, data):
        warnings.warn(f"{source}: {message}", PlausibilityWarning, stacklevel=2)
    return robot


def plausibility_messages(model: type[BaseModel], data: Any, loc: tuple = ()) -> list[str]:
    """``field.path: what is implausible`` for every quantity of ``data`` (raw, as parsed,
    already valid for ``model``) outside its field's :class:`~piezocrawl.units.Plausible`."""
    import typing

    out: list[str] = []
    if not isinstance(data, dict):
        return out
    for name, field in model.model_fields.items():
        if name not in data:
            continue
        value = data[name]
        where = loc + (name,)
        check = next((m for m in field.metadata if isinstance(m, Plausible)), None)
        check = check or plausible_of(field.annotation)
        if check is not None and value is not None and not isinstance(value, bool):
            plain = isinstance(value, int | float)
            try:
                si = float(value) if plain else to_si(value, check.unit)
            except ValueError:
                si = None
            text = None if si is None else check.message(si, plain)
            if text:
                out.append(f"{field_path(where)}: {text}")
            continue
        # nested models, lists and dicts of models
        ann = field.annotation
        args = typing.get_args(ann)
        origin = typing.get_origin(ann)
        if origin is list and isinstance(value, list) and _is_model(args[0]):
            for i, item in enumerate(value):
                out += plausibility_messages(args[0], item, where + (i,))
        elif origin is dict and isinstance(value, dict) and _is_model(args[1]):
            for key, item in value.items():
                out += plausibility_messages(args[1], item, where + (key,))
        elif origin not in (list, dict):
            members = [a for a in (ann, *args) if _is_model(a)]  # a model, or Optional[model]
            if members:
                out += plausibility_messages(members[0], value, where)
    return out


def _is_model(annotation: Any) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, BaseModel)


def preset_path(name: str):
    return resources.files("piezocrawl") / "presets" / f"{name}.toml"


def load_robot(source: str | Path) -> Robot:
    """Load a robot: a built-in preset name (``"paper"``, ``"datasheet"``) or a TOML file.

    >>> from piezocrawl import load_robot
    >>> robot = load_robot("paper")
    >>> robot.n_actuators
    5
    """
    if isinstance(source, str) and source in PRESETS:
        text = preset_path(source).read_text(encoding="utf-8")
        label = f"preset {source!r}"
    else:
        path = Path(source)
        if not path.is_file():
            raise ConfigError(
                f"robot: {str(source)!r} is neither a preset ({', '.join(PRESETS)}) nor a file"
            )
        text = path.read_text(encoding="utf-8")
        label = str(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{label}: not valid TOML: {exc}") from None
    return robot_from_dict(data, label)
