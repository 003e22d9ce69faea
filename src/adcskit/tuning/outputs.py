"""What ``adcskit design tune`` leaves: the tuned scenario (``base =`` the original plus the
changed keys), the history (JSON and a plot), the re-verification on fresh seeds and the
report (HTML), each written atomically."""

import json
import os
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from adcskit.report.html import table_html, write_report
from adcskit.results.dataset import atomic_path, write_json
from adcskit.scenario import preset_names, to_toml
from adcskit.scenario.loading import scenario_from_dict
from adcskit.tuning.objectives import satisfied
from adcskit.tuning.sensitivity import batch_logs, with_values
from adcskit.tuning.stability import pd_stability

SURROGATES = {
    "wheel torque and speed, coil dipole, slew rate limit (saturations)":
        "none: continuous, their derivative exact almost everywhere (Suh et al. 2022)",
    "settling-time, detumble-time (threshold)":
        "crossing interpolated between samples: continuous, exact derivative of the "
        "interpolant",
    "peaks and the worst run (max)":
        "hard maximum forward; softmax derivative, temperature annealed x0.7 a step from 0.05",
    "ape, ake (order statistics of the error)":
        "none: continuous, the derivative that of the sample the quantile is",
    "gain-margin (design metric)": "central differences in ln p (numpy, no loop run)",
    "mode switches, dumping hysteresis (discontinuities)":
        "none: the derivative misses the switch instants; guarded by the finite-difference "
        "check and the per-run gradient spread (Metz et al. 2021), derivative-free steps "
        "beyond them",
}


def base_reference(source, folder: Path) -> str | None:
    """How a file in ``folder`` names ``source`` as its ``base`` (None: a Scenario object)."""
    if isinstance(source, str) and source in preset_names():
        return source
    if isinstance(source, str | Path) and str(source).endswith(".toml"):
        return os.path.relpath(Path(source).resolve(), Path(folder).resolve())
    return None


def tuned_toml(result, source, folder: Path) -> str:
    """The tuned scenario: ``base =`` the original and the tuned keys (the whole resolved
    scenario with them where the original was a Scenario object)."""
    base = base_reference(source, folder)
    head = ["# Tuned by adcskit design tune: " + ", ".join(
        f"{k} {result.start[k]!r} -> {v!r}" for k, v in result.tuned.items()),
        f"# objective {result.problem.objective}, constraints {result.problem.constraints}, "
        f"statistic {result.problem.statistic}, runs {len(result.problem.seeds)}"]
    if base is None:
        return "\n".join(head) + "\n" + to_toml(result.scenario)
    tables: dict[str, list[str]] = {}
    for key, value in result.tuned.items():
        table, _, name = key.rpartition(".")
        tables.setdefault(table, []).append(f"{name} = {value!r}")
    lines = [*head, f"base = {json.dumps(base)}",
             f"name = {json.dumps(result.problem.base.name + '-tuned')}"]
    lines += tables.pop("", [])
    for table, rows in tables.items():
        lines += ["", f"[{table}]", *rows]
    return "\n".join(lines) + "\n"


def _with_seed(scenario, seed: int):
    data = scenario.model_dump(mode="json", exclude_none=True)
    data["simulation"]["seed"] = int(seed)
    return scenario_from_dict(data)


def reverify(result, runs: int | None = None, out: Path | None = None) -> dict:
    """Start against tuned on ``runs`` (default twice the tuning's) fresh runs, seeds after
    the tuning's, with the hard metrics (temperature 0); the scenario's requirements by
    ``adcskit verify`` on campaigns of those seeds (with ``out``); the linear stability check
    of the pointing PD where there is one."""
    pr = result.problem
    n = runs or 2 * len(pr.seeds)
    first = pr.seeds[-1] + 1
    seeds = tuple(range(first, first + n))
    record = {"seeds": [seeds[0], seeds[-1]], "runs": n, "cases": {}}
    for label, values in (("start", result.start), ("tuned", result.tuned)):
        sc = with_values(pr.base, values)
        logs = batch_logs(sc, seeds)
        f, f_runs, g = pr.terms({k: jnp.asarray(logs[k], float) for k in pr.signals()}, 0.0)
        g = pr.merged([float(x) for x in g], pr.design_values(values))
        case = {"values": values, "objective": float(f),
                "objective_runs": np.asarray(f_runs).tolist(),
                "constraints": {name: {"value": x, "operator": op, "bound": b,
                                       "pass": satisfied(op, x, b)}
                                for (name, op, b), x in zip(pr.constraints, g, strict=True)},
                "stability": pd_stability(sc)}
        if sc.requirements and out is not None:
            from adcskit.verify import verify

            folder = Path(out) / f"verification-{label}"
            folder.mkdir(parents=True, exist_ok=True)
            with atomic_path(folder / "scenario.toml") as tmp:  # the fresh seeds' scenario
                tmp.write_text(to_toml(_with_seed(sc, first)), encoding="utf-8")
            rec = verify(str(folder / "scenario.toml"), folder, runs=n)
            case["requirements"] = [{"id": r["id"], "value": r["value"], "unit": r["unit"],
                                     "bound": r["bound"], "pass": r["pass"]}
                                    for r in rec["requirements"]]
        record["cases"][label] = case
    return record


def plot_history(result, path: Path) -> None:
    """Merit and objective, constraints against their bounds, gradient norm: per iteration."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h = result.history
    ev = [r["evaluations"] for r in h]
    fig, axes = plt.subplots(3, 1, figsize=(7, 7.5), sharex=True)
    axes[0].plot(ev, [r["merit"] for r in h], "o-", label="merit M")
    axes[0].plot(ev, [r["objective"] / h[0]["objective"] for r in h], "s--",
                 label="objective / start")
    acc = [r for r in h if r["accepted"]]
    axes[0].plot([r["evaluations"] for r in acc], [r["merit"] for r in acc], "k.",
                 label="accepted")
    axes[0].set_yscale("log")
    axes[0].set_ylabel("merit, objective ratio")
    axes[0].legend(fontsize=8)
    for name, _, bound in result.problem.constraints:
        line, = axes[1].plot(ev, [r["constraints"][name] for r in h], "o-", label=name)
        axes[1].axhline(bound, color=line.get_color(), ls=":", label=f"bound {bound:g}")
    if result.problem.constraints:
        axes[1].legend(fontsize=8)
    axes[1].set_ylabel("constraint (worst run)")
    g = [r["gradient_norm"] for r in h]
    if np.all(np.isfinite(g)) and np.all(np.asarray(g) > 0):
        axes[2].plot(ev, g, "o-")
        if max(g) > 10 * min(g):  # a log axis labels less than a decade with stray ticks
            axes[2].set_yscale("log")
    axes[2].set_ylabel("|dM/du|")
    axes[2].set_xlabel("loop evaluations of the batch")
    axes[0].set_title(f"{result.problem.base.name}: {result.method}, "
                      f"{len(result.problem.seeds)} runs")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)


def history_json(result, verification: dict | None) -> dict:
    pr = result.problem
    return {"scenario": pr.base.name, "method": result.method, "parameters": list(pr.keys),
            "objective": [{"weight": w, "metric": n} for w, n in pr.objective],
            "statistic": pr.statistic,
            "constraints": [{"metric": n, "operator": op, "bound": b}
                            for n, op, b in pr.constraints],
            "seeds": list(pr.seeds), "start": result.start, "tuned": result.tuned,
            "evaluations": result.evaluations, "final": result.record,
            "gradient_check": result.gradient_check, "switches": result.switches,
            "surrogates": SURROGATES, "history": result.history,
            "verification": verification}


def _case_rows(verification: dict) -> list[list[str]]:
    rows = []
    start, tuned = verification["cases"]["start"], verification["cases"]["tuned"]
    rows.append(["objective", f"{start['objective']:.6g}", f"{tuned['objective']:.6g}", ""])
    for name in start["constraints"]:
        s, t = start["constraints"][name], tuned["constraints"][name]
        rows.append([f"{name} (worst run)", f"{s['value']:.6g}", f"{t['value']:.6g}",
                     f"{s['operator']} {s['bound']:g}: {'pass' if t['pass'] else 'FAIL'}"])
    for rs, rt in zip(start.get("requirements", []), tuned.get("requirements", []),
                      strict=True):
        rows.append([f"requirement {rs['id']} [{rs['unit']}]", f"{rs['value']:.6g}",
                     f"{rt['value']:.6g}",
                     f"<= {rt['bound']:g}: {'pass' if rt['pass'] else 'FAIL'}"])
    def pd(st):
        return "; ".join(f"{a['axis']} {a['spectral_radius']:.5f} / {a['gain_margin']:.3g}"
                         for a in st["axes"])
    if start["stability"] is not None and tuned["stability"] is not None:
        rows.append(["sampled PD: spectral radius / gain margin per axis",
                     pd(start["stability"]), pd(tuned["stability"]),
                     "stable" if tuned["stability"]["stable"] else "UNSTABLE"])
    return rows


def write_outputs(result, source, out, verify_runs: int | None = None,
                  verify: bool = True) -> dict:
    """tuned.toml, history.json, history.png and report.html in ``out``; returns the
    history record."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    verification = reverify(result, verify_runs, out) if verify else None
    toml = tuned_toml(result, source, out)
    with atomic_path(out / "tuned.toml") as tmp:
        tmp.write_text(toml, encoding="utf-8")
    record = history_json(result, verification)
    write_json(record, out / "history.json")
    plot_history(result, out / "history.png")
    pr = result.problem
    sections = [("Parameters", table_html(["key", "start", "tuned"], [
        [k, f"{result.start[k]:.6g}", f"{result.tuned[k]:.6g}"] for k in pr.keys]))]
    if result.gradient_check:
        c = result.gradient_check
        sections.append(("Gradient check (central finite differences)", table_html(
            ["runs", "dM/du (forward AD)", "finite differences", "relative difference"],
            [[str(c["runs"]), ", ".join(f"{x:.6g}" for x in c["gradient"]),
              ", ".join(f"{x:.6g}" for x in c["finite_difference"]),
              f"{c['relative_difference']:.3g}"]])))
    if result.switches:
        sections.append(("Switches", table_html(["iteration", "reason"], [
            [str(s["iteration"]), s["reason"]] for s in result.switches])))
    sections.append(("Surrogates", table_html(["nonlinearity", "derivative"],
                                              [[k, v] for k, v in SURROGATES.items()])))
    if verification is not None:
        sections.append((f"Start against tuned on {verification['runs']} fresh runs (seeds "
                         f"{verification['seeds'][0]}-{verification['seeds'][1]}, no "
                         "surrogates)", table_html(["", "start", "tuned", "check"],
                                                   _case_rows(verification))))
    write_report(out / "report.html", toml, {"evaluations": result.evaluations,
                                              **result.record},
                 [out / "history.png"], f"Tuning: {pr.base.name}",
                 f"{result.method}: {', '.join(pr.keys)}", sections=sections)
    return record
