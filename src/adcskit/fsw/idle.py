"""No flight software: ``fsw.controller = "none"``, and the ``law = "none"`` modes of a sequence.

As the scenario's controller it builds to nothing (``from_config`` returns None): the loop then
runs no flight-software step at all, so the spacecraft flies as one without a computer (an
estimator alone still runs, ``adcskit.fsw.estimation.Estimated``). In a sequence it is the mode
that commands nothing.
"""

from adcskit._pytree import pytree_dataclass
from adcskit.controller import Law
from adcskit.scenario.laws import NO_CONTROLLER


@pytree_dataclass
class Idle(Law):
    """No command."""

    rules = NO_CONTROLLER
    ephemeris_needs = ()

    @classmethod
    def from_config(cls, table, clock, scenario):
        return None

    def init(self):
        return {}

    def step(self, state, readings, refs):
        return state, {}
