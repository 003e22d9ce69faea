"""Immutable components as JAX pytrees.

``@pytree_dataclass`` makes a frozen dataclass whose fields are pytree leaves, except fields
declared with ``static()`` (Python values that select code paths, traced as compile-time
constants).
"""

import dataclasses
from typing import Any, TypeVar, dataclass_transform

import jax
import numpy as np

T = TypeVar("T")


def static(default: Any = dataclasses.MISSING) -> Any:
    """A dataclass field that is part of the pytree structure, not a traced leaf."""
    return dataclasses.field(default=default, metadata={"static": True})


def host_array(x, dtype=float):
    """Host data (numbers, lists, numpy) as a device array: ``jax.device_put`` of the numpy
    array, where ``jnp.asarray`` would compile a conversion for each new shape (about 20 ms
    each when a model is built)."""
    return jax.device_put(np.asarray(x, dtype))


@dataclass_transform(frozen_default=True)  # ``static(default)``: a default to type checkers
def pytree_dataclass(cls: type[T]) -> type[T]:
    cls = dataclasses.dataclass(frozen=True)(cls)
    fields = dataclasses.fields(cls)
    meta = [f.name for f in fields if f.metadata.get("static")]
    data = [f.name for f in fields if not f.metadata.get("static")]
    return jax.tree_util.register_dataclass(cls, data_fields=data, meta_fields=meta)
