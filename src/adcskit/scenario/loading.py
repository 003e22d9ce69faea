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

from adcskit.scenario.common import ScenarioError, one_line
from adcskit.scenario.schema import Scenario

MAX_FILE_BYTES = 1 << 20  # a scenario file is a few kB; larger is not a scenario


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
        text = read_text_file(path, "scenario file")
        origin, folder = text_source, path.resolve().parent
    else:
        raise ScenarioError(
            f"scenario {text_source!r}: unknown preset; expected a TOML file or one of: "
            + ", ".join(preset_names())
        )
    return scenario_from_dict(_parse(text, origin), folder)


def read_text_file(path: Path, what: str, max_bytes: int = MAX_FILE_BYTES,
                   expected: str = "a TOML scenario of a few kB") -> str:
    """The UTF-8 text of ``path``, at most ``max_bytes`` read; a ScenarioError otherwise."""
    try:
        with open(path, "rb") as f:
            raw = f.read(max_bytes + 1)
    except OSError as exc:
        raise ScenarioError(f"{what} {str(path)!r}: {exc.strerror}") from None
    if len(raw) > max_bytes:
        raise ScenarioError(f"{what} {str(path)!r}: larger than {max_bytes} bytes; expected "
                            f"{expected}")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ScenarioError(f"{what} {str(path)!r}: not UTF-8 text; expected "
                            f"{expected}") from None


def _parse(text: str, origin: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{origin}: invalid TOML: {str(exc).splitlines()[0]}") from None
    except RecursionError:
        raise ScenarioError(f"{origin}: arrays or tables nested too deeply; expected at most "
                            "a 3x6 matrix") from None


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
        if not path.is_file():
            raise ScenarioError(f"base = {base!r}: No such file ({path}); expected a TOML "
                                "file relative to the file that names it")
        text = read_text_file(path, f"base = {base!r}:")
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
        raise ScenarioError(one_line(exc, Scenario)) from None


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

    sim = scenario.simulation
    try:
        seed = sim.seed if seed is None else type(sim).model_validate(
            {**sim.model_dump(), "seed": seed}).seed
    except ValidationError as exc:
        raise ScenarioError(one_line(exc, prefix="simulation")) from None
    if not scenario.dispersions and seed == scenario.simulation.seed:
        return scenario  # already concrete (drawn, or nothing to draw)
    data = scenario.model_dump(mode="json", exclude_none=True)
    dispersions = scenario.dispersions
    data["dispersions"] = {}
    try:
        return draw_scenario(data, dispersions, seed, Scenario.model_validate)
    except ValidationError as exc:
        raise ScenarioError("dispersions: " + one_line(exc, Scenario)) from None
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
