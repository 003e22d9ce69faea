"""Shared pieces of the scenario schema, and its one-line errors.

Every table is ``Strict``: an unknown key is an error, numbers must be finite (NaN and inf are
refused by name), a string is never coerced to a number (``duration_s = "300"`` is refused),
and an assignment to a loaded scenario (``sc.simulation.step_s = -0.1``) is validated exactly as
the same value in a TOML file would be, raising the same one-line ``ScenarioError``.
"""

import functools
import math
import types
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
    """The keys of the table at ``path`` below ``model``: a field's name steps into its table
    (alone or optional), an index or a key into the table of a list or dict."""
    annotation = model
    for key in path:
        tables = _tables(annotation)
        if len(tables) == 1:
            field = tables[0].model_fields.get(key)
            if field is None:
                return []
            annotation = field.annotation
            continue
        items = [a for a in _members(annotation) if typing.get_origin(a) in (list, dict)]
        if len(items) != 1:
            return []
        annotation = typing.get_args(items[0])[-1]  # list[X], dict[str, X]: X
    tables = _tables(annotation)
    return list(tables[0].model_fields) if len(tables) == 1 else []


def _members(annotation) -> list:
    """The alternatives of a union or an optional (the annotation itself otherwise)."""
    if typing.get_origin(annotation) is Annotated:
        return _members(typing.get_args(annotation)[0])
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return [m for a in typing.get_args(annotation) for m in _members(a)]
    return [annotation]


def _tables(annotation) -> list[type[BaseModel]]:
    return [a for a in _members(annotation) if typing.get_origin(a) is None
            and isinstance(a, type) and issubclass(a, BaseModel)]


Vector3 = Annotated[list[float], Field(min_length=3, max_length=3)]
PositiveFloat = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
FOV = Annotated[float, Field(gt=0, le=180, description="full cone angle [deg], at most 180")]

# Physical ranges that several fields share (each field's range shows in docs/scenario.md): far
# beyond any spacecraft's values, well short of what overflows or underflows in the loop.
MAX_ANGLE_DEG = 360.0  # an angle: -360 to 360 deg
MAX_TIME_S = 1e10  # a time, a delay or a period: about 300 years
MIN_FREQUENCY_RAD_S = 1e-6  # a filter cutoff or natural frequency: a period of 72 days
MAX_FREQUENCY_RAD_S = 1e3  # far above any flight-software rate's Nyquist frequency
MIN_RATE_RAD_S = 1e-6  # a rate limit or threshold: 0.2 deg/h
MAX_RATE_RAD_S = 10.0  # a body rate, its limit or threshold: 573 deg/s
MIN_SIGMA_DEG = 1e-9  # an angle's least sigma where 0 is not allowed: 4e-6 arcsec
MAX_DIRECTION = 1e6  # a component of a direction that is normalised on use
MAX_LENGTH_M = 1e3  # a size or offset on the spacecraft
MAX_FIELD_NT = 1e6  # a magnetometer error: 1 mT, the Earth's field is below 7e4 nT
MAX_DIPOLE_AM2 = 1e4  # a magnetic dipole: large spacecraft have 1e2 to 1e3 A m^2
MAX_TORQUE_NM = 1e3  # a torque
MAX_MOMENTUM_NMS = 1e4  # an angular momentum
MAX_GYRO_DEG_PER_H = 1e5  # a gyro's noise, bias or drift: 28 deg/s
MAX_SCALE_FACTOR = 1.0  # a scale-factor error: 100 %
MAX_GAIN = 1e6  # a control gain in N m per unit error (quaternion, rad/s, rad s)


def within(low: float, high: float, *, low_excluded: bool = False):
    """A float from ``low`` (excluded with ``low_excluded``) to ``high``."""
    return Annotated[float, Field(gt=low, le=high) if low_excluded else Field(ge=low, le=high)]


def positive(high: float):
    """A float above 0, at most ``high``."""
    return within(0.0, high, low_excluded=True)


def signed(limit: float):
    """A float from -``limit`` to ``limit``."""
    return within(-limit, limit)


def vector3(limit: float):
    """Three floats, each from -``limit`` to ``limit``."""
    return Annotated[list[signed(limit)], Field(min_length=3, max_length=3)]


Direction = vector3(MAX_DIRECTION)  # normalised on use
Angle = signed(MAX_ANGLE_DEG)
Misalignment = vector3(180.0)  # a small rotation vector [deg]


def is_multiple(x: float, step: float) -> bool:
    k = x / step
    if not math.isfinite(k) or k > 1e15:  # beyond any step count; round() would overflow
        return False
    return abs(k - round(k)) < 1e-9 * max(1.0, k) and round(k) >= 1


def unit_quaternion(v: list) -> list:
    """A quaternion given to 1e-6 of unit norm, normalised (one already unit to the last bits
    is left as is, so that scenarios round-trip); ValueError otherwise."""
    with np.errstate(over="ignore"):  # a component of 1e300: inf, refused below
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


def distinct(items: list, what: str) -> list:
    """``items`` unless one is given twice: ValueError "<item> twice; expected distinct <what>"."""
    twice = next((x for i, x in enumerate(items) if x in items[:i]), None)
    if twice is not None:
        raise ValueError(f"{twice!r} given twice; expected distinct {what}")
    return items
