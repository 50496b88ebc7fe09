"""pydantic's validation errors as lines that name the field and what is allowed.

Private module, shared by robot files (:mod:`piezocrawl.config`), gait files and
:meth:`piezocrawl.robot.Robot.with_segments`.
"""

from __future__ import annotations

import typing
from typing import Any

from pydantic import BaseModel, ValidationError

__all__ = ["field_path", "format_validation_error"]


def field_path(loc: tuple) -> str:
    """A pydantic error location as the dotted path a user wrote (`segments[1].length`)."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _allowed_fields(model: type[BaseModel], loc: tuple) -> list[str] | None:
    """Field names allowed at ``loc`` (the parent of an unknown key), if they can be found."""
    current: Any = model
    for part in loc:
        if isinstance(current, type) and issubclass(current, BaseModel):
            if isinstance(part, int) or part not in current.model_fields:
                return None
            current = current.model_fields[part].annotation
            continue
        origin = typing.get_origin(current)
        args = typing.get_args(current)
        if origin in (list, tuple) and isinstance(part, int):
            current = args[0]
        elif origin is dict:
            current = args[1]
        elif args:  # Optional[...] and other unions: take the model member
            models = [a for a in args if isinstance(a, type) and issubclass(a, BaseModel)]
            if not models:
                return None
            current = models[0]
            if isinstance(part, str) and part in current.model_fields:
                current = current.model_fields[part].annotation
        else:
            return None
    # unwrap the last level
    while not (isinstance(current, type) and issubclass(current, BaseModel)):
        args = typing.get_args(current)
        models = [a for a in args if isinstance(a, type) and issubclass(a, BaseModel)]
        if not models:
            return None
        current = models[0]
    return list(current.model_fields)


def format_validation_error(exc: ValidationError, model: type[BaseModel], source: str) -> str:
    """Turn pydantic's error into lines ``field.path: what is wrong (allowed ...)``."""
    lines = [f"invalid {model.__name__.lower()} description in {source}:"]
    for err in exc.errors():
        loc = tuple(err["loc"])
        kind = err["type"]
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        if kind == "extra_forbidden":
            allowed = _allowed_fields(model, loc[:-1])
            msg = f"unknown field {loc[-1]!r}"
            if allowed:
                msg += f" (allowed here: {', '.join(allowed)})"
        elif kind == "missing":
            msg = "missing required field"
        elif kind == "literal_error":
            allowed = err["msg"].replace("Input should be", "allowed")
            msg = f"invalid value {err.get('input')!r}: {allowed}"
        where = field_path(loc)
        lines.append(f"  {where}: {msg}" if where else f"  {msg}")
    return "\n".join(lines)
