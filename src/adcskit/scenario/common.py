"""Shared pieces of the scenario schema."""

from datetime import UTC, datetime
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", use_attribute_docstrings=True)


Vector3 = Annotated[list[float], Field(min_length=3, max_length=3)]
PositiveFloat = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
FOV = Annotated[float, Field(gt=0, le=180, description="full cone angle [deg], at most 180")]


def unit_quaternion(v: list) -> list:
    """A quaternion given to 1e-6 of unit norm, normalised (one already unit to the last bits
    is left as is, so that scenarios round-trip); ValueError otherwise."""
    n = float(np.linalg.norm(v))
    if abs(n - 1) > 1e-6:
        raise ValueError(f"norm {n:.9g}: expected a unit quaternion [q1, q2, q3, q4]")
    return [x / n for x in v] if abs(n - 1) > 1e-12 else list(v)


def is_multiple(x: float, step: float) -> bool:
    k = x / step
    return abs(k - round(k)) < 1e-9 * max(1.0, k) and round(k) >= 1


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
