"""Every built-in preset realises the same values as before the mission defaults were removed.

``data/preset_values_0.1.0.json`` is each preset's fully resolved scenario as the code of
commit e4807a7 produced it (``load_scenario(name).model_dump(mode="json")``). Defaults that
were Compass-1 or microsat values are now written into the presets; this test proves that no
preset's value moved. Three old defaults are left out where the preset never reads them.
"""

import json
from pathlib import Path

import pytest

from adcskit.scenario import load_scenario, preset_names

CAPTURED = json.loads((Path(__file__).parent / "data" / "preset_values_0.1.0.json").read_text())


def _leaves(d, path=""):
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _leaves(v, f"{path}.{k}" if path else k)
    else:
        yield path, d


def _unread(path: str, now: dict) -> bool:
    """Old defaults the preset's simulation never reads (so their removal changes nothing)."""
    controller = now["fsw.controller"]
    tracks = controller == "detumble-track"
    detumbles = tracks and now["fsw.initial_mode"] == "detumble"
    name = path.rsplit(".", 1)[-1]
    return ((path == "fsw.bdot.gain" and controller != "bdot")
            or (path == "fsw.lqr.gains" and controller != "magnetic-lqr")
            or (path == "sensors.magnetometer.periodic_period_s"
                and not any(now["sensors.magnetometer.periodic_amplitude_nt"]))
            # the PD tracking law and its filters run only in detumble-track (filters = true)
            or (path in ("fsw.tracking.k1", "fsw.tracking.k2") and not tracks)
            or (path == "fsw.tracking.wheel_threshold_t"
                and not (tracks and now["fsw.tracking.allocation"] == "magnetorquers-wheels"))
            or (name in ("attitude_cutoff_rad_s", "rate_cutoff_rad_s")
                and not (tracks and now["fsw.tracking.filters"]))
            # the normalised B-dot phase runs only when detumble-track starts in detumble; its
            # rate exit only without an exit timer
            or (path == "fsw.detumble.derivative_cutoff_rad_s" and not detumbles)
            or (path in ("fsw.detumble.exit_rate_per_s", "fsw.detumble.min_time_s")
                and not (detumbles and now.get("fsw.detumble.exit_time_s") is None))
            # Wahba's weights: only a controller that determines the attitude from vectors
            or (path.startswith("fsw.determination.weights") and not _determines(now))
            # the coils' limit: only read when a controller commands them
            or (path == "actuators.magnetorquer.max_dipole_am2" and controller == "none")
            # B-dot's field-rate filter: only where B-dot runs
            or (path == "fsw.bdot.cutoff_rad_s" and controller != "bdot"
                and not any(m["law"] == "bdot" for m in now.get("fsw.sequence.modes", [])))
            # the LQR's outage logic: only in magnetic-lqr, its cone only with the outage on
            or (path == "fsw.lqr.outage" and controller != "magnetic-lqr")
            or (path == "fsw.lqr.nadir_cone_deg"
                and not (controller == "magnetic-lqr" and now["fsw.lqr.outage"]))
            # the one-layer atmosphere's constants: only with that atmosphere
            or (path.startswith("environment.exponential_")
                and now["environment.atmosphere"] != "exponential")
            # the cube's side: only for the cube geometry
            or (path == "spacecraft.geometry.cube_side_m"
                and now["spacecraft.geometry.preset"] != "cube")
            # the printed constants of the low-precision Sun: only with that Sun model
            or (path == "fsw.onboard.sun_constants" and now["fsw.onboard.sun"] != "low-precision")
            # the reflectivity: only in the reflectance SRP model; the map's step: only with
            # the on-board field map
            or (path == "environment.reflectance"
                and not (now["environment.srp"] and now["environment.srp_model"] == "reflectance"))
            or (path == "fsw.onboard.map_step_deg" and now["fsw.onboard.field"] != "map")
            # the quaternion: left out (None) where the Euler angles give the initial attitude
            or (path == "initial.q_bn" and now["initial.euler_312_deg"] is not None))


def _determines(now: dict) -> bool:
    """The controller solves Wahba's problem (no estimator feeds it, no ideal LQR attitude)."""
    fed = now["fsw.estimator"] != "none" and now.get("fsw.mekf.feeds_controller", True)
    return not fed and (now["fsw.controller"] == "detumble-track" or (
        now["fsw.controller"] == "magnetic-lqr" and now["fsw.lqr.attitude"] == "determined"))


#: keys added since the capture, and the value that keeps the old behaviour
NEUTRAL = {"dynamics.wheel_gyroscopic": True, "environment.igrf_model": "IGRF-14",
           "fsw.estimator": "none", "actuators.wheels.layout": "custom",
           "actuators.wheels.failed": [], "actuators.wheels.coulomb_friction_nm": 0.0,
           "actuators.wheels.viscous_friction_nm_s_per_rad": 0.0,
           "actuators.wheels.static_imbalance_kg_m": 0.0,
           "actuators.wheels.dynamic_imbalance_kg_m2": 0.0, "sensors.sun.albedo": 0.0,
           "sensors.star_tracker.moon_exclusion_deg": 0.0, "targets": [],
           "sensors.magnetometer.noise_axes": "independent", "sensors.horizon.noise_axes":
           "independent", "sensors.sun.noise_axes": "independent",
           "sensors.sun.noise_on": "slit-angles", "fsw.onboard.earth_rotation": "gmst",
           "fsw.onboard.map_cell_error": False, "fsw.onboard.map_nodes": "sampled",
           "requirements": []}  # what adcskit verify checks: never read by a run


def _unused_table(path: str, now: dict) -> bool:
    """Keys of a feature the preset does not use (its table is read by nothing)."""
    controller = now["fsw.controller"]
    return ((path.startswith("fsw.mekf.") and now["fsw.estimator"] == "none")
            or (path.startswith(("fsw.pointing.", "metrics.pointing_requirement_deg"))
                and controller not in ("pointing", "sequence"))
            or (path.startswith("fsw.sequence.") and controller != "sequence")
            or (path.startswith("fsw.external.") and controller != "external")
            or (path == "actuators.wheels.cant_deg"
                and now["actuators.wheels.layout"] != "pyramid"))

#: values changed on purpose since the capture, with the issue that changed them
INTENDED = {
    # issue 15: Fig. 7.11's CG is (0, -5, 0) mm in the thesis's list of figures
    "compass1-lqr-cg-y": {"spacecraft.cg_m", "description"},
    # issue 15: §7.3.9's drift to about 15 deg is read over ten orbits
    "compass1-lqr-discrete": {"simulation.duration_orbits"},
    # issue 15: the RW40 datasheet's 4 N m s wheel, and the document's plant (eq. 32)
    "microsat-mission": {"actuators.wheels.rotor_inertia_kg_m2", "dynamics.wheel_gyroscopic"},
}


def test_every_captured_preset_still_exists():
    assert set(CAPTURED) <= set(preset_names())  # presets added since are new


@pytest.mark.parametrize("name", sorted(CAPTURED))
def test_preset_values_are_unchanged(name):
    now = dict(_leaves(load_scenario(name).model_dump(mode="json")))
    intended = INTENDED.get(name, set())
    moved = {path: (old, now.get(path, "<absent>")) for path, old in _leaves(CAPTURED[name])
             if now.get(path, "<absent>") != old and not _unread(path, now)
             and path not in intended}
    assert moved == {}
    added = set(now) - set(dict(_leaves(CAPTURED[name]))) - intended
    not_neutral = {p: now[p] for p in added if now[p] is not None and now[p] != NEUTRAL.get(p)
                   and not _unused_table(p, now)}
    assert not_neutral == {}  # new keys keep the old behaviour
