"""Consistency per mode (results.knowledge.consistency_by_mode) on errors drawn from a known
covariance: the run-averaged NEES inside its chi-square band 95 % of the time, 99.73 % of the
samples within 3 sigma, white innovations uncorrelated and AR(1) ones at their coefficient."""

import numpy as np
import pytest
import xarray as xr

from adcskit.results.knowledge import consistency_by_mode, knowledge_history, mode_names

RUNS, TIMES = 20, 1000


def dataset(rng, scale=1.0, phi=0.0):
    sig_att = np.array([0.1, 0.2, 0.05])  # deg
    sig_b = np.array([1e-5, 2e-5, 3e-5])  # rad/s
    P = np.diag(np.concatenate([np.radians(sig_att), sig_b]) ** 2)
    e = rng.normal(size=(RUNS, TIMES, 6)) * np.sqrt(np.diag(P)) * scale
    z = np.empty((RUNS, TIMES, 3))
    z[:, 0] = rng.normal(size=(RUNS, 3))
    for k in range(1, TIMES):  # AR(1) of unit variance
        z[:, k] = phi * z[:, k - 1] + np.sqrt(1 - phi**2) * rng.normal(size=(RUNS, 3))
    mode = np.where(np.arange(TIMES) < TIMES // 2, 0, 1)[None].repeat(RUNS, 0)
    dims, vec = ("run", "time"), ("run", "time", "axis")
    return xr.Dataset({
        "att_error_est_deg": (vec, np.degrees(e[..., :3])),
        "gyro_bias_true": (vec, e[..., 3:]), "bias_est": (vec, np.zeros((RUNS, TIMES, 3))),
        "P_est": (("run", "time", "error_state", "error_state_col"),
                  np.broadcast_to(P, (RUNS, TIMES, 6, 6))),
        "sigma_att_deg": (vec, np.broadcast_to(sig_att, (RUNS, TIMES, 3))),
        "est_valid": (dims, np.ones((RUNS, TIMES), bool)),
        "mode": (dims, mode, {"long_name": "active mode: 0 sun-safe, 1 nadir"}),
        "est_updated_sun": (dims, np.ones((RUNS, TIMES), bool)),
        "est_innovation_sun": (vec, z), "est_nis_sun": (dims, np.sum(z**2, -1)),
    })


def test_consistent_errors_pass_and_overconfident_ones_fail():
    rng = np.random.default_rng(1)
    out = consistency_by_mode(dataset(rng))
    assert set(out) == {"sun-safe", "nadir"} and out["nadir"]["runs_max"] == RUNS
    for entry in out.values():
        # 500 times, each inside with probability 0.95: binomial sigma 1 %, bound 4 sigma
        assert entry["fraction_in_band"] == pytest.approx(0.95, abs=0.04)
        assert entry["nees_mean"] == pytest.approx(6.0, abs=4 * np.sqrt(12 / (RUNS * 500)))
        np.testing.assert_allclose(entry["within_3_sigma"], 0.9973, atol=0.002)
        sun = entry["sensors"]["sun"]
        assert sun["nis_mean"] == pytest.approx(3.0, abs=0.1) and sun["nis_dof"] == 2
        assert abs(sun["lag1_autocorrelation"]) < 4 * sun["lag1_bound_95"] / 1.96
    # errors 1.5 times the filter's sigma: NEES 13.5, outside the band at every time
    over = consistency_by_mode(dataset(rng, scale=1.5))["nadir"]
    assert over["fraction_in_band"] < 0.01 and over["nees_mean"] == pytest.approx(13.5, rel=0.03)


def test_whiteness_sees_correlated_innovations():
    rng = np.random.default_rng(2)
    ds = dataset(rng, phi=0.6)
    sun = consistency_by_mode(ds)["nadir"]["sensors"]["sun"]
    pairs = RUNS * (TIMES // 2)  # the last sample's pair leaves the mode
    # r of an AR(1) has the standard deviation (1 - phi^2) / sqrt(n) per component
    assert sun["lag1_autocorrelation"] == pytest.approx(0.6, abs=4 * 0.64 / np.sqrt(3 * pairs))
    # a gap: the pairs across a sample without an update do not count
    hist = knowledge_history(ds)
    used = ds["est_updated_sun"].values.copy()
    used[:, 10] = False
    gap = knowledge_history(ds.assign(est_updated_sun=(("run", "time"), used)))
    assert hist["pairs_sun"].sum() - gap["pairs_sun"].sum() == 2 * RUNS
    # decimated by blocks: the sums are kept
    np.testing.assert_allclose(knowledge_history(ds, stride=7)["lag1_sun"].sum(),
                               hist["lag1_sun"].sum(), rtol=1e-12)


def test_mode_names_from_the_signal_description():
    assert mode_names(xr.Dataset({"mode": ("time", [0], {"long_name": "active mode: 0 "
                                                          "detumble, 1 sun-safe, 2 nadir"})}))\
        == {0: "detumble", 1: "sun-safe", 2: "nadir"}
    assert mode_names(xr.Dataset()) == {0: "all"}


def test_runs_in_a_mode_counts_each_run_once_and_runs_max_the_most_at_one_time():
    """Runs that pass through a mode one after another: 20 runs in sun-safe, each for 40 of the
    1000 times, starting 25 times apart, so at most two are in it at once."""
    ds = dataset(np.random.default_rng(2))
    mode = np.ones((RUNS, TIMES), int)
    for run in range(RUNS):
        mode[run, 25 * run:25 * run + 40] = 0
    entry = consistency_by_mode(ds.assign(mode=(("run", "time"), mode, ds["mode"].attrs)))[
        "sun-safe"]
    assert entry["runs"] == RUNS and entry["runs_max"] == 2 and entry["samples"] == 40 * RUNS
