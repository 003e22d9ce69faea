"""Load scenarios from preset names or TOML files; write them back as TOML.

Every failure becomes a ``ScenarioError`` whose message is one line naming the field, the
value and what was expected.
"""

import tomllib
from importlib import resources
from pathlib import Path

from pydantic import BaseModel, ValidationError

from adcskit.scenario.schema import Scenario


class ScenarioError(ValueError):
    """A scenario that cannot be used; the message names field, value and expectation."""


def preset_names() -> list[str]:
    folder = resources.files("adcskit.scenario").joinpath("presets")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def _preset_text(name: str) -> str:
    return resources.files("adcskit.scenario").joinpath(f"presets/{name}.toml").read_text()


def load_scenario(source: "str | Path | Scenario") -> Scenario:
    """A Scenario from a preset name, a TOML path, or a Scenario (returned as is)."""
    if isinstance(source, Scenario):
        return source
    text_source = str(source)
    path = Path(text_source)
    if text_source in preset_names():
        text, origin = _preset_text(text_source), f"preset {text_source}"
    elif path.suffix == ".toml" or path.exists():
        try:
            text = path.read_text()
        except OSError as exc:
            raise ScenarioError(f"scenario file {text_source!r}: {exc.strerror}") from None
        origin = text_source
    else:
        raise ScenarioError(
            f"scenario {text_source!r}: unknown preset; expected a TOML file or one of: "
            + ", ".join(preset_names())
        )
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{origin}: invalid TOML: {exc}") from None
    return scenario_from_dict(data)


def scenario_from_dict(data: dict) -> Scenario:
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(_one_line(exc)) from None


def _one_line(exc: ValidationError) -> str:
    errors = exc.errors()
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = [str(x) for x in err["loc"]]
    field = ".".join(loc) or "scenario"
    value = err.get("input")
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        allowed = _allowed_keys(Scenario, loc[:-1])
        msg = "unknown key; expected one of: " + ", ".join(allowed)
        return f"{field}: {msg}"
    if err["type"] == "missing":
        return f"{field}: missing; expected a value"
    if not loc:  # a check across tables: its message names the fields
        return msg
    if isinstance(value, dict):  # a whole table failed a cross-field check
        return f"{field}: {msg}"
    return f"{field} = {value!r}: {msg}"


def _allowed_keys(model: type[BaseModel], path: list[str]) -> list[str]:
    for key in path:
        field = model.model_fields.get(key)
        ann = getattr(field, "annotation", None)
        if not (isinstance(ann, type) and issubclass(ann, BaseModel)):
            return []
        model = ann
    return list(model.model_fields)


def to_toml(scenario: Scenario) -> str:
    """The fully resolved scenario as TOML that ``load_scenario`` accepts back unchanged."""
    data = scenario.model_dump(mode="json", exclude_none=True)
    lines: list[str] = []
    _write_table(data, [], lines)
    return "\n".join(lines).strip() + "\n"


def _write_table(table: dict, prefix: list[str], lines: list[str]) -> None:
    scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
    tables = {k: v for k, v in table.items() if isinstance(v, dict)}
    if prefix and scalars:
        lines.append(f"\n[{'.'.join(prefix)}]")
    for k, v in scalars.items():
        lines.append(f"{k} = {_toml_value(v)}")
    for k, v in tables.items():
        _write_table(v, prefix + [k], lines)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):  # a table inside a list: inline
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")
