"""``adcskit design pd-gains``: the gains and the response figures against the second-order
solution."""

import json
import subprocess
import sys

import numpy as np
import pytest

from adcskit.synthesis.pointing_gains import pd_gains


def response(wn, zeta, t):
    """theta(t) / theta0 of theta'' + 2 zeta wn theta' + wn^2 theta = 0 from rest (zeta < 1)."""
    wd = wn * np.sqrt(1 - zeta**2)
    return np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))


@pytest.mark.parametrize("zeta", [0.3, 0.7, 0.9])
def test_overshoot_and_settle_time_bound_the_second_order_solution(zeta):
    wn = 0.05
    out = pd_gains([0.033, 0.034, 0.007], wn, zeta)
    np.testing.assert_allclose(np.diag(out["kp_nm"]), 2 * wn**2 * np.array([0.033, 0.034, 0.007]))
    np.testing.assert_allclose(np.diag(out["kd_nm_s"]), 2 * zeta * wn * np.array([0.033, 0.034,
                                                                                   0.007]))
    t = np.linspace(0, 2000, 400001)
    x = response(wn, zeta, t)
    assert -x.min() == pytest.approx(out["overshoot_pct"] / 100, rel=1e-6)
    last_out = t[np.abs(x) > 0.02].max()  # last time outside the 2 % band
    assert last_out <= out["settle_time_2pct_s"] <= 1.6 * last_out


def test_cli_prints_the_gains_of_the_file_and_refuses_bad_input(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('base = "microsat-mission"\n')

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "adcskit.cli", "design", "pd-gains", *args],
                              capture_output=True, text=True, timeout=300)

    proc = cli("--file", str(path), "--wn", "0.1", "--zeta", "0.7", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    # the deployed inertia of the preset: I_xx = 22.9724 kg m^2
    assert out["kp_nm"][0][0] == pytest.approx(2 * 0.1**2 * 22.9724, rel=1e-12)
    assert out["kd_nm_s"][1][1] == pytest.approx(2 * 0.7 * 0.1 * 7.7770, rel=1e-12)
    for args, field in ((["--wn", "0", "--zeta", "0.7"], "--wn"),
                        (["--wn", "0.1", "--zeta", "-1"], "--zeta")):
        proc = cli("--file", str(path), *args)
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and field in proc.stderr
