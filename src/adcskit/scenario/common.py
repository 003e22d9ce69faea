"""Shared pieces of the scenario schema, and its one-line errors.

Every table is ``Strict``: an unknown key is an error, numbers must be finite (NaN and inf are
refused by name), a string is never coerced to a number (``duration_s = "300"`` is refused),
and an assignment to a loaded scenario (``sc.simulation.step_s = -0.1``) is validated exactly as
the same value in a TOML file would be, raising the same one-line ``ScenarioError``.
"""

import functools
import math
import typing
from datetime import UTC, datetime
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError

ECHO_CHARS = 60  # an echoed value is cut to this many characters


class ScenarioError(ValueError):
    """A scenario that cannot be used; the message names field, value and expectation."""


class _Owner:
    """The scenario a table belongs to: a link, not part of the table's value (any two are
    equal, so that equal scenarios compare equal)."""

    __slots__ = ("scenario",)

    def __init__(self, scenario):
        self.scenario = scenario

    def __eq__(self, other):
        return isinstance(other, _Owner)

    __hash__ = None


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False,
                              validate_assignment=True, use_attribute_docstrings=True)
    _path: str = PrivateAttr("")  # where this table sits in its scenario, e.g. "simulation"
    _owner: _Owner | None = PrivateAttr(None)  # the scenario it belongs to

    def __setattr__(self, name, value):
        if name not in type(self).model_fields:
            return super().__setattr__(name, value)
        before = self.__dict__.get(name)
        root = self._owner.scenario if self._owner is not None else None
        try:
            super().__setattr__(name, value)
            if root is not None:  # the checks across tables, as at load
                type(root).model_validate(root.model_dump())
        except ValidationError as exc:
            self.__dict__[name] = before  # a failed check across fields keeps the old value
            root_error = root is not None and exc.title == type(root).__name__
            raise ScenarioError(one_line(exc, type(root)) if root_error else
                                one_line(exc, type(self), self._path)) from None

    def label_tables(self, path: str = "", owner: _Owner | None = None) -> None:
        """Record in every nested table its dotted path and its scenario (for assignments).
        Written to the private attributes directly and over the fields that can hold tables
        only: a scenario's validation runs it on every table (half its time otherwise)."""
        self.__pydantic_private__.update(_path=path, _owner=owner)
        owner = owner or _Owner(self)
        for name in table_fields(type(self)):
            value = self.__dict__[name]
            children = value.items() if isinstance(value, dict) else enumerate(value) \
                if isinstance(value, list) else [(None, value)]
            for key, child in children:
                if isinstance(child, Strict):
                    sub = name if key is None else f"{name}.{key}"
                    child.label_tables(f"{path}.{sub}" if path else sub, owner)


@functools.cache
def table_fields(cls) -> tuple[str, ...]:
    """The fields of ``cls`` whose type can hold a table (a Strict model, alone, optional or
    in a list or dict)."""
    def holds_table(annotation) -> bool:
        if isinstance(annotation, type) and issubclass(annotation, Strict):
            return True
        return any(holds_table(a) for a in typing.get_args(annotation))

    return tuple(name for name, field in cls.model_fields.items()
                 if holds_table(field.annotation))


def echo(value) -> str:
    """``repr(value)``, cut to ``ECHO_CHARS`` characters."""
    text = repr(value)
    return text if len(text) <= ECHO_CHARS else text[: ECHO_CHARS - 3] + "..."


def one_line(exc: ValidationError, model: type[BaseModel] | None = None, prefix: str = "") -> str:
    """The first error of ``exc`` as one line: field, value, expectation."""
    errors = exc.errors()
    err = next((e for e in errors if e["type"] == "extra_forbidden"), None) or \
        next((e for e in errors if not _is_mismatch(e)), errors[0])  # a union: the closest member
    loc = [str(x) for x in err["loc"] if not _is_type_tag(x)]
    field = ".".join(([prefix] if prefix else []) + loc) or "scenario"
    value = err.get("input")
    msg = err["msg"].removeprefix("Value error, ").replace("\n", " ")
    if err["type"] == "extra_forbidden":
        allowed = _allowed_keys(model, loc[:-1]) if model is not None else []
        return f"{field}: unknown key; expected one of: " + ", ".join(allowed)
    if err["type"] == "missing":
        return f"{field}: missing; expected a value"
    if not loc:  # a check across fields: its message names them
        return f"{prefix}: {msg}" if prefix else msg
    if isinstance(value, dict):  # a whole table failed a cross-field check
        return f"{field}: {msg}"
    return f"{field} = {echo(value)}: {msg}"


def _is_mismatch(err) -> bool:
    """A value of the wrong type or literal (in a union: a member the value is not)."""
    return err["type"].endswith("_type") or err["type"] == "literal_error"


_TYPE_NAMES = {"float", "int", "str", "bool", "list", "dict", "none", "tuple"}


def _is_type_tag(part) -> bool:
    """A union member's name in an error's location (``list[float]``), not a field."""
    return isinstance(part, str) and (part in _TYPE_NAMES or any(c in part for c in "[]() ,'"))


def _allowed_keys(model: type[BaseModel], path: list[str]) -> list[str]:
    for key in path:
        field = model.model_fields.get(key)
        tables = [a for a in (typing.get_args(getattr(field, "annotation", None))
                              or (getattr(field, "annotation", None),))
                  if isinstance(a, type) and issubclass(a, BaseModel)]  # a table, or optional
        if len(tables) != 1:
            return []
        model = tables[0]
    return list(model.model_fields)


Vector3 = Annotated[list[float], Field(min_length=3, max_length=3)]
PositiveFloat = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
FOV = Annotated[float, Field(gt=0, le=180, description="full cone angle [deg], at most 180")]


def is_multiple(x: float, step: float) -> bool:
    k = x / step
    if not math.isfinite(k) or k > 1e15:  # beyond any step count; round() would overflow
        return False
    return abs(k - round(k)) < 1e-9 * max(1.0, k) and round(k) >= 1


def unit_quaternion(v: list) -> list:
    """A quaternion given to 1e-6 of unit norm, normalised (one already unit to the last bits
    is left as is, so that scenarios round-trip); ValueError otherwise."""
    n = float(np.linalg.norm(v))
    if abs(n - 1) > 1e-6:
        raise ValueError(f"norm {n:.9g}: expected a unit quaternion [q1, q2, q3, q4]")
    return [x / n for x in v] if abs(n - 1) > 1e-12 else list(v)


FIRST_UTC_YEAR = 1960  # UTC, and erfa.dat's table of TAI-UTC, begin on 1960-01-01


class TimeRangeError(ValueError):
    """A date outside the tables a model needs."""


def parse_epoch(epoch_utc: str) -> datetime:
    """ISO-8601 UTC string ('2005-11-14T04:09:31.2' or with 'Z'/'+00:00') to an aware datetime;
    ``TimeRangeError`` before 1960, where UTC is undefined."""
    dt = datetime.fromisoformat(epoch_utc.replace("Z", "+00:00"))
    if dt.tzinfo is None:
        dt = dt.replace(tzinfo=UTC)
    dt = dt.astimezone(UTC)
    if dt.year < FIRST_UTC_YEAR:
        raise TimeRangeError(
            f"before {FIRST_UTC_YEAR}-01-01 UTC, where UTC is undefined; expected a date from "
            f"{FIRST_UTC_YEAR} on")
    return dt


def nonzero_vector(v, what: str):
    """``v`` unless it has (almost) zero length: ValueError "zero vector; expected <what>"."""
    if np.linalg.norm(v) < 1e-12:
        raise ValueError(f"zero vector; expected {what}")
    return v
