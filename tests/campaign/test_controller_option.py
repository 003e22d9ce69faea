"""--controller package.module:factory: a user's controller in runs and campaigns."""

import sys
import textwrap

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from adcskit import run_batch
from adcskit.campaign import run_campaign
from adcskit.cli import app
from adcskit.controller import load_controller
from adcskit.scenario import scenario_from_dict

MODULE = textwrap.dedent('''
    import jax.numpy as jnp

    class Hold:
        """A user's controller: a fixed dipole request."""
        def init(self):
            return {}
        def step(self, state, readings, refs):
            return state, {"m_req": jnp.array([0.01, -0.02, 0.005])}

    def make():
        return Hold()
''')


@pytest.fixture
def user_module(tmp_path, monkeypatch):
    (tmp_path / "my_fsw.py").write_text(MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "my_fsw:make"
    sys.modules.pop("my_fsw", None)


def short():
    return scenario_from_dict({
        "epoch_utc": "2005-11-14T04:09:31Z",
        "spacecraft": {"inertia_kg_m2": [1.98e-3, 2.10e-3, 1.88e-3]},
        "orbit": {"model": "kepler", "semi_major_axis_km": 7070.8, "eccentricity": 0.0,
                  "inclination_deg": 98.18, "raan_deg": 0.0, "arg_perigee_deg": 0.0,
                  "true_anomaly_deg": 0.0},
        "initial": {"w_bn_body_rad_s": [0.05, 0.0, 0.0]},
        "simulation": {"step_s": 0.1, "duration_s": 30.0, "log_interval_s": 1.0},
        "fsw": {"controller": "none", "period_s": 0.5},
        "actuators": {"magnetorquer": {"max_dipole_am2": 0.052}},  # Giesselmann Table 4.3
        "dispersions": {"initial.w_bn_body_rad_s": {"distribution": "uniform", "low": -0.1,
                                                    "high": 0.1, "apply": "set"}},
    })


def test_campaign_with_a_user_controller_equals_its_batch(user_module, tmp_path):
    summary = run_campaign(short(), 3, tmp_path / "mc", chunk=2, controller=user_module)
    assert summary["failed"] == 0
    batch = run_batch(short(), [0, 1, 2], controller=load_controller(user_module))
    with xr.open_dataset(tmp_path / "mc" / "campaign.nc", engine="h5netcdf") as ds:
        final = ds["final_body_rate_rad_s"].values
        dipole = ds["dipole_max_am2_x"].values
    # the commanded dipole is the user's 0.01 A m^2 on x, within the 0.052 limit, every run
    np.testing.assert_allclose(dipole, 0.01, rtol=1e-12)
    np.testing.assert_allclose(batch["m_cmd"].values[:, -1], [[0.01, -0.02, 0.005]] * 3,
                               rtol=1e-12)
    np.testing.assert_allclose(final, np.linalg.norm(batch["w_bn_body"].values[:, -1], axis=-1),
                               rtol=1e-12)


@pytest.mark.parametrize("spec, words", [("nomodule", "expected package.module:factory"),
                                         ("no_such_module_xyz:make", "cannot import"),
                                         ("json:no_such_factory", "no callable"),
                                         ("os:system", "built-in function"),
                                         ("math:sqrt", "built-in function"),
                                         ("json:dumps", "calling dumps() failed (TypeError")])
def test_bad_controller_spec_is_one_line(spec, words, tmp_path):
    res = CliRunner().invoke(app, ["run", "compass1-detumble-ideal", "--out", str(tmp_path),
                                   "--quiet", "--controller", spec])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and "--controller" in lines[0]


def test_a_module_in_the_current_folder_is_found_as_python_dash_m_finds_it(tmp_path,
                                                                           monkeypatch):
    """The `adcskit` script does not put the current folder on the import path; --controller
    looks there first, as `python -m` would."""
    import os

    (tmp_path / "fsw_here.py").write_text(MODULE)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", os.getcwd())])
    try:
        controller = load_controller("fsw_here:make")
    finally:
        sys.modules.pop("fsw_here", None)
    assert type(controller).__name__ == "PythonController"  # the module's Hold, wrapped
    res = CliRunner().invoke(app, ["run", "--help"])
    assert "current folder first" in " ".join(res.output.split())
