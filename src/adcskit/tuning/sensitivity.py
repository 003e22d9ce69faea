"""The logs of a dispersed batch and their sensitivities to scenario numbers.

A tuned number (a scenario key such as ``fsw.pointing.natural_frequency_rad_s``) reaches the
loop through the build (``adcskit.build``), which is numpy: the gains a law computes from it
(Kp = 2 wn^2 I, Kd = 2 zeta wn I, Kd^-1, ...) are data leaves of the model pytree, and so is
every other number a user edits. The derivative of the logs y with respect to a key p is
taken by the chain rule through the two stages,

    dy/dp = (d loop / d model) . (d model / dp) + (d loop / d x0) . (d x0 / dp),

the first factors by forward-mode automatic differentiation through the compiled loop
(``jax.jvp`` of the segment ``adcskit.simulate.execute`` runs, one tangent per key, vmapped),
the second by a central difference of the build, (model(p + h) - model(p - h)) / 2h with
h = 1e-6 |p|: exact for the leaves linear or quadratic in p (the modal gains), O(h^2)
otherwise (Kd^-1). A key that changes the loop's structure (a static number: a period,
a switch), the ephemeris or nothing at all is refused: the loop cannot be differentiated
with respect to it.

Forward mode costs one primal and P tangent passes in one program and keeps no tape: the
memory of a run is that of its state and log, twice, whatever the horizon (a reverse pass
would store the trajectory, or recompute it from checkpoints). The forward values are
``adcskit.simulate.run_drawn``'s to round-off: the same loop, compiled with its tangents
(XLA may order its arithmetic differently, a few ulp); the tuner reports its final values
from the plain forward run, which a tuned file reproduces bit for bit.
"""

import functools

import jax
import numpy as np

from adcskit.scenario import Scenario, ScenarioError, get_key, realise, set_key
from adcskit.scenario.loading import scenario_from_dict
from adcskit.simulate import execute, prepare_drawn, segment_program

RELATIVE_STEP = 1e-6  # the build's central difference, relative to |p|


class TuneError(ValueError):
    """Input the tuner cannot use; the message is one line naming the field and value."""


def scenario_value(scenario: Scenario, key: str) -> float:
    """The number at the dotted ``key`` of ``scenario``."""
    try:
        node = get_key(scenario.model_dump(mode="json"), key)
    except KeyError:
        raise TuneError(f"--param {key}: no such scenario key; expected a dotted key such "
                        "as fsw.pointing.natural_frequency_rad_s") from None
    if node is None:
        raise TuneError(f"--param {key}: not set in this scenario; expected a key the "
                        "scenario gives a number")
    if isinstance(node, list):
        raise TuneError(f"--param {key}: a list of {len(node)}; expected a key whose value is "
                        "one number (a list, such as an inertia or an LQR gain matrix, is not "
                        "tuned element by element)")
    if isinstance(node, bool) or not isinstance(node, int | float):
        raise TuneError(f"--param {key} = {node!r}: not a number; expected a key whose value "
                        "is one number")
    return float(node)


def with_values(scenario: Scenario, values: dict) -> Scenario:
    """``scenario`` with the numbers ``values`` (dotted key -> value) set, validated."""
    data = scenario.model_dump(mode="json", exclude_none=True)
    for key, value in values.items():
        set_key(data, key, float(value))
    try:
        return scenario_from_dict(data)
    except ScenarioError as exc:
        raise TuneError(f"--param values {values}: {exc}") from None


def drawn(scenario: Scenario, seeds) -> list:
    return [realise(scenario, int(s)) for s in seeds]


def batch_logs(scenario: Scenario, seeds) -> dict:
    """The logs (numpy, (run, time, ...)) of the runs ``seeds`` of ``scenario``."""
    prep, state, in_axes = prepare_drawn(scenario, drawn(scenario, seeds))
    _, logs, _, _ = execute(prep, state, in_axes)
    return {k: v[: len(seeds)] for k, v in logs.items()}


def _difference(plus, minus, h: float, leading: int):
    """Central difference of two pytrees, leaf by leaf (float0 zeros for integer leaves, exact
    zeros where the two agree: an infinite limit stays put)."""
    def leaf(a, b):
        a, b = np.asarray(a), np.asarray(b)
        if not np.issubdtype(a.dtype, np.inexact):
            return np.zeros((leading, *a.shape), jax.dtypes.float0)
        with np.errstate(invalid="ignore"):  # inf - inf where the two agree
            return np.where(a == b, 0.0, (a - b) / (2 * h))[None].repeat(leading, 0)
    return jax.tree_util.tree_map(leaf, plus, minus)


def _tangents(scenario, seeds, keys, prep, state):
    """The (model, state) tangents of each key, stacked along a leading key axis."""
    model_rows, state_rows = [], []
    for key in keys:
        p = scenario_value(scenario, key)
        h = RELATIVE_STEP * max(abs(p), 1e-12)
        built = [prepare_drawn(s, drawn(s, seeds)) for s in
                 (with_values(scenario, {key: p + h}), with_values(scenario, {key: p - h}))]
        (pp, sp, _), (pm, sm, _) = built
        same = jax.tree_util.tree_structure
        if same(pp.model) != same(prep.model) or same(pm.model) != same(prep.model):
            raise TuneError(f"--param {key}: it changes the structure of the loop (a period, a "
                            "switch or a size); expected a number the loop takes as data")
        if not (np.array_equal(np.asarray(pp.eph), np.asarray(prep.eph))
                and np.array_equal(np.asarray(pm.eph), np.asarray(prep.eph))):
            raise TuneError(f"--param {key}: it changes the orbit or environment tables; "
                            "expected a number of the flight software or spacecraft")
        dm, ds = _difference(pp.model, pm.model, h, 1), _difference(sp, sm, h, 1)
        if not any(np.any(x != 0) for x in jax.tree_util.tree_leaves((dm, ds))
                   if x.dtype != jax.dtypes.float0):
            raise TuneError(f"--param {key}: the loop does not depend on it in this scenario; "
                            "expected a number the flight software or spacecraft uses")
        model_rows.append(dm)
        state_rows.append(ds)
    def stack(*rows):
        return np.concatenate(rows, 0)
    return (jax.tree_util.tree_map(stack, *model_rows), jax.tree_util.tree_map(stack, *state_rows))


@functools.lru_cache(maxsize=8)
def _tangent_program(segment):
    """The segment with its tangents: one primal, one jvp per leading row of (dm, ds)."""
    def run(model, state, dm, ds, rows, offset, count):
        def f(m, s):
            return segment(m, s, rows, offset, count)
        return jax.vmap(lambda a, b: jax.jvp(f, (model, state), (a, b)),
                        out_axes=((None, None), (0, 0)))(dm, ds)
    return jax.jit(run)


def batch_sensitivities(scenario: Scenario, seeds, keys) -> tuple[dict, dict]:
    """(logs, tangents): the batch's logs as ``batch_logs`` gives them and, for each key,
    their derivatives with respect to it (a dict key -> logs of the same shapes; integer
    signals left out)."""
    prep, state, in_axes = prepare_drawn(scenario, drawn(scenario, seeds))
    dm, ds = _tangents(scenario, seeds, keys, prep, state)
    segment, inputs = segment_program(prep, in_axes)
    program = _tangent_program(segment)
    logs, tangents = [], []
    for rows, offset, count in inputs:
        (state, log), (ds, dlog) = program(prep.model, state, dm, ds, rows, offset, count)
        logs.append(log)
        tangents.append(dlog)
    n, n_log = len(seeds), prep.n_log
    out = {k: np.concatenate([np.asarray(c[k]) for c in logs], 1)[:n, :n_log] for k in logs[0]}
    floats = [k for k in out if np.issubdtype(out[k].dtype, np.inexact)]
    d = {k: np.concatenate([np.asarray(c[k]) for c in tangents], 2)[:, :n, :n_log]
         for k in floats}
    return out, {key: {k: d[k][i] for k in floats} for i, key in enumerate(keys)}


