"""Earth orientation past the IERS table: extrapolated, said once, refused only before UTC."""

import warnings

import numpy as np
import pytest

from adcskit.ephemeris import time as tm

CUTS_MJD = [51544.0, 55000.0, 57000.0, 58484.0, 59000.0, 59580.0]  # 2000 .. 2022


@pytest.mark.parametrize("cut", CUTS_MJD)
def test_extrapolation_predicts_published_values_two_years_on(cut):
    """The table cut at a past date predicts the IERS values 730 days later within the bound
    the module states: 0.35 s of UT1-UTC (5 arcsec of Earth rotation), 0.25 arcsec of pole."""
    mjd, ut1_tai, xp, yp = tm._iers_table()
    known = mjd <= cut
    later = cut + 730.0
    ut1, x_p, y_p = tm.extrapolated_orientation(mjd[known], ut1_tai[known], xp[known],
                                                yp[known], later)
    arcsec = np.pi / 180 / 3600
    assert abs(ut1 - np.interp(later, mjd, ut1_tai)) < 0.35
    assert abs(x_p - np.interp(later, mjd, xp)) < 0.25 * arcsec
    assert abs(y_p - np.interp(later, mjd, yp)) < 0.25 * arcsec


def test_inside_the_table_is_plain_interpolation():
    mjd, ut1_tai, xp, yp = tm._iers_table()
    q = np.linspace(mjd[0], mjd[-1], 997)
    ut1, x_p, _ = tm.extrapolated_orientation(mjd, ut1_tai, xp, yp, q)
    assert np.array_equal(ut1, np.interp(q, mjd, ut1_tai))
    assert np.array_equal(x_p, np.interp(q, mjd, xp))


def test_a_date_past_the_table_warns_and_stays_continuous():
    last = tm.iers_range_mjd()[1]
    tm._WARNED.clear()  # once per process: an earlier test may have used it up
    with pytest.warns(tm.EarthOrientationExtrapolated, match="epoch_utc"):
        dut1, x_p, _ = tm.earth_orientation(np.array([last - 1e-6, last + 1e-6, last + 800]))
    assert abs(dut1[1] - dut1[0]) < 1e-6 and x_p[1] == x_p[2]
    assert np.all(np.abs(dut1) < 0.9)  # UTC keeps |UT1-UTC| < 0.9 s (leap seconds)


def test_inside_the_table_there_is_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tm.earth_orientation(np.array([60000.0]))


def test_before_utc_is_refused():
    with pytest.raises(tm.TimeRangeError, match="before 1960-01-01 UTC"):
        tm.parse_epoch("1959-12-31T00:00:00Z")
    assert not tm.orientation_extrapolated("2020-01-01T00:00:00Z", 86400.0)
    assert tm.orientation_extrapolated("2028-06-01T00:00:00Z", 60.0)


def _cli(*args):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "adcskit.cli", *args], capture_output=True,
                          text=True, timeout=300)


def test_a_2028_launch_runs_with_one_warning_line(tmp_path):
    import xarray as xr

    path = tmp_path / "future.toml"
    path.write_text('base = "compass1-detumble-ideal"\nepoch_utc = "2028-06-01T00:00:00Z"\n'
                    "[simulation]\nduration_s = 20.0\n")
    proc = _cli("run", str(path), "--out", str(tmp_path / "out"), "--quiet")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: epoch_utc: dates outside the IERS")
    with xr.open_dataset(tmp_path / "out" / "results.nc") as ds:
        assert "extrapolated" in ds.attrs["earth_orientation"]


def test_a_date_before_utc_exits_2_naming_epoch_utc(tmp_path):
    path = tmp_path / "old.toml"
    path.write_text('base = "compass1-detumble-ideal"\nepoch_utc = "1955-06-01T00:00:00Z"\n')
    proc = _cli("show", str(path))
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "error: epoch_utc = '1955-06-01T00:00:00Z': before 1960-01-01 UTC, where UTC is "
        "undefined; expected a date from 1960 on"]


def test_a_2028_campaign_warns_once_not_per_worker(tmp_path):
    path = tmp_path / "future.toml"
    path.write_text('base = "compass1-detumble-ideal"\nepoch_utc = "2028-06-01T00:00:00Z"\n'
                    "[simulation]\nstep_s = 0.5\nduration_s = 20.0\nlog_interval_s = 10.0\n")
    proc = _cli("campaign", str(path), "--runs", "2", "--chunk", "1", "-j", "2", "--out",
                str(tmp_path / "mc"), "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.strip().splitlines() == [
        "warning: " + tm.extrapolation_note()]


@pytest.mark.parametrize("command", [["show"], ["design", "bdot-gain", "--file"]])
def test_a_date_past_igrf_is_one_line_naming_epoch_utc(tmp_path, command):
    """Refused when the scenario loads (before, a gain left out was computed from the IGRF
    dipole at epoch, outside IGRF-14 in 2031, and a run failed in its ephemeris)."""
    from adcskit.scenario import load_scenario
    from adcskit.scenario.loading import _write_table

    data = load_scenario("compass1-detumble-ideal").model_dump(mode="json", exclude_none=True)
    data["epoch_utc"] = "2031-06-01T00:00:00Z"
    data["fsw"]["bdot"].pop("gain")
    lines = []
    _write_table(data, [], lines)
    path = tmp_path / "y2031.toml"
    path.write_text("\n".join(lines) + "\n")
    proc = _cli(*command, str(path))
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "error: epoch_utc = '2031-06-01T00:00:00Z': environment.igrf_model = \"IGRF-14\" ends "
        "on 2030-01-01; expected an earlier epoch"]
