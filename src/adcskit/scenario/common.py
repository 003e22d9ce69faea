"""Shared pieces of the scenario schema."""

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", use_attribute_docstrings=True)


Vector3 = Annotated[list[float], Field(min_length=3, max_length=3)]
PositiveFloat = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
FOV = Annotated[float, Field(gt=0, le=180, description="full cone angle [deg], at most 180")]


def is_multiple(x: float, step: float) -> bool:
    k = x / step
    return abs(k - round(k)) < 1e-9 * max(1.0, k) and round(k) >= 1
