"""Gains tuned by gradient through the closed loop over a dispersed batch.

The problem: scenario numbers p (``--param``), a batch of N runs drawn by the scenario's
``[dispersions]`` from the seeds s0 .. s0 + N - 1, an objective f(p) (a statistic over the
runs of a metric, ``adcskit.tuning.objectives``) and constraints g_j(p) <= b_j or
g_j(p) >= b_j (the worst run's metric, or a design metric such as the sampled PD's gain
margin). The tuner minimises the merit

    M(p) = f(p) / f(p0) + mu sum_j max(0, s_j (g_j(p) / b_j - 1))^2,    mu = 100,

s_j = +1 for an upper bound, -1 for a lower one (a quadratic exterior penalty, Nocedal &
Wright, Numerical Optimization, 2nd ed., §17.1: the bound may be crossed by O(1/mu)) in
log-parameters u_i = ln(p_i / p0_i) (scale-free, the sign of p kept), by normalised gradient
steps in a trust region: u+ = u - r dM/du / |dM/du|, accepted if M falls (r grows by 1.5,
at most 1), else refused (r shrinks by 0.4); it stops after ``iterations`` steps or when r
falls below 1e-3. Each evaluation is one pass of the batch with its tangents
(``adcskit.tuning.sensitivity``: forward-mode derivatives through the loop).

Gradients that mean something. The forward run keeps every hard nonlinearity. Its
saturations (wheel torque and speed, coil dipole, the slew's rate limit) are continuous and
piecewise smooth: their derivative, zero where saturated, is exact almost everywhere and the
batch mean's gradient is unbiased (Suh, Simchowitz, Zhang & Tedrake 2022, "Do differentiable
simulators give better policy gradients?", ICML: the bias of first-order estimates comes from
discontinuities, not from kinks). Its discontinuities are the metrics' thresholds and the
peaks (surrogates in ``adcskit.tuning.objectives``: the interpolated crossing, exact; the
softmax derivative of a maximum, temperature tau annealed by 0.7 a step from 0.05), and the
flight software's mode switches and hysteresis (``fsw.sequence``, dumping on/off), whose
instants the derivative does not see. Two checks stand guard before the gradient is trusted:

- at the start, the gradient against central finite differences of M (step 1e-3 in u, 2P
  more evaluations): their relative difference |g_AD - g_FD| / |g_FD| is reported, and above
  ``FD_TOLERANCE`` the tuner takes derivative-free steps instead;
- at every evaluation, the spread of the per-run gradients: chaotic or exploding unrolls
  show as per-run derivatives orders of magnitude apart or not finite (Metz, Freeman,
  Schoenholz & Kachman 2021, "Gradients are not all you need", arXiv:2111.05803, whose
  variance grows with the horizon); beyond ``SPREAD_LIMIT`` the tuner switches to
  derivative-free steps for the rest of the run and records why.

A derivative-free step replaces dM/du by central differences of M at 5 % (2P evaluations, a
smoothed gradient over the batch). Every switch is in the history.
"""

import math
import time
from dataclasses import dataclass, field

import jax
import jax.numpy as jnp
import numpy as np

from adcskit.scenario import Scenario, load_scenario
from adcskit.tuning.objectives import (
    DESIGN_METRICS,
    METRICS,
    Settings,
    parse_constraint,
    parse_objective,
    parse_statistic,
    peak,
    requirement_window,
    run_metric,
    statistic,
    window_inputs,
)
from adcskit.tuning.sensitivity import (
    TuneError,
    batch_logs,
    batch_sensitivities,
    scenario_value,
    with_values,
)

PENALTY = 100.0  # mu
TAU_START, TAU_DECAY = 0.05, 0.7
RADIUS_START, RADIUS_MAX, RADIUS_MIN = 0.3, 1.0, 1e-3
FD_CHECK_STEP, FD_STEP = 1e-3, 0.05
FD_TOLERANCE = 0.2  # relative difference of AD against finite differences
SPREAD_LIMIT = 1e3  # largest per-run gradient over the median one


@dataclass
class Problem:
    """What is tuned, over which runs, for what."""

    base: Scenario
    keys: tuple
    objective: tuple  # ((weight, metric), ...)
    constraints: tuple  # ((metric, "<=" or ">=", bound), ...)
    statistic: str
    seeds: tuple
    settings: Settings
    start: dict = field(default_factory=dict)  # key -> p0

    def signals(self) -> tuple:
        names = [n for _, n in self.objective] + [n for n, _, _ in self.run_constraints()]
        windows = [w for w in (self.settings.ape, self.settings.ake) if w is not None]
        extra = {s for w in windows for s in window_inputs(w)}
        return tuple(sorted({s for n in names for s in METRICS[n].signals} | extra))

    def run_constraints(self) -> tuple:
        return tuple(c for c in self.constraints if c[0] not in DESIGN_METRICS)

    def design_values(self, values: dict) -> dict:
        """The design metrics the constraints name, at ``values`` (numpy)."""
        names = {c[0] for c in self.constraints if c[0] in DESIGN_METRICS}
        return {n: design_metric(n, with_values(self.base, values)) for n in names}

    def merged(self, run_values, design: dict) -> tuple:
        """The constraints' values in their order, from the run ones and the design ones."""
        runs = iter(run_values)
        return tuple(design[n] if n in DESIGN_METRICS else next(runs)
                     for n, _, _ in self.constraints)

    def values(self, u) -> dict:
        return {k: self.start[k] * math.exp(float(x)) for k, x in zip(self.keys, u, strict=True)}

    def terms(self, logs: dict, tau):
        """(objective, per-run objective (run,), constraints (worst run) tuple): traceable."""
        def per_run(name):
            return jax.vmap(lambda log: run_metric(name, log, self.settings, tau))(logs)
        bounded = self.run_constraints()
        runs = {n: per_run(n) for n in {n for _, n in self.objective} | {
            n for n, _, _ in bounded}}
        f = sum(w * statistic(runs[n], self.statistic, tau) for w, n in self.objective)
        f_runs = sum(w * runs[n] for w, n in self.objective)
        worst = {"<=": lambda x: peak(x, tau), ">=": lambda x: -peak(-x, tau)}
        return f, f_runs, tuple(worst[op](runs[n]) for n, op, _ in bounded)


def design_metric(name: str, scenario) -> float:
    """A design metric (``objectives.DESIGN_METRICS``) of ``scenario``."""
    from adcskit.tuning.stability import pd_stability

    st = pd_stability(scenario)
    if st is None:
        raise TuneError(f"--constraint {name}: {scenario.name} has no pointing PD "
                        "([fsw.pointing] with a pointing or sequence controller); expected "
                        "a scenario whose sampled PD the stability check covers")
    return min(a["gain_margin"] for a in st["axes"])


@dataclass
class Evaluation:
    values: dict
    objective: float
    constraints: tuple
    objective_runs: np.ndarray
    gradient: np.ndarray | None = None  # dM/du (P,)
    gradient_runs: np.ndarray | None = None  # d f_run / du (run, P)
    merit: float = float("nan")


class Tuner:
    """The evaluations of one problem, counted (``evaluations``: passes of the batch)."""

    def __init__(self, problem: Problem):
        self.problem = problem
        self.evaluations = 0
        self.f0 = None

    def merit(self, f, g):
        """(M, the penalised excesses, s_j / b_j) of the module docstring."""
        cs = self.problem.constraints
        b = np.array([bound for _, _, bound in cs])
        sign = np.array([1.0 if op == "<=" else -1.0 for _, op, _ in cs])
        excess = np.maximum(0.0, sign * (np.asarray(g) / b - 1.0)) if len(b) else np.zeros(0)
        m = f / self.f0 + PENALTY * float(np.sum(excess**2))
        return (m if math.isfinite(m) else math.inf), excess, sign / b  # diverged: inf

    def evaluate(self, u, tau: float, gradient: bool) -> Evaluation:
        pr = self.problem
        values = pr.values(u)
        sc = with_values(pr.base, values)
        self.evaluations += 1
        if gradient:
            logs, tangents = batch_sensitivities(sc, pr.seeds, pr.keys)
        else:
            logs, tangents = batch_logs(sc, pr.seeds), None
        missing = [k for k in pr.signals() if k not in logs]
        if missing:
            raise TuneError(f"--objective/--constraint: {pr.base.name} logs no {missing[0]}; "
                            "expected metrics of what the scenario logs (settling-time and "
                            "ise need a pointing or LQR controller, peak-wheel-speed wheels)")
        sel = {k: jnp.asarray(logs[k], float) for k in pr.signals()}
        f, f_runs, g_runs = pr.terms(sel, tau)
        g = pr.merged([float(x) for x in g_runs], pr.design_values(values))
        if self.f0 is None:
            self.f0 = float(f) if float(f) != 0 else 1.0
        m, excess, slope = self.merit(float(f), g)
        ev = Evaluation(values, float(f), tuple(float(x) for x in g), np.asarray(f_runs),
                        merit=m)
        if gradient:
            dm, druns = [], []
            for i, key in enumerate(pr.keys):
                dlogs = {k: jnp.asarray(tangents[key][k]) if k in tangents[key] else
                         jnp.zeros_like(sel[k]) for k in sel}  # integer signals: flags
                _, (df, df_runs, dg) = jax.jvp(lambda lg: pr.terms(lg, tau), (sel,), (dlogs,))
                scale = values[key]  # d/du = p d/dp
                dg = np.asarray(pr.merged([float(x) for x in dg],
                                          self.design_slope(u, i)), float) / scale
                dmdp = float(df) / self.f0 + PENALTY * float(np.sum(2 * excess * slope * dg))
                dm.append(dmdp * scale)
                druns.append(np.asarray(df_runs) * scale)
            ev.gradient, ev.gradient_runs = np.array(dm), np.stack(druns, 1)
        return ev

    def design_slope(self, u, i: int, h: float = 1e-4) -> dict:
        """d/du_i of the design metrics, central differences (numpy, no loop run)."""
        e = np.zeros(len(u))
        e[i] = h
        plus = self.problem.design_values(self.problem.values(u + e))
        minus = self.problem.design_values(self.problem.values(u - e))
        return {n: (plus[n] - minus[n]) / (2 * h) for n in plus}

    def finite_difference(self, u, h: float, tau: float) -> np.ndarray:
        """Central differences of M in u (2P evaluations without tangents)."""
        g = []
        for i in range(len(u)):
            e = np.zeros(len(u))
            e[i] = h
            plus = self.evaluate(u + e, tau, False).merit
            minus = self.evaluate(u - e, tau, False).merit
            g.append((plus - minus) / (2 * h))
        return np.array(g)


def spread(gradient_runs: np.ndarray) -> float:
    """The largest per-run gradient norm over the median one (inf if one is not finite)."""
    norms = np.linalg.norm(gradient_runs, axis=1)
    if not np.all(np.isfinite(norms)):
        return float("inf")
    median = float(np.median(norms))
    return float(np.max(norms) / median) if median > 0 else (0.0 if np.max(norms) == 0
                                                             else float("inf"))


@dataclass
class TuneResult:
    """The tuned scenario, its values, the history and the checks (``tune``)."""

    scenario: Scenario
    start: dict
    tuned: dict
    history: list
    gradient_check: dict
    switches: list
    problem: Problem
    evaluations: int
    method: str
    record: dict = field(default_factory=dict)


def make_problem(scenario, params, objective="settling-time", constraints=(), runs=4,
                 statistic_="mean", settle_deg=1.0, method="gradient",
                 iterations=10) -> Problem:
    """The problem of ``tune`` (its input checked: one-line ``TuneError`` messages)."""
    if method not in ("gradient", "nelder-mead"):
        raise TuneError(f"--method {method!r}: expected gradient or nelder-mead")
    if not (isinstance(iterations, int) and 1 <= iterations <= 1000):
        raise TuneError(f"--iterations {iterations}: expected an integer from 1 to 1000")
    base = load_scenario(scenario)
    if not params:
        raise TuneError("--param: none given; expected one or more scenario keys such as "
                        "fsw.pointing.natural_frequency_rad_s")
    if len(set(params)) != len(params):
        raise TuneError(f"--param {list(params)}: a key given twice; expected distinct keys")
    start = {k: scenario_value(base, k) for k in params}
    for k, v in start.items():
        if v == 0.0:
            raise TuneError(f"--param {k} = 0: the tuner scales the start value; expected a "
                            "nonzero start")
    if not (isinstance(runs, int) and 1 <= runs <= 4096):
        raise TuneError(f"--runs {runs}: expected an integer from 1 to 4096")
    if not (math.isfinite(settle_deg) and settle_deg > 0):
        raise TuneError(f"--settle-deg {settle_deg}: expected a positive angle [deg]")
    seed0 = base.simulation.seed
    terms = parse_objective(objective)
    bounds = tuple(parse_constraint(c) for c in constraints)
    dt = base.simulation.log_interval_s
    used = [n for _, n in terms] + [n for n, _, _ in bounds]
    windows = {n: requirement_window(base, dt, n.upper()) if n in used else None
               for n in ("ape", "ake")}
    problem = Problem(base, tuple(params), terms, bounds, parse_statistic(statistic_),
                      tuple(range(seed0, seed0 + runs)),
                      Settings(dt, settle_deg, base.metrics.detumble_threshold_rad_s,
                               **windows), start)
    problem.design_values(start)  # a design metric the scenario has not: refused here
    return problem


def _record(it, ev, tuner, radius, accepted, step, tau, gnorm, spread_):
    return {"iteration": it, "values": ev.values, "objective": ev.objective,
            "constraints": dict(zip([n for n, _, _ in tuner.problem.constraints],
                                    ev.constraints, strict=True)),
            "merit": ev.merit, "gradient_norm": gnorm, "radius": radius,
            "accepted": accepted, "step": step, "temperature": tau,
            "gradient_spread": spread_, "evaluations": tuner.evaluations}


def gradient_descent(tuner: Tuner, iterations: int, check: bool = True, budget=None):
    """The trust-region normalised gradient method of the module docstring: (u, history,
    gradient check, switches)."""
    p = len(tuner.problem.keys)
    u, tau, radius = np.zeros(p), TAU_START, RADIUS_START
    ev = tuner.evaluate(u, tau, True)
    switches, derivative_free = [], False
    check_record = {}
    if check:
        fd = tuner.finite_difference(u, FD_CHECK_STEP, tau)
        rel = float(np.linalg.norm(ev.gradient - fd) / max(np.linalg.norm(fd), 1e-300))
        check_record = {"gradient": ev.gradient.tolist(), "finite_difference": fd.tolist(),
                        "step_u": FD_CHECK_STEP, "relative_difference": rel,
                        "tolerance": FD_TOLERANCE, "runs": len(tuner.problem.seeds)}
        if not rel <= FD_TOLERANCE:
            derivative_free = True
            switches.append({"iteration": 0, "reason": f"gradient differs from finite "
                             f"differences by {rel:.3g} (> {FD_TOLERANCE}): derivative-free "
                             "steps"})
    sp = spread(ev.gradient_runs)
    history = [_record(0, ev, tuner, radius, True, "start", tau, float(np.linalg.norm(
        ev.gradient)), sp)]
    for it in range(1, iterations + 1):
        if budget is not None and tuner.evaluations >= budget:
            break
        if not derivative_free and not sp <= SPREAD_LIMIT:
            derivative_free = True
            switches.append({"iteration": it, "reason": f"per-run gradients spread {sp:.3g}x "
                             f"(> {SPREAD_LIMIT:g}x): derivative-free steps"})
        g = tuner.finite_difference(u, FD_STEP, tau) if derivative_free else ev.gradient
        gnorm = float(np.linalg.norm(g))
        if gnorm == 0 or radius < RADIUS_MIN:
            break
        trial = u - radius * g / gnorm
        tau *= TAU_DECAY
        et = tuner.evaluate(trial, tau, not derivative_free)
        accepted = et.merit < ev.merit
        if accepted:
            u, ev = trial, et
            radius = min(RADIUS_MAX, 1.5 * radius)
            if et.gradient_runs is not None:
                sp = spread(et.gradient_runs)
        else:
            radius *= 0.4
        history.append(_record(it, et, tuner, radius, bool(accepted),
                               "finite-difference" if derivative_free else "gradient", tau,
                               gnorm, sp))
    return u, ev, history, check_record, switches


def nelder_mead(tuner: Tuner, budget: int):
    """scipy's Nelder-Mead on M(u) from u = 0, initial simplex of 0.3 steps, at most
    ``budget`` evaluations: (u, best evaluation, history)."""
    from scipy.optimize import minimize

    p = len(tuner.problem.keys)
    history, best = [], {}

    def merit(u):
        ev = tuner.evaluate(np.asarray(u), 0.0, False)
        if not best or ev.merit < best["ev"].merit:
            best.update(ev=ev, u=np.asarray(u))
        history.append(_record(len(history), ev, tuner, float("nan"), True, "nelder-mead", 0.0,
                               float("nan"), float("nan")))
        return ev.merit

    simplex = np.vstack([np.zeros(p), RADIUS_START * np.eye(p)])
    minimize(merit, np.zeros(p), method="Nelder-Mead",
             options={"maxfev": budget, "initial_simplex": simplex, "xatol": 1e-4,
                      "fatol": 1e-6})
    return best["u"], best["ev"], history


def tune(scenario, params, objective: str = "settling-time", constraints=(), runs: int = 4,
         iterations: int = 10, statistic: str = "mean", settle_deg: float = 1.0,
         method: str = "gradient", check: bool = True, budget: int | None = None) -> TuneResult:
    """Tune the scenario numbers ``params`` (dotted keys) for ``objective`` over ``runs``
    dispersed runs under ``constraints`` (``"METRIC <= BOUND"``, ``"METRIC >= BOUND"``);
    ``method`` gradient (the
    module docstring) or nelder-mead (derivative-free, for comparison; ``budget``
    evaluations). Returns a ``TuneResult``: the tuned scenario (``.scenario``), the values
    and the history (``adcskit.tuning.write_outputs`` writes them)."""
    problem = make_problem(scenario, params, objective, constraints, runs, statistic,
                           settle_deg, method, iterations)
    tuner = Tuner(problem)
    t0 = time.perf_counter()
    if method == "gradient":
        u, ev, history, check_record, switches = gradient_descent(tuner, iterations, check,
                                                                  budget)
    else:
        u, ev, history = nelder_mead(tuner, budget or 2 * iterations)
        check_record, switches = {}, []
    tuned = problem.values(u)
    final = tuner.evaluate(u, 0.0, False)  # the plain forward run, as a tuned file reruns it
    tuner.evaluations -= 1  # a report, not a step of the method
    ev.objective, ev.constraints, ev.merit = final.objective, final.constraints, final.merit
    return TuneResult(with_values(problem.base, tuned), problem.start, tuned, history,
                      check_record, switches, problem, tuner.evaluations, method,
                      {"wall_s": time.perf_counter() - t0, "objective": ev.objective,
                       "constraints": list(ev.constraints), "merit": ev.merit})
