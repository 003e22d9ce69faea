"""cubesat-3u-mekf: the MEKF in the loop in front of the LVLH tracker; sun-safe knowledge
(magnetometer + Sun) while the star tracker is blind, then the star tracker's steady state
as ``adcskit design knowledge`` predicts it; the design command's exits."""

import json
import subprocess
import sys
import tomllib

import numpy as np
import pytest

import adcskit
from adcskit.analysis.knowledge import knowledge_budget
from adcskit.scenario import load_scenario, scenario_from_dict, to_toml


@pytest.fixture(scope="module")
def preset_run():
    data = tomllib.loads(to_toml(load_scenario("cubesat-3u-mekf")))
    data["simulation"]["duration_s"] = 1200.0
    sc = scenario_from_dict(data)
    return sc, adcskit.run(sc)


def test_sun_safe_then_star_tracker_knowledge(preset_run):
    sc, ds = preset_run
    st = ds["st_valid"].values.astype(bool)
    est = ds["est_valid"].values.astype(bool)
    assert est[0] and not st[0]  # initialised by QUEST of magnetometer and Sun
    assert st[-300:].all()  # the tracker has acquired by the last five minutes
    err, sigma = ds["att_error_est_deg"].values, ds["sigma_att_deg"].values
    blind = ~st & est & (ds["time"].values > 60)
    assert blind.sum() > 200
    assert np.mean(np.abs(err[blind]) <= 3 * sigma[blind]) >= 0.95
    # the magnetometer's R is its noise (100 nT / |B|): the mean NIS of its updates is near
    # its 2 dof (chi-square: mean 2, sigma 2 / sqrt(n) over n updates; 0.25 when the filter
    # also assumed a 0.5 deg white field error while the true field is on board)
    used = ds["est_updated_magnetometer"].values.astype(bool) & blind
    nis = ds["est_nis_magnetometer"].values[used]
    assert used.sum() > 200
    assert abs(nis.mean() - 2.0) < 4 * 2.0 / np.sqrt(used.sum()), nis.mean()
    # with the tracker: its analytic steady state in body axes (the magnetometer and Sun add
    # ~2e-4 of its information: (10 arcsec / 0.2 deg)^2)
    expected = knowledge_budget(sc)["star_tracker"]["sigma_att_body_deg"]
    np.testing.assert_allclose(sigma[-1], expected, rtol=0.05)
    assert np.mean(np.abs(err[-300:]) <= 3 * sigma[-300:]) >= 0.95


def _design(*args):
    return subprocess.run([sys.executable, "-m", "adcskit.cli", "design", "knowledge", *args],
                          capture_output=True, text=True, timeout=300)


def test_design_knowledge_cli(tmp_path):
    proc = _design("--preset", "cubesat-3u-mekf", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert set(out) == {"gyro", "star_tracker", "magnetometer_sun"}
    # the tracker's cross-boresight axes see its 10 arcsec, the roll axis its 70
    post = out["star_tracker"]["sigma_att_post_arcsec"]
    assert post[0] == pytest.approx(post[1]) and post[2] > 2 * post[0]
    proc = _design("--preset", "compass1-detumble-ideal")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: sensors.gyro")


def test_run_report_shows_knowledge_with_three_sigma(preset_run, tmp_path):
    from adcskit.report.run_report import write_run
    from adcskit.results.metrics import summary

    sc, ds = preset_run
    out = summary(ds, sc)
    # summary.json: the consistency of this run's estimate per mode (one mode here)
    valid = ds["est_valid"].values.astype(bool)
    within = np.abs(ds["att_error_est_deg"].values) <= 3 * ds["sigma_att_deg"].values
    knowledge = out["knowledge"]["mode 1"]
    assert knowledge["runs_max"] == 1 and knowledge["samples"] == valid.sum()
    np.testing.assert_allclose(knowledge["within_3_sigma"], within[valid].mean(0), rtol=1e-12)
    assert knowledge["sensors"]["star_tracker"]["nis_dof"] == 3
    written = write_run(ds, sc, out, tmp_path)
    assert "knowledge.png" in written and (tmp_path / "knowledge.png").stat().st_size > 10_000
    assert "alt='knowledge'" in (tmp_path / "report.html").read_text()  # embedded
    import xarray as xr

    back = xr.open_dataset(tmp_path / "results.nc")
    assert back["P_est"].dims == ("time", "error_state", "error_state_col")
    assert back["att_error_est_deg"].attrs["units"] == "deg"


def _biased(duration_s, sigma_nt):
    data = tomllib.loads(to_toml(load_scenario("cubesat-3u-mekf")))
    data["simulation"]["duration_s"] = duration_s
    data["sensors"]["magnetometer"]["bias_nt"] = list(MAGNETOMETER_BIAS_NT)
    data["fsw"]["mekf"]["magnetometer_bias_sigma_nt"] = sigma_nt
    return adcskit.run(scenario_from_dict(data))


MAGNETOMETER_BIAS_NT = (400.0, -300.0, 500.0)  # against 100 nT of noise


def test_a_magnetometer_bias_is_estimated_as_three_more_states():
    """fsw.mekf.magnetometer_bias_sigma_nt: the bias as random-constant states (H = (I - u
    u^T) / |b|). Against the bias simulated: its estimate within 3 sigma, its sigma well below
    the 500 nT prior once the tracker sees, the magnetometer's NIS at its 2 dof; without the
    states the same sensor's NIS is far above it while the tracker holds the attitude (the
    bias is 3-5 sigma of the noise; before, with the magnetometer and one sun head alone, the
    attitude estimate takes up most of it)."""
    ds = _biased(1200.0, 500.0)
    truth = np.asarray(MAGNETOMETER_BIAS_NT) * 1e-9
    est, sigma = ds["magnetometer_bias_est"].values, ds["sigma_magnetometer_bias_est"].values
    tracked = ds["st_valid"].values.astype(bool)
    assert tracked[-300:].all()
    assert np.mean(np.abs(est[tracked] - truth) <= 3 * sigma[tracked]) >= 0.95
    assert np.all(sigma[-1] < 0.5 * 500e-9) and np.all(np.abs(est[-1] - truth) < 150e-9)
    used = ds["est_updated_magnetometer"].values.astype(bool) & tracked
    nis = ds["est_nis_magnetometer"].values[used]
    assert abs(nis.mean() - 2.0) < 4 * 2.0 / np.sqrt(used.sum()), nis.mean()
    without = _biased(1200.0, 0.0)  # once the tracker holds the attitude
    assert "magnetometer_bias_est" not in without
    used = without["est_updated_magnetometer"].values.astype(bool) & tracked
    assert without["est_nis_magnetometer"].values[used].mean() > 5.0


MAGNETOMETER_SCALE = (0.012, -0.010, 0.004)  # 1 % of ~30000 nT: 3 sigma of the 100 nT noise
SCALE_SIGMA = 0.02  # the prior of each axis


def _scaled(duration_s, sigma, scale=MAGNETOMETER_SCALE):
    data = tomllib.loads(to_toml(load_scenario("cubesat-3u-mekf")))
    data["simulation"]["duration_s"] = duration_s
    data["sensors"]["magnetometer"]["scale_factor"] = list(scale)
    data["fsw"]["mekf"]["magnetometer_scale_sigma"] = sigma
    return adcskit.run(scenario_from_dict(data))


def _blind_within_3_sigma(ds):
    """Per axis, the fraction of the samples where the tracker is blind (after the first
    minute) with the attitude error within 3 sigma, and the magnetometer's NIS there."""
    blind = ~ds["st_valid"].values.astype(bool) & ds["est_valid"].values.astype(bool) & (
        ds["time"].values > 60)
    err, sigma = ds["att_error_est_deg"].values[blind], ds["sigma_att_deg"].values[blind]
    used = ds["est_updated_magnetometer"].values.astype(bool) & blind
    return np.mean(np.abs(err) <= 3 * sigma, 0), ds["est_nis_magnetometer"].values[used]


def test_a_magnetometer_scale_error_is_estimated_as_three_more_states():
    """fsw.mekf.magnetometer_scale_sigma: the scale-factor error s of b_meas = (1 + s) * b +
    noise as random-constant states (H_s = (I - u u^T) diag(u / (1 + s^))). Against the one
    simulated: each axis within 3 sigma at 95 % of the tracked samples; the attitude within 3
    sigma at 99 % of the samples while the tracker is blind (magnetometer and one sun head);
    the magnetometer's NIS at its 2 dof in both phases; the common scale, which does not turn
    the direction, keeps its prior: each axis's sigma at the end is the prior's share along
    1 + s^, sigma_s (1 + s^_i) / |1 + s^| (the differences learned, within 10 % of it); without
    the states the same sensor's NIS is far above 2 while the tracker holds the attitude."""
    ds = _scaled(1200.0, SCALE_SIGMA)
    est, sigma = ds["magnetometer_scale_est"].values, ds["sigma_magnetometer_scale_est"].values
    truth = np.asarray(MAGNETOMETER_SCALE)
    tracked = ds["st_valid"].values.astype(bool)
    assert tracked[-300:].all()
    assert np.all(np.mean(np.abs(est[tracked] - truth) <= 3 * sigma[tracked], 0) >= 0.95)
    within, nis = _blind_within_3_sigma(ds)
    assert np.all(within >= 0.99), within
    assert abs(nis.mean() - 2.0) < 4 * 2.0 / np.sqrt(nis.size), nis.mean()
    used = ds["est_updated_magnetometer"].values.astype(bool) & tracked
    nis = ds["est_nis_magnetometer"].values[used]
    assert abs(nis.mean() - 2.0) < 4 * 2.0 / np.sqrt(used.sum()), nis.mean()
    common = SCALE_SIGMA * (1 + est[-1]) / np.linalg.norm(1 + est[-1])
    assert np.all(sigma[-1] >= 0.99 * common) and np.all(sigma[-1] <= 1.1 * common), (
        sigma[-1], common)
    without = _scaled(1200.0, 0.0)
    assert "magnetometer_scale_est" not in without
    used = without["est_updated_magnetometer"].values.astype(bool) & tracked
    assert without["est_nis_magnetometer"].values[used].mean() > 5.0


def test_scale_states_without_a_scale_error_stay_consistent_while_the_tracker_is_blind():
    """The states with nothing to find (no scale simulated): the attitude within 3 sigma at
    99 % of the blind samples and the scale estimate within 3 sigma of zero at 99 % of all
    (H_s on the measured direction, whose noise enters diag(u) and correlates with the
    innovation, took the attitude to 7 sigma here)."""
    ds = _scaled(700.0, SCALE_SIGMA, scale=(0.0, 0.0, 0.0))
    within, nis = _blind_within_3_sigma(ds)
    assert np.all(within >= 0.99), within
    assert abs(nis.mean() - 2.0) < 4 * 2.0 / np.sqrt(nis.size), nis.mean()
    est, sigma = ds["magnetometer_scale_est"].values, ds["sigma_magnetometer_scale_est"].values
    valid = ds["est_valid"].values.astype(bool)
    assert np.all(np.mean(np.abs(est[valid]) <= 3 * sigma[valid], 0) >= 0.99)
