"""Dispersions: draw one concrete scenario per run from the ``[dispersions]`` table.

Each entry names a numeric field of the scenario by its dotted path and a distribution::

    [dispersions]
    "initial.w_bn_body_rad_s" = { distribution = "uniform", low = -0.06, high = 0.06 }
    "initial.q_bn" = { distribution = "uniform-attitude" }
    "spacecraft.inertia_kg_m2" = { distribution = "normal", sigma = 0.05, apply = "scale" }
    "spacecraft.cg_m" = { distribution = "normal", sigma = [1e-3, 1e-3, 2e-3], truncate_sigma = 3 }

- ``normal`` (``mean``, ``sigma``, optional ``truncate_sigma``: redrawn beyond it) and
  ``uniform`` (``low``, ``high``) take a scalar or one value per element (per axis);
  ``uniform-attitude`` is a uniformly distributed unit quaternion (Shoemake 1992).
- ``apply``: ``add`` (default: value + draw), ``scale`` (value (1 + draw)), ``set`` (draw;
  in the example the drawn rates are added to the scenario's).
- Besides the schema's own fields: ``orbit.raan_deg`` of an SGP4 orbit rewrites the TLE's RAAN
  (and its checksum); ``epoch_offset_s`` moves the epoch.
- Refused when the scenario loads: fields that set the shape of a run (every
  ``simulation.*`` key, ``fsw.period_s``, the sensors' ``rate_hz``, the coils'
  ``measurement_window_s``), integer fields (sizes, orders, wheel indices), fields the
  scenario leaves out or gives as an empty list (no draw would reach the run: ``initial.q_bn``
  beside ``euler_312_deg``, ``actuators.wheels.failed = []``), parameters whose length is
  neither 1 nor the field's, and ``truncate_sigma`` below 0.5 (each redraw then keeps only
  38 % of the draws or fewer).

A run's draws come from ``numpy.random.Generator(PCG64(seed))`` alone, so run ``seed`` of a
campaign is the single run ``adcskit run SCENARIO --seed seed``. A draw that makes the
scenario invalid (an inertia that is not positive definite or breaks the triangle
inequality, a negative noise) is redrawn from the same stream, up to 100 times.
"""

import datetime as dt
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from adcskit.scenario.common import Strict, echo, one_line
from adcskit.scenario.keys import get_key, set_key
from adcskit.scenario.tle import tle_checksum

Values = float | list[float]
_EXTRA_PATHS = ("epoch_offset_s",)
SHAPE_FIELDS = ("simulation.", "fsw.period_s", "actuators.magnetorquer.measurement_window_s")
MAX_REDRAWS = 1000


class Distribution(Strict):
    distribution: Literal["normal", "uniform", "uniform-attitude"]
    """normal, uniform, or uniform-attitude (a uniformly random quaternion)"""
    mean: Values = 0.0
    """normal: mean (a number or one per component)"""
    sigma: Values | None = None
    """normal: standard deviation (a number or one per component)"""
    truncate_sigma: Annotated[float, Field(ge=0.5)] | None = None
    low: Values | None = None
    """uniform: lower bound"""
    high: Values | None = None
    """uniform: upper bound"""
    apply: Literal["add", "scale", "set"] = "add"
    """add the draw to the value, scale it by (1 + draw), or set it to the draw"""

    @model_validator(mode="after")
    def _parameters(self):
        if self.distribution == "normal":
            if self.sigma is None or np.any(np.asarray(self.sigma) < 0):
                raise ValueError(f"normal: sigma = {self.sigma!r}; expected sigma >= 0")
        if self.distribution == "uniform":
            if self.low is None or self.high is None or np.any(
                    np.asarray(self.high) < np.asarray(self.low)):
                raise ValueError(
                    f"uniform: low = {self.low!r}, high = {self.high!r}; expected low <= high")
        return self

    def draw(self, rng: np.random.Generator, shape: tuple) -> np.ndarray:
        if self.distribution == "uniform-attitude":
            u1, u2, u3 = rng.random(3)
            a, b = np.sqrt(1 - u1), np.sqrt(u1)
            return np.array([a * np.sin(2 * np.pi * u2), a * np.cos(2 * np.pi * u2),
                             b * np.sin(2 * np.pi * u3), b * np.cos(2 * np.pi * u3)])
        if self.distribution == "uniform":
            return rng.uniform(np.broadcast_to(self.low, shape), np.broadcast_to(self.high, shape))
        sigma = np.broadcast_to(np.asarray(self.sigma, float), shape)
        z = rng.standard_normal(shape)
        if self.truncate_sigma is not None:
            for _ in range(MAX_REDRAWS):
                if not np.any(out := np.abs(z) > self.truncate_sigma):
                    break
                z = np.where(out, rng.standard_normal(shape), z)
            else:
                raise ValueError(f"truncate_sigma = {self.truncate_sigma}: {MAX_REDRAWS} redraws "
                                 "still beyond it")
        return np.broadcast_to(self.mean, shape) + sigma * z


def check_paths(dispersions: dict[str, Distribution], data: dict) -> None:
    """Every path names a float field of ``data`` (the scenario as a dict) that leaves the
    run's shape alone, and every parameter fits the field's length."""
    for path, dist in dispersions.items():
        if path in _EXTRA_PATHS:
            continue
        value = _get(data, path)
        if value is None and path != "orbit.raan_deg":
            node = get_key(data, path, _ABSENT)
            if node is None or node == []:  # a draw of it would never reach the run
                raise ValueError(f"dispersions.{path}: "
                                 + ("left out of the scenario" if node is None else
                                    "an empty list") + "; expected a field with a value to draw")
            raise ValueError(f"dispersions.{path}: no such numeric field in the scenario; "
                             "expected a dotted path such as initial.w_bn_body_rad_s")
        if path.startswith(SHAPE_FIELDS) or path.endswith(".rate_hz"):
            raise ValueError(f"dispersions.{path}: sets the shape of the run (steps, rates, "
                             "length), the same for every run of a chunk; expected a field of "
                             "the spacecraft, environment, initial state or hardware")
        if isinstance(value, int) or np.asarray(value).dtype.kind == "i":
            raise ValueError(f"dispersions.{path}: an integer field (a size or an order); "
                             "expected a float field")
        if dist.distribution == "uniform-attitude" and path != "initial.q_bn":
            raise ValueError(f"dispersions.{path}: uniform-attitude applies to initial.q_bn only")
        shape = np.shape(value) if value is not None else ()
        for name in ("mean", "sigma", "low", "high"):
            param = getattr(dist, name)
            if param is not None and not _broadcasts(param, shape):
                raise ValueError(
                    f"dispersions.{path}.{name} = {echo(param)} has {np.size(param)} values; "
                    f"expected one, or one per element of {path} (shape {list(shape)})")


def _broadcasts(param, shape: tuple) -> bool:
    try:
        np.broadcast_to(np.asarray(param, float), shape)
    except ValueError:
        return False
    return True


#: what ``get_key`` gives for a path that names nothing (None: a value left out)
_ABSENT = object()


def _get(data: dict, path: str):
    """The number or non-empty list of numbers at ``path``, or None."""
    node = get_key(data, path, None)
    numeric = isinstance(node, int | float) and not isinstance(node, bool)
    return node if numeric or (isinstance(node, list) and node and
                               np.asarray(node).dtype.kind in "if") else None


def draw_scenario(data: dict, dispersions: dict[str, Distribution], seed: int, validate):
    """``validate(dict)`` of ``data`` with one draw of every dispersion (retried if invalid)."""
    from pydantic import ValidationError

    rng = np.random.Generator(np.random.PCG64(seed))
    error = None
    for _ in range(100):
        drawn = _draw_once(data, dispersions, rng)
        drawn["simulation"]["seed"] = seed
        try:
            return validate(drawn)
        except ValidationError as exc:
            error = one_line(exc)
        except ValueError as exc:
            error = str(exc)
    raise ValueError(f"dispersions: seed {seed}: 100 draws in a row gave an invalid scenario, "
                     f"the last: {error}")


def _draw_once(data: dict, dispersions: dict[str, Distribution], rng) -> dict:
    drawn = _copy_along(data, [*dispersions, "orbit.tle_line2", "simulation.seed"])
    for path, dist in dispersions.items():
        if path == "epoch_offset_s":
            offset = float(dist.draw(rng, ()))
            epoch = dt.datetime.fromisoformat(drawn["epoch_utc"].replace("Z", "+00:00"))
            drawn["epoch_utc"] = (epoch + dt.timedelta(seconds=offset)).isoformat().replace(
                "+00:00", "Z")
            continue
        if path == "orbit.raan_deg" and drawn["orbit"]["model"] == "sgp4":
            raan = float(drawn["orbit"]["tle_line2"][17:25])
            new = _combine(raan, dist, rng) % 360.0
            drawn["orbit"]["tle_line2"] = _tle_with_raan(drawn["orbit"]["tle_line2"], new)
            continue
        value = _get(drawn, path)
        out = dist.draw(rng, ()) if dist.distribution == "uniform-attitude" else \
            _combine(value, dist, rng)
        set_key(drawn, path, np.asarray(out).tolist())
    return drawn


def _copy_along(data: dict, paths: list[str]) -> dict:
    """A copy of ``data`` (a dict of dicts) in which the dicts on the way to each path are new
    and the rest is shared: a draw replaces the values at its paths and leaves ``data`` as it
    was for the next draw (the validators read their input without changing it)."""
    top = dict(data)
    for path in paths:
        node = top
        for key in path.split(".")[:-1]:
            if not isinstance(node.get(key), dict):
                break
            node[key] = dict(node[key])
            node = node[key]
    return top


def _combine(value, dist: Distribution, rng):
    x = np.asarray(value, float)
    d = dist.draw(rng, x.shape)
    if x.ndim == 2:  # a matrix (inertia): a symmetric perturbation
        d = (d + d.T) / 2
    return {"add": x + d, "scale": x * (1 + d), "set": d}[dist.apply]


def _tle_with_raan(line2: str, raan_deg: float) -> str:
    body = line2[:17] + f"{raan_deg:8.4f}" + line2[25:68]
    return body + str(tle_checksum(body))
