"""``adcskit run`` of a pointing preset: what results.nc, summary.json and the plots carry."""

import json
import subprocess
import sys

import xarray as xr


def test_run_writes_the_pointing_signals_metrics_and_plot(tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text('base = "cubesat-6u-target"\n[simulation]\nduration_s = 30.0\n')
    proc = subprocess.run([sys.executable, "-m", "adcskit.cli", "run", str(scenario), "--out",
                           str(tmp_path / "out")], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = tmp_path / "out"
    with xr.open_dataset(out / "results.nc") as ds:
        for name in ("pointing_error_deg", "attitude_error_deg", "wheel_speed", "h_wheels",
                     "mode"):
            assert name in ds, name
        assert ds["h_wheels"].attrs["units"] == "N m s"
        assert ds.sizes["wheel"] == 4
    summary = json.loads((out / "summary.json").read_text())["pointing"]
    assert summary["slews"][0]["start_s"] == 0.0
    assert summary["pointing_error_deg"]["max"] < summary["pointing_requirement_deg"]
    assert (out / "pointing.png").stat().st_size > 10_000
