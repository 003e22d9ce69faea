"""The MEKF's consistency in every mode (slow: three presets, 20 runs each, about 10 min on
two loaded cores): for cubesat-3u (star tracker), cubesat-3u-mekf (LVLH tracking, tracker blind
at first) and cubesat-3u-no-tracker (magnetometer, sun heads, gyro, on-board field map,
eclipses), the run-averaged NEES (6 states) inside its two-sided 95 % chi-square band for at
least 90 % of the samples of each mode, and each axis's error within 3 sigma for at least 99 %
of them (for a consistent filter: 95 % and 99.73 %; Bar-Shalom, Li & Kirubarajan 2001,
§5.4.2). docs/make_knowledge_figure.py draws the same runs (docs/validation.md).

The linear covariance along nadir (``adcskit design knowledge``) against the filter's sigma in
the no-tracker preset's nadir mode."""

import numpy as np
import pytest

from adcskit.analysis.knowledge import CONSISTENCY_PRESETS, consistency_study

RUNS = 20
IN_BAND, WITHIN_3_SIGMA = 0.90, 0.99
_STUDIES: dict = {}


def study(name):
    if name not in _STUDIES:
        _STUDIES[name] = consistency_study(name, RUNS)
    return _STUDIES[name]


#: (preset, mode) cells measured short of the criteria (docs/validation.md says why): strict,
#: so that the day one passes the marker has to go
SHORT: dict = {}


CELLS = [("cubesat-3u", m) for m in ("detumble", "sun-safe", "nadir")] + [
    ("cubesat-3u-mekf", "mode 1")] + [
    ("cubesat-3u-no-tracker", m) for m in ("detumble", "sun-safe", "nadir")]


@pytest.mark.parametrize("name, mode", [
    pytest.param(n, m, marks=pytest.mark.xfail(strict=True, reason=SHORT[(n, m)]))
    if (n, m) in SHORT else (n, m) for n, m in CELLS])
def test_run_averaged_nees_in_its_band_and_errors_within_three_sigma(name, mode):
    assert name in CONSISTENCY_PRESETS
    _, by_mode = study(name)
    entry = by_mode[mode]
    assert entry["runs"] == RUNS and entry["times"] > 50
    assert entry["fraction_in_band"] >= IN_BAND, entry
    assert min(entry["within_3_sigma"]) >= WITHIN_3_SIGMA, entry


def test_innovations_are_chi_square_and_white_without_a_tracker():
    """The filter's own check: per sensor, the mean NIS of its updates near its degrees of
    freedom (2 for a unit vector) and the lag-one autocorrelation of its whitened innovations
    small (at the 5 s logging interval)."""
    _, by_mode = study("cubesat-3u-no-tracker")
    for mode in ("sun-safe", "nadir"):
        for sensor in ("magnetometer", "sun"):
            s = by_mode[mode]["sensors"][sensor]
            assert 0.5 * s["nis_dof"] <= s["nis_mean"] <= 1.5 * s["nis_dof"], (mode, sensor, s)
            assert abs(s["lag1_autocorrelation"]) < 0.1, (mode, sensor, s)


def test_linear_covariance_along_nadir_predicts_the_filters_sigma():
    """``covariance_along_nadir`` runs the filter's covariance recursion along the nominal
    nadir attitude of run 0's own orbit: in the last orbit of the run (nadir throughout) its
    sigma matches the filter's within 10 % per axis in the median (what is left: the
    pointing and estimation errors in H and the measured |B|)."""
    from adcskit.analysis.knowledge import covariance_along_nadir
    from adcskit.scenario import load_scenario, realise

    ds, _ = study("cubesat-3u-no-tracker")
    sc = realise(load_scenario("cubesat-3u-no-tracker"), 0)
    lin = covariance_along_nadir(sc)
    t = ds["time"].values
    last = t >= t[-1] - sc.orbit.period_s
    run0 = ds.isel(run=0)
    assert np.all(run0["mode"].values[last] == 2)
    predicted = np.stack([np.interp(t[last], lin["time_s"], lin["sigma_att_deg"][:, k])
                          for k in range(3)], -1)
    ratio = run0["sigma_att_deg"].values[last] / predicted
    np.testing.assert_allclose(np.median(ratio, 0), 1.0, atol=0.10)
