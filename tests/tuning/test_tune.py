"""The tuner (``adcskit.tuning``): its derivatives through the closed loop against central
finite differences and against the closed forms of a second-order PD response, its
surrogates, its optimiser on a convex objective, its command line's one-line errors, and the
tuned file reproducing its objective."""

import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from adcskit.compiled import BATCH_MULTIPLE
from adcskit.scenario import load_scenario, scenario_from_dict
from adcskit.tuning.objectives import crossing_time, peak
from adcskit.tuning.sensitivity import (
    TuneError,
    batch_logs,
    batch_sensitivities,
    scenario_value,
    with_values,
)
from adcskit.tuning.stability import sampled_pd_matrix, spectral_radius

CASE = Path(__file__).parent / "pd-axis.toml"
WN = "fsw.pointing.natural_frequency_rad_s"
ZETA, OMEGA, TS = 0.7, 0.05, 0.1  # the case's damping, natural frequency and sample time
#: the sampled loop (zero-order hold at Ts, a half-sample lag) departs from the continuous
#: second-order system by O(wn Ts) = 0.005 relative: the closed-form checks allow twice that
SAMPLED = 2 * OMEGA * TS


@pytest.fixture(scope="module")
def case():
    return load_scenario(CASE)


@pytest.fixture(scope="module")
def sensitivities(case):
    return batch_sensitivities(case, [0, 1], [WN])


def _ise(e, dt=1.0):
    return dt * (np.sum(e**2, axis=-1) - 0.5 * (e[..., 0] ** 2 + e[..., -1] ** 2))


def test_forward_values_are_those_of_run_batch_to_round_off(case, sensitivities):
    """The loop compiled with its tangents computes the same values (a few ulp: XLA may
    order the arithmetic differently)."""
    from adcskit.simulate import run_batch

    logs, _ = sensitivities
    ds = run_batch(case, [0, 1])
    np.testing.assert_allclose(logs["attitude_error_deg"], ds["attitude_error_deg"].values,
                               rtol=1e-12, atol=1e-15)


def test_loop_derivative_matches_central_finite_differences(case, sensitivities):
    """Forward-mode AD through the loop against central differences of the hard loop
    (h = 1e-5 p: truncation ~1e-10, round-off ~1e-11 of the signal's scale)."""
    logs, d = sensitivities
    p = scenario_value(case, WN)
    h = 1e-5 * p
    plus = batch_logs(with_values(case, {WN: p + h}), [0, 1])["attitude_error_deg"]
    minus = batch_logs(with_values(case, {WN: p - h}), [0, 1])["attitude_error_deg"]
    fd = (plus - minus) / (2 * h)
    ad = d[WN]["attitude_error_deg"]
    assert np.max(np.abs(ad - fd)) < 1e-6 * np.max(np.abs(fd))


def test_ise_and_its_derivative_match_the_second_order_closed_form(sensitivities):
    """theta'' + 2 zeta wn theta' + wn^2 theta = 0 from rest: ISE = theta0^2 (1 + 4 zeta^2) /
    (4 zeta wn) (the Lyapunov equation's P11), so wn dISE/dwn / ISE = -1."""
    logs, d = sensitivities
    e = np.radians(logs["attitude_error_deg"])
    de = np.radians(d[WN]["attitude_error_deg"])
    ise = _ise(e)
    closed = e[:, 0] ** 2 * (1 + 4 * ZETA**2) / (4 * ZETA * OMEGA)
    assert np.all(np.abs(ise / closed - 1) < SAMPLED)
    dise = 2 * (np.sum(e * de, -1) - 0.5 * (e[:, 0] * de[:, 0] + e[:, -1] * de[:, -1]))
    assert np.all(np.abs(OMEGA * dise / ise + 1) < SAMPLED)


def test_crossing_surrogate_is_exact_on_a_ramp_where_the_sampled_time_has_no_derivative():
    """e(t) = a - c t crosses e* at (a - e*) / c, d/da = 1 / c; the last sample above e*
    (the sampled settling time) is a step function of a: derivative 0."""
    t = np.arange(0.0, 50.0, 1.0)
    a, c, thr = 10.3, 0.37, 1.0

    def interpolated(a):
        return crossing_time(a - c * jnp.asarray(t), thr, 1.0)

    def sampled(a):
        above = (a - c * jnp.asarray(t)) > thr
        return jnp.asarray(t)[jnp.max(jnp.nonzero(above, size=len(t), fill_value=0)[0])]

    assert float(interpolated(a)) == pytest.approx((a - thr) / c, rel=1e-12)
    assert float(jax.grad(interpolated)(a)) == pytest.approx(1 / c, rel=1e-12)
    assert float(jax.grad(sampled)(a)) == 0.0


def test_peak_surrogate_softmax_derivative_and_its_zero_temperature_limit():
    x = jnp.array([1.0, 2.0, 1.9])
    dx = jnp.array([0.3, 1.0, -2.0])
    value, slope = jax.jvp(lambda x: peak(x, 0.05), (x,), (dx,))
    w = np.exp((np.asarray(x) - 2.0) / (0.05 * 2.0))
    assert float(value) == 2.0
    assert float(slope) == pytest.approx(float(np.sum(w / w.sum() * np.asarray(dx))), rel=1e-12)
    _, hard = jax.jvp(lambda x: peak(x, 1e-6), (x,), (dx,))
    assert float(hard) == pytest.approx(1.0, abs=1e-12)  # the hard max's: d x_argmax


def test_sampled_pd_eigenvalues_tend_to_the_continuous_poles():
    """|lambda| = exp(-zeta wn Ts) as Ts -> 0 (Kp = 2 wn^2 J, Kd = 2 zeta wn J)."""
    j, ts = 0.033, 1e-3
    a = sampled_pd_matrix(j, 2 * OMEGA**2 * j, 2 * ZETA * OMEGA * j, ts)
    assert spectral_radius(a) == pytest.approx(math.exp(-ZETA * OMEGA * ts), rel=1e-6)


class _Quadratic:
    """M(u) = sum w_i (u_i - c_i)^2 in the tuner's evaluation protocol."""

    def __init__(self, centre, weights):
        self.c, self.w = np.asarray(centre), np.asarray(weights)
        self.evaluations = 0

        class P:
            keys, seeds, constraints = ("a", "b"), (0,), ()

            @staticmethod
            def values(u):
                return {"a": float(u[0]), "b": float(u[1])}
        self.problem = P

    def evaluate(self, u, tau, gradient):
        from adcskit.tuning.tune import Evaluation

        self.evaluations += 1
        m = float(np.sum(self.w * (u - self.c) ** 2))
        ev = Evaluation({"a": u[0], "b": u[1]}, m, (), np.array([m]), merit=m)
        ev.gradient = 2 * self.w * (u - self.c)
        ev.gradient_runs = ev.gradient[None]
        return ev

    def finite_difference(self, u, h, tau):
        return 2 * self.w * (u - self.c)


def test_tuner_descends_a_convex_objective_to_its_optimum():
    from adcskit.tuning.tune import RADIUS_MIN, gradient_descent

    q = _Quadratic([0.8, -0.5], [1.0, 4.0])
    u, ev, history, check, switches = gradient_descent(q, 60, check=True)
    assert check["relative_difference"] == 0.0 and not switches
    assert np.all(np.diff([h["merit"] for h in history if h["accepted"]]) < 0)
    assert np.linalg.norm(u - q.c) < 10 * RADIUS_MIN


@pytest.mark.parametrize("args, expected", [
    (["--param", "fsw.pointing.nope"], "--param fsw.pointing.nope: no such scenario key"),
    (["--param", "fsw.controller"], "--param fsw.controller = 'pointing': not a number"),
    (["--param", "spacecraft.inertia_kg_m2"],
     "--param spacecraft.inertia_kg_m2: a list of 3; expected a key whose value is one number"),
    (["--param", WN, "--constraint", "gain-margin => 3"],
     "--constraint 'gain-margin => 3': expected 'METRIC <= BOUND' or 'METRIC >= BOUND'"),
    (["--param", WN, "--objective", "speed"], "--objective 'speed': expected a metric"),
    (["--param", WN, "--constraint", "peak-wheel-speed < 3"],
     "--constraint 'peak-wheel-speed < 3': expected 'METRIC <= BOUND' or"),
    (["--param", WN, "--statistic", "cvar:2"], "--statistic 'cvar:2': expected mean"),
    (["--param", "fsw.pointing.kp_nm"], "--param fsw.pointing.kp_nm: not set"),
    (["--param", WN, "--method", "cma"], "--method 'cma': expected gradient or nelder-mead"),
    (["--param", WN, "--runs", "0"], "--runs 0: expected an integer from 1 to 4096"),
])
def test_cli_refuses_bad_input_with_one_line(tmp_path, args, expected):
    from typer.testing import CliRunner

    from adcskit.design_cli import design_app

    res = CliRunner().invoke(design_app, ["tune", str(CASE), *args, "--out",
                                          str(tmp_path / "o")])
    lines = res.output.strip().splitlines()
    assert res.exit_code == 2 and len(lines) == 1 and lines[0].startswith("error: " + expected)
    assert not (tmp_path / "o").exists()  # refused before anything is written


def test_a_key_the_loop_does_not_read_is_refused(case):
    with pytest.raises(TuneError, match="does not depend on it"):
        batch_sensitivities(case, [0], ["metrics.detumble_threshold_rad_s"])


def test_the_documented_python_example_runs_and_its_tuned_file_reproduces_its_objective(
        tmp_path):
    """docs/tuning.md's notebook block, executed as written on the small case (its file,
    batch, iteration count and one of its two keys swapped in): the tuned merit is no worse
    than the start's, the tuned file loads and reproduces the final objective bit for bit,
    the report is written."""
    from adcskit.tuning.tune import make_problem

    doc = (Path(__file__).parents[2] / "docs/tuning.md").read_text()
    block = doc.split("```python\n", 1)[1].split("```", 1)[0]
    small = {'"examples/tuning/slew-3u.toml"': repr(str(CASE)), "runs=4": "runs=2",
             "iterations=10": "iterations=1", '"tuned-slew"': repr(str(tmp_path)),
             ', "fsw.pointing.damping_ratio"]': "]"}  # one tangent: the programs above
    for text, swapped in small.items():
        assert text in block
        block = block.replace(text, swapped)
    namespace: dict = {}
    exec(compile(block, "docs/tuning.md", "exec"), namespace)
    result, record = namespace["result"], namespace["record"]
    assert result.record["merit"] <= result.history[0]["merit"]
    assert result.gradient_check["relative_difference"] < 0.2 and not result.switches
    keys, constraints = list(result.problem.keys), ["peak-wheel-speed <= 350",
                                                    "gain-margin >= 20"]
    tuned = load_scenario(tmp_path / "tuned.toml")
    assert [scenario_value(tuned, k) for k in keys] == [result.tuned[k] for k in keys]
    again = make_problem(tuned, keys, "settling-time", constraints, runs=2)
    logs = batch_logs(tuned, again.seeds)
    f, _, _ = again.terms({k: jnp.asarray(logs[k]) for k in again.signals()}, 0.0)
    assert float(f) == result.record["objective"]
    assert record["verification"]["runs"] == 4
    assert (tmp_path / "history.json").stat().st_size > 0
    assert (tmp_path / "report.html").read_text().count("<img") == 1


def test_a_run_that_has_not_settled_counts_beyond_the_horizon_continuously():
    """Ending above e*: t_s = T e(T) / e*, equal to T at e(T) = e* (continuity)."""
    t = jnp.arange(0.0, 11.0)
    assert float(crossing_time(5.0 - 0.3 * t, 1.0, 1.0)) == pytest.approx(10.0 * 2.0)
    just_above = float(crossing_time(5.0 - 0.4 * t + 1e-9, 1.0, 1.0))  # e(T) = e* + 1e-9
    just_below = float(crossing_time(5.0 - 0.4 * t - 1e-9, 1.0, 1.0))  # crosses before T
    assert just_above == pytest.approx(10.0, abs=1e-6)
    assert just_below == pytest.approx(10.0, abs=1e-6)


class _Misled(_Quadratic):
    """The quadratic with a wrong derivative (sign flipped, as a biased gradient at a
    discontinuity could be) or per-run derivatives that explode."""

    def __init__(self, *args, flip=False, explode=False):
        super().__init__(*args)
        self.flip, self.explode = flip, explode

    def evaluate(self, u, tau, gradient):
        ev = super().evaluate(u, tau, gradient)
        if self.flip:
            ev.gradient = -ev.gradient
        if self.explode:
            ev.gradient_runs = np.array([[1.0, 0.0], [1.0, 0.0], [1e6, 0.0]])
        return ev


def test_a_gradient_that_disagrees_with_finite_differences_is_dropped_for_them():
    from adcskit.tuning.tune import RADIUS_MIN, gradient_descent

    q = _Misled([0.8, -0.5], [1.0, 4.0], flip=True)
    u, _, history, check, switches = gradient_descent(q, 60, check=True)
    assert check["relative_difference"] == pytest.approx(2.0)
    assert switches and switches[0]["iteration"] == 0
    assert {h["step"] for h in history[1:]} == {"finite-difference"}
    assert np.linalg.norm(u - q.c) < 10 * RADIUS_MIN


def test_exploding_per_run_gradients_switch_to_derivative_free_steps():
    from adcskit.tuning.tune import SPREAD_LIMIT, gradient_descent, spread

    assert spread(np.array([[1.0], [np.nan]])) == math.inf
    assert spread(np.array([[1.0, 0.0], [0.0, 2.0], [3.0, 4.0]])) == pytest.approx(2.5)
    q = _Misled([0.8, -0.5], [1.0, 4.0], explode=True)
    _, _, history, _, switches = gradient_descent(q, 3, check=False)
    assert history[0]["gradient_spread"] > SPREAD_LIMIT
    assert switches[0]["iteration"] == 1 and "spread" in switches[0]["reason"]
    assert history[1]["step"] == "finite-difference"


def test_nelder_mead_minimises_the_quadratic_within_its_budget():
    from adcskit.tuning.tune import nelder_mead

    q = _Quadratic([0.8, -0.5], [1.0, 4.0])
    u, ev, history = nelder_mead(q, 200)
    assert q.evaluations <= 200 + 3 and len(history) == q.evaluations
    assert np.linalg.norm(u - q.c) < 1e-3


def test_ape_metric_is_the_requirement_verifiers_temporal_statistic(case):
    """The tuner's ape (the logged attitude error, jnp) against adcskit.results.requirements
    (the error rebuilt from q_bn and q_ref, numpy): two implementations, to round-off."""
    from adcskit.results.requirements import quantile, requirement_values
    from adcskit.scenario import scenario_from_dict
    from adcskit.simulate import run_batch
    from adcskit.tuning.tune import make_problem

    data = case.model_dump(mode="json", exclude_none=True)
    data["requirements"] = [{"id": "ape", "index": "APE", "axis": "three-axis", "bound": 0.1,
                             "unit": "deg", "interpretation": "temporal", "probability": 0.9,
                             "settling_s": 50.0}]
    sc = scenario_from_dict(data)
    pr = make_problem(sc, [WN], "ape", runs=2)
    logs = batch_logs(sc, pr.seeds)
    _, per_run, _ = pr.terms({k: jnp.asarray(logs[k]) for k in pr.signals()}, 0.0)
    ds = run_batch(sc, list(pr.seeds))
    req = sc.requirements[0]
    ref = [np.degrees(quantile(requirement_values(ds.isel(run=i), sc, req), 0.9))
           for i in range(2)]
    np.testing.assert_allclose(np.asarray(per_run), ref, rtol=1e-9)
    with pytest.raises(TuneError, match="states no APE requirement"):
        make_problem(case, [WN], "ape")


def test_sampled_pd_gain_margin_matches_the_jury_test():
    """With a = wn Ts: trace 2 - g a^2 / 2 - 2 zeta a g, determinant 1 - 2 zeta a g + g a^2 / 2;
    Jury's 1 + T + D > 0 gives g < 1 / (zeta a), binding before D > -1 for small a."""
    from adcskit.tuning.stability import gain_margin

    j, ts = 0.033, 0.5
    margin = gain_margin(j, 2 * OMEGA**2 * j, 2 * ZETA * OMEGA * j, ts)
    assert margin == pytest.approx(1 / (ZETA * OMEGA * ts), rel=1e-9)


def test_statistics_over_the_runs():
    from adcskit.tuning.objectives import statistic

    x = jnp.array([4.0, 1.0, 3.0, 2.0])
    assert float(statistic(x, "mean", 0.05)) == 2.5
    assert float(statistic(x, "max", 0.05)) == 4.0
    assert float(statistic(x, "cvar:0.5", 0.05)) == 3.5  # the worst half: (4 + 3) / 2
    assert float(statistic(x, "cvar:0.9", 0.05)) == 4.0  # ceil(0.1 x 4) = 1 run


def test_gain_margin_constraint_and_its_derivative_match_the_jury_bound(case):
    """The design metric gain-margin of the modal PD is 1 / (zeta wn Ts) (Jury, as above), so
    d ln g / d ln wn = -1; a lower bound above it is penalised by mu (1 - g / b)^2, and the
    merit's gradient through loop and penalty agrees with central differences. A '>=' bound
    on a run metric takes the smallest run (ISE by the trapezoid, independently)."""
    from adcskit.tuning.tune import PENALTY, Tuner, make_problem

    pr = make_problem(case, [WN], "ise", ["gain-margin >= 400", "ise >= 1e-9"], runs=2)
    tuner = Tuner(pr)
    ev = tuner.evaluate(np.zeros(1), 0.0, True)
    g = 1 / (ZETA * OMEGA * TS)
    assert ev.constraints[0] == pytest.approx(g, rel=1e-9)
    assert tuner.design_slope(np.zeros(1), 0)["gain-margin"] == pytest.approx(-g, rel=1e-6)
    logs = batch_logs(case, pr.seeds)
    smallest = np.min(_ise(logs["attitude_error_deg"]))
    assert ev.constraints[1] == pytest.approx(smallest, rel=1e-12)
    assert ev.merit == pytest.approx(1 + PENALTY * (1 - g / 400) ** 2, rel=1e-12)
    fd = tuner.finite_difference(np.zeros(1), 1e-3, 0.0)
    assert ev.gradient[0] == pytest.approx(fd[0], rel=1e-4)


def test_constraint_operators_and_a_design_metric_without_a_pd_are_refused():
    from adcskit.tuning.objectives import parse_constraint
    from adcskit.tuning.tune import make_problem

    assert parse_constraint("gain-margin >= 2") == ("gain-margin", ">=", 2.0)
    assert parse_constraint(" peak-dipole<=0.02") == ("peak-dipole", "<=", 0.02)
    with pytest.raises(TuneError, match="has no pointing PD"):
        make_problem(str(Path(__file__).parents[2] / "examples/tuning/detumble-compass1.toml"),
                     ["fsw.bdot.gain"], "detumble-time", ["gain-margin >= 2"])


def test_ake_metric_is_the_requirement_verifiers_on_the_valid_estimates():
    """The tuner's ake (jnp, from q_bn and q_est: invalid samples sorted last, the
    ceil(N P)-th of the N valid) against adcskit.results.requirements on the dataset's
    att_error_est_deg (numpy: NaN where the estimate is not valid), estimates 0.06 deg off
    with either quaternion sign: two implementations, to round-off."""
    import xarray as xr

    from adcskit.dynamics.quaternion import quaternion_multiply
    from adcskit.results.knowledge import attitude_error_rad
    from adcskit.results.requirements import quantile, requirement_values
    from adcskit.scenario import scenario_from_dict
    from adcskit.tuning.objectives import run_metric
    from adcskit.tuning.tune import make_problem

    data = load_scenario("cubesat-3u-mekf").model_dump(mode="json", exclude_none=True)
    data["fsw"]["mekf"]["field_model_sigma_deg"] = 0.5  # a key must be set to be tuned
    data["requirements"] = [{"id": "ake", "index": "AKE", "axis": "three-axis", "bound": 0.1,
                             "unit": "deg", "interpretation": "temporal", "probability": 0.95,
                             "settling_s": 100.0}]
    sc = scenario_from_dict(data)
    pr = make_problem(sc, ["fsw.mekf.field_model_sigma_deg"], "ake")
    rng = np.random.default_rng(7)
    n = int(sc.duration_s / sc.simulation.log_interval_s) + 1
    q_bn = rng.normal(size=(n, 4))
    q_bn /= np.linalg.norm(q_bn, axis=-1, keepdims=True)
    small = np.concatenate([rng.normal(0.0, 5e-4, (n, 3)), np.ones((n, 1))], -1)
    small /= np.linalg.norm(small, axis=-1, keepdims=True)
    q_est = np.array(quaternion_multiply(jnp.asarray(small), jnp.asarray(q_bn)))
    q_est *= np.where(rng.random(n) > 0.5, 1.0, -1.0)[:, None]  # either sign of q
    valid = rng.random(n) > 0.3
    ds = xr.Dataset({"att_error_est_deg": (("time", "axis"),
                                           np.degrees(attitude_error_rad(q_bn, q_est))),
                     "est_valid": ("time", valid)},
                    coords={"time": np.arange(n) * sc.simulation.log_interval_s})
    ref = np.degrees(quantile(requirement_values(ds, sc, sc.requirements[0]), 0.95))
    got = run_metric("ake", {"q_bn": jnp.asarray(q_bn), "q_est": jnp.asarray(q_est),
                             "est_valid": jnp.asarray(valid, float)}, pr.settings, 0.0)
    assert float(got) == pytest.approx(float(ref), rel=1e-12)


def test_dumping_and_mekf_noise_keys_reach_the_loop_with_their_exact_build_derivative():
    """cubesat-3u (a sequence with dumping, on the MEKF): the dumping gain and hysteresis
    thresholds are leaves equal to the key (tangent 1), the MEKF's field-model sigma a leaf
    in radians (tangent pi / 180) and the variance sigma^2 of its error states (tangent
    2 sigma pi / 180); a period is refused (it changes the loop's steps)."""
    from adcskit.simulate import prepare_drawn
    from adcskit.tuning.sensitivity import _tangents, drawn

    data = load_scenario("cubesat-3u").model_dump(mode="json", exclude_none=True)
    data["fsw"]["mekf"]["field_model_sigma_deg"] = 0.5  # a key must be set to be tuned
    sc = scenario_from_dict(data)
    prep, state, _ = prepare_drawn(sc, drawn(sc, [0]))
    sigma_rad = math.radians(0.5)
    expected = {"fsw.pointing.dumping.gain_per_s": [1.0], "fsw.pointing.dumping.start_nms": [1.0],
                "fsw.pointing.dumping.stop_nms": [1.0],
                "fsw.mekf.field_model_sigma_deg": [math.pi / 180, 2 * sigma_rad * math.pi / 180]}
    for key, slopes in expected.items():
        dm, ds = _tangents(sc, [0], [key], prep, state)
        leaves = [np.asarray(x) for x in jax.tree_util.tree_leaves((dm, ds))
                  if x.dtype != jax.dtypes.float0]
        moved = np.concatenate([x[x != 0] for x in leaves])
        # the model has one lane per run of the padded batch where the scenario's dispersions
        # reach it (cubesat-3u draws its gyro's turn-on bias), else one shared by the batch
        found = sorted({min(slopes, key=lambda g: abs(v - g)) for v in moved})
        assert found == sorted(slopes), key
        nearest = np.array([min(slopes, key=lambda g: abs(v - g)) for v in moved])
        np.testing.assert_allclose(moved, nearest, rtol=1e-9, err_msg=key)
        assert moved.size % BATCH_MULTIPLE == 0 or moved.size == len(slopes), key
    with pytest.raises(TuneError, match="fsw.period_s"):
        _tangents(sc, [0], ["fsw.period_s"], prep, state)


def test_a_gain_synthesised_offline_is_differentiated_through_the_build():
    """compass1-detumble with fsw.bdot.gain unset: the build synthesises C = -m_max / (w_ref
    B_max) (Giesselmann eq. 7.3, numpy), so d C / d m_max = C / m_max, and the coils' limit
    moves with tangent 1: both through the build's central differences."""
    from adcskit.scenario import scenario_from_dict
    from adcskit.simulate import prepare_drawn
    from adcskit.tuning.sensitivity import _tangents, drawn

    data = load_scenario("compass1-detumble").model_dump(mode="json", exclude_none=True)
    del data["fsw"]["bdot"]["gain"]
    sc = scenario_from_dict(data)
    prep, state, _ = prepare_drawn(sc, drawn(sc, [0]))
    m_max, gain = 0.052, float(prep.model.controller.gain)
    assert scenario_value(sc, "actuators.magnetorquer.max_dipole_am2") == m_max
    dm, _ = _tangents(sc, [0], ["actuators.magnetorquer.max_dipole_am2"], prep, state)
    assert float(dm.controller.gain[0]) == pytest.approx(gain / m_max, rel=1e-8)
    np.testing.assert_allclose(np.asarray(dm.actuators[0].max_dipole_am2[0]), 1.0, rtol=1e-8)


def test_an_lqr_weight_is_differentiated_through_the_riccati_equation():
    """fsw.lqr.weight_q: the build's central difference of the synthesised K against the
    derivative of the algebraic Riccati equation F'P + PF - PGG'P + Q = 0 (R = I, K = G'P):
    (F - GK)' dP + dP (F - GK) + dQ/dq = 0 with dQ/dq = 2 Q / q, dK = G' dP (a Lyapunov
    equation, scipy). The central difference's step h = 1e-6 q divides the Riccati solver's
    relative error (~1e-10) by 1e-6: 1e-4 of dK, allowed 1e-3."""
    from scipy.linalg import solve_continuous_lyapunov

    from adcskit.constants import MU_EARTH
    from adcskit.ephemeris.epoch import (
        dipole_b0_t,
        magnetic_equator_inclination,
        semi_major_axis_m,
    )
    from adcskit.simulate import prepare_drawn
    from adcskit.synthesis.lqr import (
        averaged_control_input_analytic,
        lqr_gain,
        plant_matrix,
        weighting_matrix,
    )
    from adcskit.tuning.sensitivity import _tangents, drawn

    q = 20000.0
    sc = scenario_from_dict({"base": "compass1-lqr-ideal", "simulation": {"duration_s": 60.0},
                             "fsw": {"lqr": {"weight_q": q}}})
    prep, state, _ = prepare_drawn(sc, drawn(sc, [0]))
    dm, _ = _tangents(sc, [0], ["fsw.lqr.weight_q"], prep, state)
    dK = np.asarray(dm.controller.K).reshape(-1, 3, 6)[0]
    inertia = np.diag(np.asarray(sc.spacecraft.inertia_kg_m2, float))
    a = semi_major_axis_m(sc)
    F = plant_matrix(inertia, math.sqrt(MU_EARTH / a**3))
    G = averaged_control_input_analytic(inertia, a, magnetic_equator_inclination(sc),
                                        dipole_b0_t(sc))
    Q = weighting_matrix(q)
    K, _ = lqr_gain(F, G, Q)
    np.testing.assert_allclose(K, np.asarray(prep.model.controller.K).reshape(-1, 3, 6)[0],
                               rtol=1e-12)
    dP = solve_continuous_lyapunov((F - G @ K).T, -2 * Q / q)
    np.testing.assert_allclose(dK, G.T @ dP, rtol=1e-3, atol=1e-3 * np.abs(G.T @ dP).max())
