"""Load scenarios from preset names or TOML files; write them back as TOML.

A scenario may start from a preset or another file: ``base = "compass1-lqr-reduced-yaw"`` or
``base = "cube3u.toml"`` (relative to the file that names it) takes that scenario (itself
resolved the same way) and the file's tables replace its values key by key.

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
        text, origin, folder = _preset_text(text_source), f"preset {text_source}", None
    elif path.suffix == ".toml" or path.exists():
        try:
            text = path.read_text()
        except OSError as exc:
            raise ScenarioError(f"scenario file {text_source!r}: {exc.strerror}") from None
        origin, folder = text_source, path.resolve().parent
    else:
        raise ScenarioError(
            f"scenario {text_source!r}: unknown preset; expected a TOML file or one of: "
            + ", ".join(preset_names())
        )
    return scenario_from_dict(_parse(text, origin), folder)


def _parse(text: str, origin: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{origin}: invalid TOML: {exc}") from None


def _resolve_base(data: dict, folder: Path | None = None, chain: tuple[str, ...] = ()) -> dict:
    """``data`` laid over the preset or file its ``base`` key names (recursively); a file is
    found relative to ``folder``, the folder of the file that names it."""
    if "base" not in data:
        return data
    data = dict(data)
    base = data.pop("base")
    if not isinstance(base, str):
        raise ScenarioError(f"base = {base!r}: expected a preset name or a TOML file name")
    if base in preset_names():
        key, text, origin, parent_folder = base, _preset_text(base), f"preset {base}", None
    elif base.endswith(".toml"):
        path = (folder or Path.cwd()) / base
        key, origin, parent_folder = str(path.resolve()), base, path.resolve().parent
        try:
            text = path.read_text()
        except OSError as exc:
            raise ScenarioError(f"base = {base!r}: {exc.strerror} ({path}); expected a TOML "
                                "file relative to the file that names it") from None
    else:
        raise ScenarioError(f"base = {base!r}: unknown preset; expected a TOML file or one "
                            "of: " + ", ".join(preset_names()))
    if key in chain:
        raise ScenarioError(f"base = {base!r}: scenarios name each other in a cycle "
                            + " -> ".join(chain + (key,)))
    parent = _resolve_base(_parse(text, origin), parent_folder, chain + (key,))
    return _merge(parent, data)


# keys that replace one another: a file giving one drops its base's others
ALTERNATIVES = {
    "simulation": ({"duration_s", "duration_orbits"},),
    "initial": ({"q_bn", "euler_312_deg"},),
    "sensors.magnetometer": ({"noise_density_nt_per_sqrt_hz", "noise_sigma_nt", "noise_peak_nt"},),
}


def _merge(parent: dict, child: dict, path: str = "") -> dict:
    out = dict(parent)
    for group in ALTERNATIVES.get(path, ()):
        if group & child.keys():
            for key in group - child.keys():
                out.pop(key, None)
    for key, value in child.items():
        both_tables = isinstance(value, dict) and isinstance(out.get(key), dict)
        sub = f"{path}.{key}" if path else key
        out[key] = _merge(out[key], value, sub) if both_tables else value
    return out


def scenario_from_dict(data: dict, folder: Path | None = None) -> Scenario:
    """A Scenario from a table (its ``base`` files found relative to ``folder``)."""
    try:
        return Scenario.model_validate(_resolve_base(data, folder))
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


def to_toml(scenario: Scenario, mark_defaults: bool = False) -> str:
    """The fully resolved scenario as TOML that ``load_scenario`` accepts back unchanged;
    ``mark_defaults`` ends each value that no file or preset gave with ``# default``."""
    data = scenario.model_dump(mode="json", exclude_none=True)
    lines: list[str] = []
    _write_table(data, [], lines, defaulted_paths(scenario) if mark_defaults else set())
    return "\n".join(lines).strip() + "\n"


def defaulted_paths(model: BaseModel, prefix: str = "") -> set[str]:
    """Dotted paths of the values that took the schema's default (set by no file or preset)."""
    out = set()
    for name in type(model).model_fields:
        path = f"{prefix}{name}"
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            out |= defaulted_paths(value, path + ".")
        elif name not in model.model_fields_set:
            out.add(path)
    return out


def _write_table(table: dict, prefix: list[str], lines: list[str],
                 defaults: set[str] = frozenset()) -> None:
    if prefix == ["dispersions"]:  # dotted field paths: one inline table each
        if table:
            lines.append("\n[dispersions]")
            lines.extend(f'"{k}" = {_toml_value(v)}' for k, v in table.items())
        return
    scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
    tables = {k: v for k, v in table.items() if isinstance(v, dict)}
    if prefix and scalars:
        lines.append(f"\n[{'.'.join(prefix)}]")
    for k, v in scalars.items():
        mark = "  # default" if ".".join(prefix + [k]) in defaults else ""
        lines.append(f"{k} = {_toml_value(v)}{mark}")
    for k, v in tables.items():
        _write_table(v, prefix + [k], lines, defaults)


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


def realise(scenario: Scenario, seed: int | None = None) -> Scenario:
    """The concrete scenario of run ``seed`` (default ``simulation.seed``): every dispersion
    drawn (see ``adcskit.scenario.dispersions``), the table emptied, the seed recorded."""
    from adcskit.scenario.dispersions import draw_scenario

    seed = scenario.simulation.seed if seed is None else int(seed)
    if not scenario.dispersions and seed == scenario.simulation.seed:
        return scenario  # already concrete (drawn, or nothing to draw)
    data = scenario.model_dump(mode="json", exclude_none=True)
    dispersions = scenario.dispersions
    data["dispersions"] = {}
    try:
        return draw_scenario(data, dispersions, seed, Scenario.model_validate)
    except ValidationError as exc:
        raise ScenarioError("dispersions: " + _one_line(exc)) from None
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
