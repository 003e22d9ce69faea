"""Scenario tables of components registered at run time (``adcskit.components.register``).

``add_table("sensors", "star_tracker", StarTrackerTable)`` makes ``[sensors.star_tracker]`` a
validated, optional table of the schema, exactly like the built-in ones: misspelled keys are
errors, ``adcskit show`` prints it, and the scenario round-trips.
"""

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from adcskit.scenario.common import _table_fields
from adcskit.scenario.hardware import Actuators, Sensors
from adcskit.scenario.schema import Environment, Scenario

SECTIONS = {"sensors": Sensors, "actuators": Actuators, "environment": Environment}


def add_table(section: str, name: str, model: type[BaseModel]) -> None:
    """Accept an optional table ``[<section>.<name>]`` validated by ``model``."""
    if section not in SECTIONS:
        raise ValueError(f"section {section!r}: expected one of {sorted(SECTIONS)}")
    parent = SECTIONS[section]
    existing = parent.model_fields.get(name)
    if existing is not None:
        if existing.annotation == model | None:
            return
        raise ValueError(f"{section}.{name} is already a table of the scenario")
    parent.__annotations__[name] = model | None
    parent.model_fields[name] = FieldInfo(annotation=model | None, default=None,
                                          description=(model.__doc__ or "").strip() or None)
    parent.model_rebuild(force=True)
    Scenario.model_rebuild(force=True)
    _table_fields.cache_clear()  # the table fields of ``parent`` changed


def remove_table(section: str, name: str) -> None:
    """Undo ``add_table`` (tests register components for one test only)."""
    parent = SECTIONS[section]
    if parent.model_fields.pop(name, None) is not None:
        parent.__annotations__.pop(name, None)
        parent.model_rebuild(force=True)
        Scenario.model_rebuild(force=True)
        _table_fields.cache_clear()
