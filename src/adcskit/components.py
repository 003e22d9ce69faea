"""Which component each scenario table builds: the registry of the loop's components.

A registration names the scenario path whose value switches the component on (a table, or a
boolean flag whose parent table is then the component's table) and the component class. The
loop runs sensors, actuators and disturbances in registration order (the order fixes the sum
of the torques, hence the bits of a run), and the flight software may send the command of any
registered actuator (``command_keys``). ``register`` adds a component of the user's:

    register("sensor", "sensors.star_tracker", StarTracker, table=StarTrackerTable)
"""

from dataclasses import dataclass

from adcskit.actuators.magnetorquer import Magnetorquers
from adcskit.actuators.reaction_wheel import ReactionWheels
from adcskit.component import (
    Actuator,
    Component,
    Disturbance,
    LoopClock,
    Sensor,
    SpinningActuator,
    missing_spinning_members,
)
from adcskit.disturbances.drag import AerodynamicDrag
from adcskit.disturbances.gravity_gradient import GravityGradient
from adcskit.disturbances.magnetic import ResidualDipole
from adcskit.disturbances.srp import SolarRadiationPressure
from adcskit.scenario.extensions import add_table, remove_table
from adcskit.sensors.gyro import Gyro
from adcskit.sensors.horizon import HorizonSensor
from adcskit.sensors.magnetometer import Magnetometer
from adcskit.sensors.star_tracker import StarTracker
from adcskit.sensors.sun_sensor import SunSensorHeads
from adcskit.sensors.tachometer import WheelTachometer

KINDS = {"sensor": Sensor, "actuator": Actuator, "disturbance": Disturbance}


@dataclass(frozen=True)
class Registration:
    kind: str  # sensor, actuator, disturbance
    path: str  # dotted scenario path that switches it on ("sensors.gyro", "environment.drag")
    cls: type[Component]


REGISTRY: list[Registration] = [
    Registration("sensor", "sensors.magnetometer", Magnetometer),
    Registration("sensor", "sensors.sun", SunSensorHeads),
    Registration("sensor", "sensors.horizon", HorizonSensor),
    Registration("sensor", "sensors.gyro", Gyro),
    Registration("sensor", "actuators.wheels", WheelTachometer),
    Registration("sensor", "sensors.star_tracker", StarTracker),
    Registration("actuator", "actuators.magnetorquer", Magnetorquers),
    Registration("actuator", "actuators.wheels", ReactionWheels),
    Registration("disturbance", "environment.gravity_gradient", GravityGradient),
    Registration("disturbance", "environment.residual_dipole", ResidualDipole),
    Registration("disturbance", "environment.drag", AerodynamicDrag),
    Registration("disturbance", "environment.srp", SolarRadiationPressure),
]


def register(kind: str, path: str, cls: type, table=None) -> None:
    """Add a component class, switched on by the scenario value at ``path``; ``table`` (a
    pydantic model) makes ``path`` a new optional table of the schema."""
    if kind not in KINDS or not issubclass(cls, KINDS[kind]):
        raise TypeError(f"{cls.__name__}: expected a subclass of adcskit.component."
                        f"{KINDS.get(kind, Sensor).__name__} for kind {kind!r}")
    if kind == "actuator" and issubclass(cls, Actuator):
        check_actuator(cls)
    if table is not None:
        section, _, name = path.partition(".")
        add_table(section, name, table)
    entry = Registration(kind, path, cls)
    if entry not in REGISTRY:
        REGISTRY.append(entry)


def check_actuator(cls: type[Actuator]) -> None:
    """``TypeError`` in one line for an actuator class that breaks the contract: no
    ``command_key``, ``spins`` set on a class that is no ``SpinningActuator``, or a
    ``SpinningActuator`` without one of its members."""
    if not isinstance(getattr(cls, "command_key", None), str):
        raise TypeError(f"{cls.__name__}: an Actuator declares its command_key (a str)")
    if cls.spins and not issubclass(cls, SpinningActuator):
        raise TypeError(f"{cls.__name__}: spins = True without deriving from "
                        "adcskit.component.SpinningActuator; derive from it instead")
    missing = missing_spinning_members(cls) if issubclass(cls, SpinningActuator) else []
    if missing:
        raise TypeError(f"{cls.__name__}: a SpinningActuator defines {', '.join(missing)}")


def command_keys() -> tuple[str, ...]:
    """The command keys of the registered actuator classes, in registration order: what a
    controller may send, whether or not a spacecraft has the actuator."""
    keys = (entry.cls.command_key for entry in REGISTRY
            if entry.kind == "actuator" and issubclass(entry.cls, Actuator))
    return tuple(dict.fromkeys(keys))


def unregister(path: str) -> None:
    """Remove the components registered at ``path`` and the table ``register`` added there."""
    REGISTRY[:] = [entry for entry in REGISTRY if entry.path != path]
    section, _, name = path.partition(".")
    remove_table(section, name)


def _lookup(scenario, path: str):
    """(value at path, the table to build from): a flag's table is its parent."""
    parent = scenario
    *head, last = path.split(".")
    for key in head:
        parent = getattr(parent, key)
    value = getattr(parent, last, None)
    return value, (parent if isinstance(value, bool) else value)


def build_components(scenario, clock: LoopClock) -> dict[str, tuple]:
    """{"sensor": (...), "actuator": (...), "disturbance": (...)}: the components the scenario
    switches on, each built from its table, in registration order."""
    out: dict[str, list[Component]] = {kind: [] for kind in KINDS}
    for entry in REGISTRY:
        value, table = _lookup(scenario, entry.path)
        if value is None or value is False:
            continue
        out[entry.kind].append(entry.cls.from_config(table, clock, scenario))
    return {kind: tuple(items) for kind, items in out.items()}
