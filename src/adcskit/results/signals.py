"""The signals a run logs: the loop's own and those its components declare.

Each entry is a ``Signal(name, unit, description, dims)`` (``adcskit.component``); the Dataset
(``adcskit.results.dataset``) writes the unit and description as each variable's ``units`` and
``long_name``, and names its dimensions after ``dims``. Disturbance torques carry ``source``
(the disturbance's name) so that the metrics find them without a naming rule.
"""

from adcskit.component import Disturbance, Signal

LOOP_SIGNALS = (
    Signal("q_bn", "1", "attitude quaternion of A_BN, scalar last", ("q_index",)),
    Signal("w_bn_body", "rad/s", "body angular rate w.r.t. inertial, body axes", ("axis",)),
    Signal("b_body", "T", "true geomagnetic field, body axes", ("axis",)),
    Signal("deployed", "1", "deployed configuration"),
    Signal("illumination", "1", "visible fraction of the solar disc"),
    Signal("r_eci", "m", "truth position, ECI (GCRS)", ("axis",)),
    Signal("v_eci", "m/s", "truth velocity, ECI (GCRS)", ("axis",)),
    Signal("euler_angles", "rad", "active Euler angle set (phi, theta, psi)", ("axis",)),
    Signal("euler_set", "1", "active Euler set: 0 = 312, 1 = 313"),
)

#: what the built-in controllers' ``estimates`` log; a controller may declare its own
#: ``signals`` (a tuple of Signal)
CONTROLLER_SIGNALS = (
    Signal("q_est", "1", "flight software's attitude estimate (A_BN or A_BO, see its controller)",
           ("q_index",)),
    Signal("w_est", "rad/s", "flight software's body-rate estimate", ("axis",)),
    Signal("mode", "1", "flight-software mode (see its controller)"),
)


def signal_table(model) -> dict:
    """name -> (Signal, attributes) of everything ``model`` (an ``adcskit.loop.LoopModel``)
    may log. Two components declaring one name is an error."""
    table = {s.name: (s, {}) for s in LOOP_SIGNALS + CONTROLLER_SIGNALS}
    table.update({s.name: (s, {}) for s in getattr(model.controller, "signals", ())})
    owners = {}
    for component in model.sensors + model.actuators + model.disturbances:
        extra = {"source": component.name} if isinstance(component, Disturbance) else {}
        for s in component.signals:
            if s.name in owners:
                raise ValueError(f"signal {s.name!r} is declared by both "
                                 f"{owners[s.name]} and {type(component).__name__}")
            owners[s.name] = type(component).__name__
            table[s.name] = (s, extra)
    return table
