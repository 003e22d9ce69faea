"""The package's imports point one way: scenario -> ephemeris -> components -> gain synthesis
-> offline design calculators -> loop -> results -> simulate -> tools (analysis, campaigns,
reports, validation) -> tuning -> the design tools' Python face and the cli, with the neutral
modules below them all; no two packages import each other.

Every import counts, at module level or inside a function (an import deferred to dodge a circle
is still a circle), and importing a submodule counts as importing its package's __init__."""

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import adcskit

SRC = Path(adcskit.__file__).parent
LAYERS = [
    {"adcskit._chi_square", "adcskit._linalg", "adcskit._pytree", "adcskit.constants",
     "adcskit.field_models", "adcskit.geometry"},
    {"adcskit.scenario"},
    {"adcskit.ephemeris"},
    {"adcskit.synthesis"},  # gain synthesis, LQR, Floquet: the laws compute default gains
    {"adcskit.calculators"},  # the thesis's offline calculators (sizing, coils, ...): no loop
    {"adcskit.component", "adcskit.controller", "adcskit.dynamics", "adcskit.sensors",
     "adcskit.actuators", "adcskit.disturbances", "adcskit.fsw"},
    {"adcskit.components", "adcskit.loop", "adcskit.build"},
    {"adcskit.results"},
    {"adcskit.simulate", "adcskit.compiled"},  # compiled: its programs, options and locks
    {"adcskit.analysis", "adcskit.campaign", "adcskit.report", "adcskit.validation",
     "adcskit.verify"},
    {"adcskit.tuning"},  # runs batches, verifies and reports: above the other tools
    {"adcskit.design"},  # `adcskit design`'s functions from Python: the layers below, by name
    {"adcskit._cli", "adcskit.cli", "adcskit.design_cli", "adcskit.__main__"},
]


def module_name(path: Path) -> str:
    parts = ("adcskit",) + path.relative_to(SRC).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in SRC.rglob("*.py")}


def layer(mod: str) -> int:
    """The layer of the longest entry of LAYERS that is ``mod`` or a package above it."""
    matches = [(len(g), k) for k, group in enumerate(LAYERS) for g in group
               if mod == g or mod.startswith(g + ".")]
    if not matches:
        raise AssertionError(f"{mod} belongs to no layer of this test: add it")
    return max(matches)[1]


def resolve(name: str, attr: str | None = None) -> str | None:
    """The adcskit module an import statement reaches (a public name of the root resolves to
    the module that defines it)."""
    if name == "adcskit" and attr is not None:
        sub = f"adcskit.{attr}"
        return sub if sub in MODULES else adcskit._PUBLIC.get(attr)
    if attr is not None and f"{name}.{attr}" in MODULES:
        return f"{name}.{attr}"
    return name if name in MODULES else None


def edges() -> dict[str, set[str]]:
    graph = {m: set() for m in MODULES}
    for mod, path in MODULES.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.Import):
                targets = [resolve(a.name) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1]
                                    + ([base] if base else []))
                targets = [resolve(base, a.name) for a in node.names]
            for t in targets:
                if t is None or t == mod:
                    continue
                graph[mod].add(t)
                parent = t.rpartition(".")[0]  # importing a submodule runs its package first
                while parent and parent != "adcskit":
                    if parent != mod and not mod.startswith(parent + "."):
                        graph[mod].add(parent)
                    parent = parent.rpartition(".")[0]
    return graph


def test_no_import_circles():
    graph = edges()
    state: dict[str, int] = {}

    def visit(m, stack):
        state[m] = 1
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                cycle = stack[stack.index(n):] + [n]
                raise AssertionError("import circle: " + " -> ".join(cycle))
            if n not in state:
                visit(n, stack + [n])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])


def top_level(mod: str) -> str:
    """adcskit.X of a module adcskit.X or adcskit.X.Y..."""
    return ".".join(mod.split(".")[:2])


def test_no_two_packages_import_each_other():
    """The graph collapsed to the top-level subpackages and modules (adcskit.X) has no pair
    A -> B -> A: a package that imports another (in any of its modules, at any depth) is not
    imported back by it."""
    by_package: dict[str, set[str]] = {}
    for mod, targets in edges().items():
        for n in targets:
            a, b = top_level(mod), top_level(n)
            if a != b and "adcskit" not in (a, b):
                by_package.setdefault(a, set()).add(b)
    both = sorted(f"{a} <-> {b}" for a, targets in by_package.items() for b in targets
                  if a < b and a in by_package.get(b, ()))
    assert not both, "\n".join(both)


def test_imports_point_one_way():
    wrong = [f"{m} imports {n}" for m, targets in edges().items() for n in targets
             if n != "adcskit" and m != "adcskit" and layer(n) > layer(m)]
    assert not wrong, "\n".join(sorted(wrong))


def test_import_adcskit_does_not_import_jax():
    code = "import sys, adcskit; print('jax' in sys.modules, sorted(dir(adcskit)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.startswith("False")
    for name in adcskit.__all__:
        assert name in out


def test_every_public_name_resolves():
    for name in adcskit.__all__:
        assert getattr(adcskit, name) is not None
    assert importlib.import_module("adcskit.simulate").run is adcskit.run


def test_the_loop_runs_on_one_xla_thread_unless_the_caller_chose():
    """XLA's CPU client takes its pool size from PJRT_NPROC (or NPROC) when it starts: one
    thread after ``import adcskit``, the caller's number when either variable is set."""
    import os

    code = ("import os, adcskit, adcskit.simulate, jax.numpy as jnp; jnp.ones(2) + 1; "
            "names = [open(f'/proc/self/task/{t}/comm').read() for t in os.listdir("
            "'/proc/self/task')] if os.path.isdir('/proc/self/task') else []; "
            "print(os.environ.get('PJRT_NPROC'), sum('XLAEigen' in n for n in names))")
    env = {k: v for k, v in os.environ.items() if k not in ("PJRT_NPROC", "NPROC")}

    def run(**extra):
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              check=True, env={**env, **extra}).stdout.split()

    ours, theirs, nproc = run(), run(PJRT_NPROC="3"), run(NPROC="2")
    assert ours[0] == "1" and theirs[0] == "3" and nproc[0] == "None"
    if sys.platform.startswith("linux"):  # the pool's threads
        assert (ours[1], theirs[1], nproc[1]) == ("1", "3", "2")
