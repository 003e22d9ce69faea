"""The component contract: a toy sensor, a toy disturbance and toy actuators (one spinning),
defined in this file alone, registered with one line each, run in a scenario and found in
results.nc; the Signals' dims against what the loop logs; the loop's command check."""

from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr

from adcskit import components, run
from adcskit._pytree import pytree_dataclass, static
from adcskit.component import (
    Actuator,
    Disturbance,
    Sensor,
    Signal,
    SpinningActuator,
    missing_spinning_members,
)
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
        "actuators": tables.get("actuators", {}),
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


# --- actuators: the command check, a spinning device --------------------------------------
class ToyThrusterTable(Strict):
    """Thrusters that give the commanded body torque (test only)."""

    max_torque_nm: float = 1.0


@pytree_dataclass
class ToyThrusters(Actuator):
    max_torque_nm: float

    stream: ClassVar[str] = "toy_thrusters"
    command_key: ClassVar[str] = "thrust_torque"
    signals: ClassVar = (Signal("thrust_body", "N m", "thrusters' torque, body axes", ("axis",)),)

    @classmethod
    def from_config(cls, table, clock, scenario):
        return cls(table.max_torque_nm)

    def init(self):
        return {"thrust_body": jnp.zeros(3)}

    def command(self, state, request, key, dt):
        return {"thrust_body": jnp.clip(request, -self.max_torque_nm, self.max_torque_nm)}

    def advance(self, state, spin, step, h):
        return state, state["thrust_body"]

    def torque(self, effective, truth):
        return effective


class ToyFlywheelTable(Strict):
    """One rotor along body x (test only)."""

    rotor_inertia_kg_m2: float = 1e-3
    initial_speed_rad_s: float = 0.0


@pytree_dataclass
class ToyFlywheel(SpinningActuator):
    rotor_inertia_kg_m2: float
    initial_speed_rad_s: jnp.ndarray  # (1,)

    stream: ClassVar[str] = "toy_flywheel"
    command_key: ClassVar[str] = "flywheel_torque"
    signals: ClassVar = (Signal("flywheel_speed", "rad/s", "rotor speed", ("flywheel",)),)
    axis: ClassVar = np.array([1.0, 0.0, 0.0])

    @classmethod
    def from_config(cls, table, clock, scenario):
        return cls(table.rotor_inertia_kg_m2, jnp.full(1, table.initial_speed_rad_s))

    def init(self):
        return {"cmd": jnp.zeros(1)}

    def command(self, state, request, key, dt):
        return {"cmd": jnp.reshape(request, (1,))}

    def advance(self, state, spin, step, h):
        return state, state["cmd"]

    def momentum_body(self, speed):
        return self.rotor_inertia_kg_m2 * speed[0] * self.axis

    def spin_rate(self, effective):
        return effective / self.rotor_inertia_kg_m2

    def momentum_rate_body(self, effective):
        return effective[0] * self.axis

    def log(self, state, truth, spin=None):
        return {"flywheel_speed": spin}


class Commands:
    """A user's controller sending the same commands at every call."""

    def __init__(self, **commands):
        self.commands = tuple((k, tuple(v)) for k, v in commands.items())

    def init(self):
        return {}

    def step(self, state, readings, refs):
        return state, {k: jnp.asarray(v) for k, v in self.commands}

    def __hash__(self):
        return hash(self.commands)


@pytest.fixture
def thrusters():
    components.register("actuator", "actuators.toy_thrusters", ToyThrusters,
                        table=ToyThrusterTable)
    yield
    components.unregister("actuators.toy_thrusters")


def test_a_users_actuator_takes_its_command(thrusters):
    sc = scenario(actuators={"toy_thrusters": {"max_torque_nm": 1e-3}})
    ds = run(sc, controller=Commands(thrust_torque=[2e-3, 0.0, 0.0]))  # clipped to 1e-3
    t = ds["time"].values
    assert ds["thrust_body"].dims == ("time", "axis")
    np.testing.assert_array_equal(ds["thrust_body"].values[:, 0], 1e-3)
    np.testing.assert_allclose(ds["w_bn_body"].values[:, 0], 1e-3 * t / 2.0, rtol=1e-12,
                               atol=1e-18)


def test_commands_known_from_the_registry(thrusters):
    """A registered actuator's command is known whether this spacecraft has it or not (then
    ignored); a command no registered actuator takes is refused in one line."""
    from adcskit.build import build_model

    assert components.command_keys() == ("m_req", "wheel_torque", "thrust_torque")
    model = build_model(scenario(), controller=Commands())  # no thrusters on board
    assert not any(isinstance(a, ToyThrusters) for a in model.actuators)
    model.check_commands({"thrust_torque": 0, "m_req": 0, "wheel_torque": 0, "deploy": 0})
    with pytest.raises(ValueError) as err:
        model.check_commands({"thrust_torgue": 0})
    assert str(err.value) == (
        "controller command 'thrust_torgue': no actuator takes it; expected any of "
        "['deploy', 'm_req', 'thrust_torque', 'wheel_torque']")
    ds = run(scenario(), controller=Commands(thrust_torque=[1e-3, 0.0, 0.0]))
    np.testing.assert_array_equal(ds["w_bn_body"].values, 0.0)  # nothing takes it: no torque


def test_an_unregistered_actuators_command_is_refused():
    from adcskit.build import build_model

    model = build_model(scenario(), controller=Commands())
    with pytest.raises(ValueError, match=r"^controller command 'thrust_torque': no actuator"):
        model.check_commands({"thrust_torque": 0})


def test_a_users_spinning_actuator_exchanges_momentum():
    """A rotor along x spun up from rest by a constant motor torque tau: Omega = tau t / J,
    and the body turns the other way, w_x = -tau t / I_x (the total momentum stays zero)."""
    components.register("actuator", "actuators.toy_flywheel", ToyFlywheel,
                        table=ToyFlywheelTable)
    try:
        ds = run(scenario(actuators={"toy_flywheel": {"rotor_inertia_kg_m2": 1e-3}}),
                 controller=Commands(flywheel_torque=[1e-4]))
    finally:
        components.unregister("actuators.toy_flywheel")
    t = ds["time"].values
    assert ds["flywheel_speed"].dims == ("time", "flywheel")
    np.testing.assert_allclose(ds["flywheel_speed"].values[:, 0], 1e-4 * t / 1e-3, rtol=1e-12)
    np.testing.assert_allclose(ds["w_bn_body"].values[:, 0], -1e-4 * t / 2.0, rtol=1e-9,
                               atol=1e-18)


def test_the_spinning_contract_is_checked_at_registration():
    from adcskit.actuators.reaction_wheel import ReactionWheels

    assert issubclass(ReactionWheels, SpinningActuator) and ReactionWheels.spins
    assert missing_spinning_members(ReactionWheels) == []

    class NoMomentum(ToyFlywheel):
        momentum_body = SpinningActuator.momentum_body

    with pytest.raises(TypeError, match=r"^NoMomentum: a SpinningActuator defines "
                                        r"momentum_body$"):
        components.register("actuator", "actuators.toy_flywheel", NoMomentum)

    class NotASpinner(ToyThrusters):
        spins = True

    with pytest.raises(TypeError, match=r"^NotASpinner: spins = True without deriving"):
        components.register("actuator", "actuators.toy_flywheel", NotASpinner)
    assert not any(e.path == "actuators.toy_flywheel" for e in components.REGISTRY)
    with pytest.raises(NotImplementedError, match=r"^NoMomentum\.momentum_body"):
        NoMomentum(1e-3, jnp.zeros(1)).momentum_body(jnp.zeros(1))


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
    from adcskit.component import LoopClock
    from adcskit.scenario import load_scenario

    built = set()
    for preset in ("cubesat-3u-mekf", "microsat-mission"):
        sc = load_scenario(preset)
        built |= {type(c) for part in components.build_components(sc, LoopClock.of(sc)).values()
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
