"""The component contract: a toy sensor and a toy disturbance, defined in this file alone,
registered with one line each, run in a scenario and found in results.nc; the Signals' dims
against what the loop logs."""

from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr

from adcskit import components, run
from adcskit._pytree import pytree_dataclass, static
from adcskit.component import Disturbance, Sensor, Signal
from adcskit.results.dataset import write_netcdf
from adcskit.results.metrics import summary
from adcskit.scenario import ScenarioError, scenario_from_dict, to_toml
from adcskit.scenario.common import Strict, Vector3


class ToySensorTable(Strict):
    """A rate sensor about body x with a gain (test only)."""

    gain: float = 2.0
    noise_rad_s: float = 0.0
    rate_hz: float = 5.0


@pytree_dataclass
class ToyRateSensor(Sensor):
    gain: float
    noise_rad_s: float
    period_steps: int = static(1)
    phase_steps: int = static(0)

    stream: ClassVar[str] = "toy_rate"
    signals: ClassVar = (Signal("toy_rate", "rad/s", "gain times the body rate about x"),)

    @classmethod
    def from_config(cls, table, clock, scenario):
        return cls(table.gain, table.noise_rad_s, period_steps=clock.steps(1 / table.rate_hz))

    def init(self):
        return {"toy_rate": jnp.zeros(())}

    def measure(self, state, key, truth):
        noise = self.noise_rad_s * jax.random.normal(key, ())
        return {"toy_rate": self.gain * truth.w_bn_body[0] + noise}


class ToyTorqueTable(Strict):
    """A constant body-fixed torque (test only)."""

    torque_nm: Vector3


@pytree_dataclass
class ConstantTorque(Disturbance):
    torque_body_nm: jnp.ndarray

    name: ClassVar[str] = "toy"
    signals: ClassVar = (Signal("torque_toy", "N m", "a constant body-fixed torque", ("axis",)),)

    @classmethod
    def from_config(cls, table, clock, scenario):
        return cls(jnp.asarray(table.torque_nm))

    def torque(self, truth):
        return self.torque_body_nm


@pytest.fixture
def toys():
    components.register("sensor", "sensors.toy", ToyRateSensor, table=ToySensorTable)
    components.register("disturbance", "environment.toy", ConstantTorque, table=ToyTorqueTable)
    yield
    components.unregister("sensors.toy")
    components.unregister("environment.toy")


def scenario(**tables):
    return scenario_from_dict({
        "epoch_utc": "2005-11-14T04:09:31Z",
        "spacecraft": {"inertia_kg_m2": [2.0, 3.0, 4.0]},
        "orbit": {"model": "kepler", "semi_major_axis_km": 7070.8, "eccentricity": 0.0,
                  "inclination_deg": 98.18, "raan_deg": 0.0, "arg_perigee_deg": 0.0,
                  "true_anomaly_deg": 0.0},
        "environment": {"gravity_gradient": False, **tables.get("environment", {})},
        "sensors": tables.get("sensors", {}),
        "simulation": {"step_s": 0.1, "duration_s": 20.0, "log_interval_s": 0.1},
        "fsw": {"controller": "none", "period_s": 0.5},
    })


def test_toy_components_run_and_log(toys, tmp_path):
    sc = scenario(sensors={"toy": {"gain": 2.0, "rate_hz": 5.0}},
                  environment={"toy": {"torque_nm": [1e-3, 0.0, 0.0]}})
    ds = run(sc)
    path = tmp_path / "results.nc"
    write_netcdf(ds, path)
    back = xr.open_dataset(path, engine="h5netcdf")
    assert back["toy_rate"].attrs["units"] == "rad/s"
    assert back["torque_toy"].attrs["source"] == "toy"
    # a torque along a principal axis from rest: w_x = T t / I_x exactly (no gyroscopic term)
    t = (back["time"].values - back["time"].values[0]) / np.timedelta64(1, "s")  # CF: UTC
    np.testing.assert_allclose(back["w_bn_body"].values[:, 0], 1e-3 * t / 2.0, rtol=1e-12,
                               atol=1e-18)
    np.testing.assert_array_equal(back["w_bn_body"].values[:, 1:], 0.0)
    # the sensor samples every 2 steps (5 Hz at 0.1 s) and holds its reading in between
    w_x, toy = back["w_bn_body"].values[:, 0], back["toy_rate"].values
    np.testing.assert_allclose(toy[::2], 2.0 * w_x[::2], rtol=1e-12)
    np.testing.assert_array_equal(toy[1::2], toy[::2][: len(toy[1::2])])
    assert summary(ds, sc)["disturbance_max_nm"]["toy"] == pytest.approx(1e-3, rel=1e-12)


def test_toy_tables_are_validated_and_round_trip(toys):
    sc = scenario(sensors={"toy": {"gain": 3.0}})
    assert "[sensors.toy]" in to_toml(sc)
    assert scenario_from_dict(sc.model_dump(mode="json", exclude_none=True)) == sc
    with pytest.raises(ScenarioError, match=r"sensors\.toy\.gainn: unknown key"):
        scenario(sensors={"toy": {"gainn": 3.0}})


def test_unregistered_table_is_an_unknown_key():
    with pytest.raises(ScenarioError, match=r"sensors\.toy: unknown key"):
        scenario(sensors={"toy": {"gain": 3.0}})


def test_a_scenario_builds_after_a_table_used_in_one_is_removed():
    """The schema's record of which fields hold tables forgets a removed table."""
    components.register("sensor", "sensors.toy", ToyRateSensor, table=ToySensorTable)
    try:
        scenario(sensors={"toy": {"gain": 3.0}})
    finally:
        components.unregister("sensors.toy")
    assert "toy" not in type(scenario().sensors).model_fields


# --- signals: the dims each declares ------------------------------------------------------
SIZES = {"axis": 3, "q_index": 4, "error_state": 6, "error_state_col": 6}


@pytest.mark.parametrize("preset", ["cubesat-3u-mekf", "microsat-mission"])
def test_signals_declare_the_dims_the_loop_logs(preset):
    """Every logged variable is declared, and its Signal's dims match the shape of one sample
    (eval_shape of the loop's outputs: no run); the two presets hold every registered
    component."""
    from adcskit.scenario import load_scenario
    from adcskit.simulate import prepare

    sc = load_scenario(preset)
    sc.simulation = sc.simulation.model_copy(update={"duration_orbits": None,
                                                     "duration_s": 60.0})
    prep = prepare(sc)
    model = prep.model
    shapes = jax.eval_shape(lambda s: model.outputs(model.before_step(s, prep.eph), prep.eph),
                            prep.initial_state())
    assert set(shapes) <= set(prep.signals)
    n_wheels = sum(a.axes_body.shape[0] for a in model.actuators if hasattr(a, "axes_body"))
    for name, shape in shapes.items():
        dims = prep.signals[name][0].dims
        assert len(dims) == len(shape.shape), name
        for dim, size in zip(dims, shape.shape, strict=True):
            assert size == {**SIZES, "wheel": n_wheels}[dim], (name, dim)


def test_the_two_presets_hold_every_registered_component():
    from adcskit.build import loop_clock
    from adcskit.scenario import load_scenario

    built = set()
    for preset in ("cubesat-3u-mekf", "microsat-mission"):
        sc = load_scenario(preset)
        built |= {type(c) for part in components.build_components(sc, loop_clock(sc)).values()
                  for c in part}
    assert built == {entry.cls for entry in components.REGISTRY}


class PairTable(Strict):
    """Two channels of the body rate (test only)."""


@pytree_dataclass
class ToyPairSensor(Sensor):
    period_steps: int = static(1)
    phase_steps: int = static(0)

    stream: ClassVar[str] = "toy_pair"
    signals: ClassVar = (Signal("toy_pair", "rad/s", "body rates x and y", ("channel",)),)

    @classmethod
    def from_config(cls, table, clock, scenario):
        return cls()

    def init(self):
        return {"toy_pair": jnp.zeros(2)}

    def measure(self, state, key, truth):
        return {"toy_pair": truth.w_bn_body[:2]}


@pytree_dataclass
class ToyPairMisdeclared(ToyPairSensor):
    signals: ClassVar = (Signal("toy_pair", "rad/s", "body rates x and y"),)  # dims missing


@pytest.mark.parametrize("cls", [ToyPairSensor, ToyPairMisdeclared])
def test_the_dataset_takes_its_dims_from_the_signals(cls):
    components.register("sensor", "sensors.toy_pair", cls, table=PairTable)
    try:
        sc = scenario(sensors={"toy_pair": {}})
        sc.simulation = sc.simulation.model_copy(update={"duration_s": 1.0})
        if cls is ToyPairMisdeclared:
            with pytest.raises(ValueError, match=r"^signal 'toy_pair' declares the dims \(\) "
                                                 r"of one sample but logs samples of shape "
                                                 r"\(2,\)$"):
                run(sc)
            return
        ds = run(sc)
    finally:
        components.unregister("sensors.toy_pair")
    assert ds["toy_pair"].dims == ("time", "channel")
    assert "channel" not in ds.coords  # a dimension without coordinates
