"""The scenario reference (docs/scenario.md), generated from the schema itself.

``python -m adcskit.scenario.reference > docs/scenario.md``; a test keeps the file current.
"""

import types
import typing

import annotated_types as at
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from adcskit.scenario.dispersions import Distribution
from adcskit.scenario.required import required_paths
from adcskit.scenario.schema import Scenario


def _type_name(annotation) -> str:
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _type_name(typing.get_args(annotation)[0])
    if origin is typing.Literal:
        return " \\| ".join(f'`"{a}"`' for a in typing.get_args(annotation))
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(annotation))
    if origin is list:
        return f"list of {_type_name(typing.get_args(annotation)[0])}"
    if origin is dict:
        return "table of path = distribution"
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return f"table [{annotation.__name__}]"
    return getattr(annotation, "__name__", str(annotation)).replace("NoneType", "none")


def _constraints(annotation) -> typing.Iterator[list]:
    """The bounds (``Ge``, ``Gt``, ``Le``, ``Lt``) of each number type inside ``annotation``."""
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) is typing.Annotated:
        meta = [m for item in args[1:] for m in
                (item.metadata if isinstance(item, FieldInfo) else [item])]
        bounds = [m for m in meta if isinstance(m, at.Ge | at.Gt | at.Le | at.Lt)]
        if bounds:
            yield bounds
        yield from _constraints(args[0])
    else:
        for arg in args:
            yield from _constraints(arg)


def _range(field) -> str:
    """The field's range as written in its meaning, e.g. ``range: 0 < x <= 180``."""
    texts = []
    for bounds in [field.metadata] + list(_constraints(field.annotation)):
        low = [f"{b.ge:g} <= " for b in bounds if isinstance(b, at.Ge)] + \
            [f"{b.gt:g} < " for b in bounds if isinstance(b, at.Gt)]
        high = [f" <= {b.le:g}" for b in bounds if isinstance(b, at.Le)] + \
            [f" < {b.lt:g}" for b in bounds if isinstance(b, at.Lt)]
        text = "".join(low[:1]) + "x" + "".join(high[:1])
        if text != "x" and text not in texts:
            texts.append(text)
    return f" (range: {'; '.join(texts)})" if texts else ""


def _default(field, path: str = "") -> str:
    if field.is_required():
        return "**required**"
    if path in required_paths():
        return "**required** where used"
    value = field.default
    if isinstance(value, BaseModel):
        return "(table)"
    return "none" if value is None else f"`{value!r}`".replace("'", '"')


def _nested_models(annotation):
    for arg in typing.get_args(annotation) or (annotation,):
        if isinstance(arg, type) and issubclass(arg, BaseModel):
            yield arg
        elif typing.get_args(arg):
            yield from _nested_models(arg)


def _tables(model: type[BaseModel], path: str):
    yield path, model
    for name, field in model.model_fields.items():
        for sub in _nested_models(field.annotation):
            if sub is not Distribution:
                yield from _tables(sub, f"{path}.{name}" if path else name)


def reference() -> str:
    lines = [
        "# Scenario reference",
        "",
        "Generated from the schema (`python -m adcskit.scenario.reference`); do not edit.",
        "Units are SI unless the key names them (`_km`, `_deg`, `_nt`, `_rpm`, ...). A",
        "misspelled key is an error. `base = \"PRESET\"` starts from a preset: the file's",
        "tables replace its values key by key. `adcskit show PRESET` prints any preset in",
        "full; `adcskit show FILE` marks each value that came from a default. A key",
        "**required** where used must be given when the scenario uses it (its meaning says",
        "when): no published mission's value stands in for it.",
        "",
    ]
    for path, model in _tables(Scenario, ""):
        lines += [f"## `[{path}]`" if path else "## top level", ""]
        doc = (model.__doc__ or "").strip()
        if doc and not doc.startswith("!!!") and model.__module__.startswith("adcskit"):
            lines += [" ".join(doc.split()), ""]
        lines += ["| key | type | default | meaning |", "|---|---|---|---|"]
        for name, field in model.model_fields.items():
            desc = " ".join((field.description or "").split()) + _range(field)
            key = f"{path}.{name}" if path else name
            lines.append(f"| `{name}` | {_type_name(field.annotation)} | {_default(field, key)} | "
                         f"{desc} |")
        lines.append("")
    lines += ["## `[dispersions]` entries", "", " ".join(
        (Distribution.__doc__ or "").split()) or "Each entry: a distribution.", ""]
    import adcskit.scenario.dispersions as d

    lines += [d.__doc__.strip(), ""]
    lines += ["| key | type | default |", "|---|---|---|"]
    for name, field in Distribution.model_fields.items():
        lines.append(f"| `{name}` | {_type_name(field.annotation)} | {_default(field)} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(reference(), end="")
