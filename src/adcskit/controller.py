"""The flight-software contract: what ``adcskit.run(..., controller=...)`` accepts, and the
laws a scenario names.

A controller is any object with ``init()`` and ``step(state, readings, refs)``, traced into the
same compiled program as the rest of the loop (write it in JAX: ``jnp`` and ``jax.lax``, no
Python ``if`` on values). A ``Law`` is a controller (or an estimator) that builds itself from
its scenario table, the controller twin of ``adcskit.component.Component``: the built-in ones
are in ``adcskit.fsw``, one file each, and ``adcskit.register`` adds a user's.
"""

from typing import Any, ClassVar, Protocol, runtime_checkable

import jax

from adcskit._pytree import pytree_dataclass, static
from adcskit.component import LoopClock, Signal
from adcskit.scenario.laws import LawRules

#: the on-board reference columns a controller gets when it does not say which it needs
ONBOARD_REFERENCES = ("onboard_r_eci", "onboard_v_eci", "onboard_sun_eci", "onboard_b_eci",
                      "onboard_eclipse")


@runtime_checkable
class Controller(Protocol):
    """Flight software run every ``fsw.period_s``.

    - ``init() -> state``: its initial state, any pytree of arrays.
    - ``step(state, readings, refs) -> (state, commands)``:
      ``readings`` are the sensors' held outputs: ``b_meas`` [T], ``sun_meas``/``sun_valid``,
      ``nadir_meas``/``nadir_valid``, ``w_meas`` [rad/s], ``wheel_speed_meas`` [rad/s], and an
      ideal attitude sensor ``q_true`` (q_bn, scalar last) / ``w_true`` [rad/s];
      ``refs`` the on-board references at that instant: ``r_eci`` [m], ``v_eci`` [m/s],
      ``sun_eci``, ``b_eci`` (unit vectors), ``eclipse`` (1 in eclipse);
      ``commands`` any of ``m_req`` [A m^2, body], ``wheel_torque`` [N m on the rotors, one
      per wheel], ``deploy`` (bool).
    - optional ``estimates(state) -> dict``: signals to log, such as ``q_est``, ``w_est``,
      ``mode``.
    - optional ``ephemeris_needs``: the references it reads (default: all of them).
    """

    def init(self) -> Any: ...

    def step(self, state, readings: dict, refs: dict) -> tuple[Any, dict]: ...


class Law:
    """A flight-software law named by ``fsw.controller`` (or ``fsw.estimator``), built from its
    table: the controller twin of ``adcskit.component.Component``.

    - ``rules``: its scenario side (``adcskit.scenario.laws.LawRules``): its table, the values
      it requires where it runs, its checks, its metrics' target frame;
    - ``from_config(table, clock, scenario) -> law`` (``table``: ``[fsw.<rules.table>]``;
      unit conversion happens here);
    - ``computed_gains(scenario) -> {path: value}``: the gains it computes because the
      scenario leaves them out (printed by ``adcskit show``);
    - ``signals``: what it logs through its optional ``estimates(state)``;
      ``ephemeris_needs``: the on-board reference columns it reads;
    - ``init() -> state``; ``step(state, readings, refs) -> (state, commands)`` (an estimator:
      ``(state, knowledge)``), as ``Controller``.
    """

    rules: ClassVar[LawRules]
    signals: ClassVar[tuple[Signal, ...]] = ()
    ephemeris_needs: ClassVar[tuple[str, ...]] = ONBOARD_REFERENCES

    @classmethod
    def from_config(cls, table, clock: LoopClock, scenario) -> "Law":
        raise NotImplementedError

    @classmethod
    def computed_gains(cls, scenario) -> dict:
        return {}

    def init(self) -> Any:
        raise NotImplementedError

    def step(self, state, readings: dict, refs: dict) -> tuple[Any, Any]:
        raise NotImplementedError


@pytree_dataclass
class PythonController:
    """A controller that is not a pytree, held as a compile-time constant (it is hashed by
    identity; its attributes are baked into the compiled program)."""

    inner: Any = static()

    @property
    def ephemeris_needs(self):
        return getattr(self.inner, "ephemeris_needs", ONBOARD_REFERENCES)

    def init(self):
        return self.inner.init()

    def step(self, state, readings, refs):
        return self.inner.step(state, readings, refs)

    def estimates(self, state):
        return self.inner.estimates(state) if hasattr(self.inner, "estimates") else {}


def loop_controller(obj):
    """``obj`` ready for the loop: checked against the protocol, wrapped when it is not a
    pytree (``TypeError`` in one line otherwise)."""
    if not isinstance(obj, Controller):
        raise TypeError(f"controller {type(obj).__name__}: expected an object with init() and "
                        "step(state, readings, refs) (see adcskit.Controller)")
    leaves = jax.tree_util.tree_leaves(obj)
    if len(leaves) == 1 and leaves[0] is obj:  # not a registered pytree
        try:
            hash(obj)
        except TypeError:
            raise TypeError(f"controller {type(obj).__name__}: not a pytree and not hashable; "
                            "register it as a pytree or make it hashable") from None
        return PythonController(obj)
    return obj


def controller_needs(controller) -> tuple:
    """The ephemeris columns of a controller's references."""
    return tuple(getattr(controller, "ephemeris_needs", ONBOARD_REFERENCES))


def load_controller(spec: str):
    """The controller made by ``package.module:factory`` (the factory called with no
    arguments), named by the user on the command line; ``ValueError`` in one line otherwise.
    The module is found as ``python -m`` finds it: the current folder first on the import
    path. A scenario file never names code: this is the only way code enters a run from the
    CLI."""
    import importlib
    import inspect
    import os
    import sys

    module_name, sep, attr = spec.partition(":")
    if not sep or not module_name or not attr:
        raise ValueError(f"--controller {spec!r}: expected package.module:factory")
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"--controller {spec!r}: cannot import {module_name!r} ({exc})") from None
    factory = getattr(module, attr, None)
    if not callable(factory):
        raise ValueError(f"--controller {spec!r}: {module_name} has no callable {attr!r}")
    if inspect.isbuiltin(factory):  # os:system, os:abort: no factory of a controller
        raise ValueError(f"--controller {spec!r}: {attr} is a built-in function; expected a "
                         "Python function or class that returns a controller")
    try:
        controller = factory()
    except Exception as exc:
        raise ValueError(f"--controller {spec!r}: calling {attr}() failed "
                         f"({type(exc).__name__}: {exc}); expected a factory taking no "
                         "arguments") from None
    try:
        return loop_controller(controller)
    except TypeError as exc:
        raise ValueError(f"--controller {spec!r}: {exc}") from None
