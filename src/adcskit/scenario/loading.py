"""Load scenarios from preset names or TOML files; write them back as TOML.

A scenario may start from a preset or another file: ``base = "compass1-lqr-reduced-yaw"`` or
``base = "cube3u.toml"`` (relative to the file that names it) takes that scenario (itself
resolved the same way) and the file's tables replace its values key by key.

Every failure becomes a ``ScenarioError`` whose message is one line naming the field, the
value and what was expected. What could make the loading itself wait or work without end is
refused first: a file that is not a regular file (a FIFO, a device), one over MAX_FILE_BYTES,
keys, nesting and arrays past the bounds below (before the text is parsed), a chain of more
than MAX_BASE_CHAIN bases.
"""

import os
import re
import stat
import tomllib
from importlib import resources
from pathlib import Path
from typing import BinaryIO

from pydantic import BaseModel, ValidationError

from adcskit.scenario.common import ScenarioError, echo, one_line
from adcskit.scenario.schema import Scenario

MAX_FILE_BYTES = 1 << 20  # a scenario file is a few kB; larger is not a scenario
# Bounds checked in the text before it is parsed, each far above any scenario, so that no file
# under MAX_FILE_BYTES makes tomllib work for seconds:
MAX_KEY_PARTS = 16  # the schema's deepest key has 4 parts; tomllib's time grows with the
# square of a key's parts (a 100,000-part key: minutes)
MAX_NESTING = 16  # a scenario nests arrays and inline tables at most 4 deep (a matrix in a
# table in a list); tomllib recurses once a level
MAX_ARRAY_ITEMS = 10_000  # the longest arrays of a scenario (facets, commands) have tens of
# items; a 145,000-item array took seconds to parse and to refuse
MAX_BASE_CHAIN = 32  # bases below a scenario (a preset on a file on a file: 3)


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
        with open_regular(path) as f:
            raw = f.read(max_bytes + 1)
    except OSError as exc:
        raise ScenarioError(f"{what} {str(path)!r}: {exc.strerror}; expected {expected}") \
            from None
    if len(raw) > max_bytes:
        raise ScenarioError(f"{what} {str(path)!r}: larger than {max_bytes} bytes; expected "
                            f"{expected}")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ScenarioError(f"{what} {str(path)!r}: not UTF-8 text; expected "
                            f"{expected}") from None


_IRREGULAR = {stat.S_ISDIR: "a folder", stat.S_ISFIFO: "a FIFO", stat.S_ISSOCK: "a socket",
              stat.S_ISCHR: "a character device", stat.S_ISBLK: "a block device"}


def open_regular(path: "str | Path") -> BinaryIO:
    """``path`` opened for reading in binary; an OSError whose ``strerror`` says what it is
    if it is not a regular file (a FIFO would wait for a writer, a device never end). Checked
    before the file is opened, and again on the open file (opened without waiting), in case it
    was replaced between."""
    def refuse_irregular(mode: int) -> None:
        for is_kind, kind in _IRREGULAR.items():
            if is_kind(mode):
                raise OSError(0, f"{kind}, not a regular file")

    refuse_irregular(os.stat(path).st_mode)
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    f = os.fdopen(fd, "rb")
    try:
        refuse_irregular(os.fstat(fd).st_mode)
    except OSError:
        f.close()
        raise
    return f


_BARE = r"[A-Za-z0-9_-]+"
_QUOTED = r'"(?:[^"\\\n]|\\.)*"?|\'[^\'\n]*\'?'  # unterminated: to the line's end
_KEY_PART = re.compile(f"{_BARE}|{_QUOTED}")
_TOKENS = re.compile(  # the tokens that the bounds count; multi-line strings and comments skipped
    r'"""(?:[^\\]|\\.)*?(?:"{3,5}|\Z)|\'\'\'.*?(?:\'{3,5}|\Z)|#[^\n]*'
    rf"|(?P<key>(?:{_BARE}|{_QUOTED})(?:[ \t]*\.[ \t]*(?:{_BARE}|{_QUOTED}))*)"
    r"|(?P<open>[\[{])|(?P<close>[\]}])|(?P<comma>,)", re.S)


def check_toml_bounds(text: str, origin: str) -> None:
    """Refuse, before parsing, a key of more than MAX_KEY_PARTS parts, arrays and inline
    tables nested more than MAX_NESTING deep or with more than MAX_ARRAY_ITEMS items (a key
    token also matches values and quoted strings: a dot inside a string or a number is no
    part)."""
    def refuse(match, problem: str, limit: int):
        line = text.count("\n", 0, match.start()) + 1
        raise ScenarioError(f"{origin}: line {line}: {problem}; expected at most {limit}")

    open_items: list[list] = []  # [opening token, items so far] of each open bracket
    for match in _TOKENS.finditer(text):
        kind = match.lastgroup
        if kind == "key":
            key = match.group()
            if key.count(".") >= MAX_KEY_PARTS and \
                    (parts := len(_KEY_PART.findall(key))) > MAX_KEY_PARTS:
                refuse(match, f"key {echo(key)} has {parts} parts", MAX_KEY_PARTS)
        elif kind == "open":
            open_items.append([match, 1])
            if len(open_items) > MAX_NESTING:
                refuse(match, f"arrays or tables nested more than {MAX_NESTING} deep",
                       MAX_NESTING)
        elif kind == "close" and open_items:
            open_items.pop()
        elif kind == "comma" and open_items:
            opening = open_items[-1]
            opening[1] += 1
            if opening[1] > MAX_ARRAY_ITEMS:
                what = "an array" if opening[0].group() == "[" else "an inline table"
                refuse(opening[0], f"{what} of more than {MAX_ARRAY_ITEMS} items",
                       MAX_ARRAY_ITEMS)


def scenario_files(source: "str | Path") -> list[Path]:
    """The TOML files a scenario is read from: ``source`` (a file, not a preset) and the files
    its ``base`` keys name in turn (relative to the file that names each; a preset ends the
    chain), resolved: what ``adcskit run --watch`` watches. A file that cannot be read or
    parsed ends the chain too (loading the scenario says why)."""
    files = [Path(source).resolve()]
    while len(files) <= MAX_BASE_CHAIN:
        try:
            base = _parse(read_text_file(files[-1], "scenario file"), str(files[-1])).get("base")
        except ScenarioError:
            break
        if not (isinstance(base, str) and base.endswith(".toml")):
            break
        path = (files[-1].parent / base).resolve()
        if path in files:  # a cycle: loading refuses it
            break
        files.append(path)
    return files


def _parse(text: str, origin: str) -> dict:
    check_toml_bounds(text, origin)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{origin}: invalid TOML: {str(exc).splitlines()[0]}") from None


def _resolve_base(data: dict, folder: Path | None = None, chain: tuple[str, ...] = ()) -> dict:
    """``data`` laid over the preset or file its ``base`` key names (recursively); a file is
    found relative to ``folder``, the folder of the file that names it."""
    data = _anchored(data, folder)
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
        if not path.exists():
            raise ScenarioError(f"base = {base!r}: No such file ({path}); expected a TOML "
                                "file relative to the file that names it")
        text = read_text_file(path, f"base = {base!r}:")
    else:
        raise ScenarioError(f"base = {base!r}: unknown preset; expected a TOML file or one "
                            "of: " + ", ".join(preset_names()))
    if key in chain:
        raise ScenarioError(f"base = {base!r}: scenarios name each other in a cycle "
                            + " -> ".join(chain + (key,)))
    if len(chain) == MAX_BASE_CHAIN:
        raise ScenarioError(f"base = {base!r}: a chain of more than {MAX_BASE_CHAIN} bases; "
                            f"expected at most {MAX_BASE_CHAIN} (named in {chain[-1]})")
    parent = _resolve_base(_parse(text, origin), parent_folder, chain + (key,))
    return _merge(parent, data)


#: paths of files a scenario names, found relative to the file that names them
FILE_PATHS = (("fsw", "external", "library"),)


def _anchored(data: dict, folder: Path | None) -> dict:
    """``data`` with each file of ``FILE_PATHS`` it names made absolute from ``folder`` (the
    folder of its file; none: as given, from the current folder)."""
    for path in FILE_PATHS:
        *tables, key = path
        table = data
        for name in tables:
            table = table.get(name) if isinstance(table, dict) else None
        value = table.get(key) if isinstance(table, dict) else None
        if folder is None or not isinstance(value, str) or Path(value).is_absolute():
            continue
        data = _merge(data, _nested(path, str((folder / value).resolve())))
    return data


def _nested(path: tuple, value) -> dict:
    return {path[0]: _nested(path[1:], value)} if len(path) > 1 else {path[0]: value}


# keys that replace one another: a file giving one drops its base's others
ALTERNATIVES = {
    "simulation": ({"duration_s", "duration_orbits"},),
    "initial": ({"q_bn", "euler_312_deg"},),
    "sensors.magnetometer": ({"noise_density_nt_per_sqrt_hz", "noise_sigma_nt", "noise_peak_nt"},),
    "fsw.lqr": ({"gains", "weight_q"}, {"gains", "weight_k1"}, {"gains", "weight_k2"}),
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
    listed = {k: v for k, v in table.items() if k in ARRAYS_OF_TABLES and not prefix}
    scalars = {k: v for k, v in table.items() if not isinstance(v, dict) and k not in listed}
    tables = {k: v for k, v in table.items() if isinstance(v, dict)}
    if prefix and scalars:
        lines.append(f"\n[{'.'.join(prefix)}]")
    for k, v in scalars.items():
        mark = "  # default" if ".".join(prefix + [k]) in defaults else ""
        lines.append(f"{k} = {_toml_value(v)}{mark}")
    for k, v in tables.items():
        _write_table(v, prefix + [k], lines, defaults)
    for k, entries in listed.items():  # [[requirements]]: one block each, at the end
        for entry in entries:
            lines.append(f"\n[[{k}]]")
            lines.extend(f"{key} = {_toml_value(x)}" for key, x in entry.items())


#: the top-level lists written as arrays of tables
ARRAYS_OF_TABLES = ("requirements",)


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
