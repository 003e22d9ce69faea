"""Dotted scenario keys: the name of one value of a scenario held as nested tables (dicts, as
TOML or ``Scenario.model_dump`` gives it), its tables' names and its own joined by dots:
``"fsw.pointing.natural_frequency_rad_s"`` is
``data["fsw"]["pointing"]["natural_frequency_rad_s"]``. A list (a vector, a matrix, the
``[[targets]]``) is a value, never walked into: a key has no list indices."""

#: ``get_key``'s default: a key that names nothing raises
_RAISE = object()


def get_key(data: dict, key: str, default=_RAISE):
    """The value at the dotted ``key`` of ``data`` (None where the scenario left an optional
    value out and ``data`` keeps it). Where ``key`` names nothing (a table on its way is absent,
    None in a dump that keeps them, or not a table; its last name is absent), ``default`` if
    given, else ``KeyError(key)``."""
    node = data
    for name in key.split("."):
        if not isinstance(node, dict) or name not in node:
            if default is _RAISE:
                raise KeyError(key)
            return default
        node = node[name]
    return node


def set_key(data: dict, key: str, value) -> None:
    """Set the value at the dotted ``key`` of ``data`` to ``value``, in place; its tables must
    be there (``KeyError(key)`` otherwise: none is made), its last name may be new."""
    head, _, last = key.rpartition(".")
    table = get_key(data, head, None) if head else data
    if not isinstance(table, dict):
        raise KeyError(key)
    table[last] = value
