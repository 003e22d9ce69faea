"""Every numeric value of every preset's resolved scenario, set to 1e300, -1e300 and 1e-300, is
refused at load in one line naming its field, or is listed below as physically meaningful at
that size (with the reason): every physical field has a physical range."""

import json

import pytest

from adcskit.scenario import ScenarioError, load_scenario, preset_names, scenario_from_dict

HUGE, TINY = 1e300, 1e-300

# field (list positions as []) -> why 1e-300 there is a meaningful value: it is, to the last
# bit, the same as 0 (no noise, no offset, no limit), where 0 is itself a valid value
TINY_IS_FINE = {
    "initial.w_bn_body_rad_s[]": "a body rate of 1e-300 rad/s: at rest",
    "initial.q_bn[]": "a quaternion component of 1e-300: the unit quaternion it perturbs",
    "initial.euler_312_deg[]": "an angle of 1e-300 deg: zero",
    "spacecraft.inertia_kg_m2[][]": "a product of inertia of 1e-300 kg m^2: none",
    "spacecraft.cg_m[]": "a centre-of-mass offset of 1e-300 m: none",
    "spacecraft.residual_dipole_am2[]": "a residual dipole of 1e-300 A m^2: none",
    "spacecraft.geometry.body.rho_s": "a specular fraction of 1e-300: none",
    "spacecraft.geometry.body.rho_d": "a diffuse fraction of 1e-300: none",
    "spacecraft.geometry.panels.rho_s": "a specular fraction of 1e-300: none",
    "spacecraft.geometry.panels.rho_d": "a diffuse fraction of 1e-300: none",
    "spacecraft.geometry.body.drag_coefficient": "C_D of 1e-300: no drag",
    "spacecraft.geometry.panels.drag_coefficient": "C_D of 1e-300: no drag",
    "orbit.eccentricity": "e = 1e-300: circular",
    "orbit.inclination_deg": "i = 1e-300 deg: equatorial",
    "orbit.raan_deg": "an angle of 1e-300 deg: zero",
    "orbit.arg_perigee_deg": "an angle of 1e-300 deg: zero",
    "orbit.true_anomaly_deg": "an angle of 1e-300 deg: zero",
    "environment.ap": "Ap = 1e-300: a quiet day",
    "environment.reflectance": "r = 1e-300: a black body",
    "environment.solar_flux_w_m2": "a flux of 1e-300 W/m^2: no solar pressure",
    "environment.exponential_h0_km": "a base altitude of 1e-300 km: sea level",
    "environment.exponential_rho0_kg_m3": "a density of 1e-300 kg/m^3: vacuum",
    "sensors.magnetometer.noise_density_nt_per_sqrt_hz": "noise of 1e-300: none",
    "sensors.magnetometer.noise_sigma_nt": "noise of 1e-300: none",
    "sensors.magnetometer.noise_peak_nt": "noise of 1e-300: none",
    "sensors.magnetometer.resolution_nt": "a step of 1e-300 nT: no quantisation",
    "sensors.magnetometer.periodic_amplitude_nt[]": "an error of 1e-300 nT: none",
    "sensors.magnetometer.periodic_phase_deg": "an angle of 1e-300 deg: zero",
    "sensors.magnetometer.bias_nt[]": "a bias of 1e-300 nT: none",
    "sensors.magnetometer.scale_factor[]": "a scale error of 1e-300: none",
    "sensors.magnetometer.misalignment_deg[]": "a misalignment of 1e-300 deg: none",
    "sensors.magnetometer.coil_coupling_t_per_am2[][]": "a coupling of 1e-300 T/(A m^2): none",
    "sensors.sun.boresights[][]": "a direction component of 1e-300: zero",
    "sensors.sun.accuracy_deg": "noise of 1e-300 deg: none",
    "sensors.sun.misalignment_deg[]": "a misalignment of 1e-300 deg: none",
    "sensors.sun.fov_deg": "a cone of 1e-300 deg: heads that see the Sun only on the boresight",
    "sensors.horizon.fov_deg": "a cone of 1e-300 deg: sees the Earth only on the boresight",
    "sensors.horizon.boresight[]": "a direction component of 1e-300: zero",
    "sensors.horizon.accuracy_deg": "noise of 1e-300 deg: none",
    "sensors.horizon.misalignment_deg[]": "a misalignment of 1e-300 deg: none",
    "sensors.gyro.arw_deg_per_sqrt_h": "noise of 1e-300: none",
    "sensors.gyro.bias_instability_deg_per_h": "noise of 1e-300: none",
    "sensors.gyro.rrw_deg_per_h_per_sqrt_h": "noise of 1e-300: none",
    "sensors.gyro.initial_bias_deg_per_h[]": "a bias of 1e-300 deg/h: none",
    "sensors.gyro.misalignment_deg[]": "a misalignment of 1e-300 deg: none",
    "sensors.gyro.scale_factor[]": "a scale error of 1e-300: none",
    "sensors.gyro.quantisation_deg_s": "a step of 1e-300 deg/s: no quantisation",
    "sensors.star_tracker.boresight[]": "a direction component of 1e-300: zero",
    "sensors.star_tracker.cross_boresight_sigma_arcsec": "noise of 1e-300: none",
    "sensors.star_tracker.about_boresight_sigma_arcsec": "noise of 1e-300: none",
    "sensors.star_tracker.misalignment_deg[]": "a misalignment of 1e-300 deg: none",
    "sensors.star_tracker.sun_exclusion_deg": "an exclusion of 1e-300 deg: none",
    "sensors.star_tracker.earth_exclusion_deg": "an exclusion of 1e-300 deg: none",
    "actuators.magnetorquer.quantisation_am2": "a step of 1e-300 A m^2: no quantisation",
    "actuators.magnetorquer.rate_limit_am2_s": "a rate limit of 1e-300: coils that keep their "
                                               "initial dipole (0 is no limit)",
    "actuators.magnetorquer.noise_am2": "noise of 1e-300: none",
    "actuators.magnetorquer.time_constant_s": "a time constant of 1e-300 s: instantaneous",
    "actuators.wheels.axes[][]": "a direction component of 1e-300: zero",
    "actuators.wheels.torque_rate_limit_nm_s": "a rate limit of 1e-300: motors that keep their "
                                               "initial torque (0 is no limit)",
    "actuators.wheels.torque_noise_nm": "noise of 1e-300: none",
    "actuators.wheels.speed_noise_rpm": "noise of 1e-300: none",
    "actuators.wheels.coulomb_friction_nm": "friction of 1e-300: none",
    "actuators.wheels.viscous_friction_nm_s_per_rad": "friction of 1e-300: none",
    "actuators.wheels.initial_speed_rpm[]": "a speed of 1e-300 rpm: at rest",
    "actuators.wheels.static_imbalance_kg_m": "an imbalance of 1e-300 kg m: none",
    "actuators.wheels.dynamic_imbalance_kg_m2": "an imbalance of 1e-300 kg m^2: none",
    "sensors.sun.albedo": "an albedo of 1e-300: none",
    "sensors.star_tracker.moon_exclusion_deg": "an exclusion of 1e-300 deg: none",
    "fsw.bdot.engage_delay_s": "a delay of 1e-300 s: none",
    "fsw.detumble.min_time_s": "a time of 1e-300 s: none",
    "fsw.determination.weights[]": "a weight of 1e-300: the vector unused",
    "fsw.determination.weights_no_horizon[]": "a weight of 1e-300: the vector unused",
    "fsw.lqr.parasitic_dipole_am2[]": "a dipole of 1e-300 A m^2: none",
    "fsw.lqr.nadir_cone_deg": "a cone of 1e-300 deg: no outage about the boresight",
    "fsw.mekf.magnetometer_bias_sigma_nt": "a prior of 1e-300 nT: a bias known to be zero",
    "fsw.mekf.magnetometer_scale_sigma": "a prior of 1e-300: a scale factor known to be exact",
    "fsw.pointing.ki_nm_per_s": "an integral gain of 1e-300: none",
    "fsw.pointing.null_space_gain_per_s": "a gain of 1e-300 1/s: no null-space motion",
    "fsw.pointing.dumping.gain_per_s": "a gain of 1e-300 1/s: no dumping",
    "fsw.pointing.null_space_speed_rpm": "a speed of 1e-300 rpm: zero",
    "fsw.pointing.dumping.target_momentum_nms[]": "a momentum of 1e-300 N m s: zero",
    "fsw.pointing.dumping.start_nms": "a threshold of 1e-300 N m s: continuous dumping",
    "fsw.pointing.dumping.stop_nms": "a threshold of 1e-300 N m s: continuous dumping",
    "fsw.pointing.guidance.q_target[]": "a quaternion component of 1e-300: the unit quaternion",
    "fsw.pointing.guidance.boresight_body[]": "a direction component of 1e-300: zero",
    "fsw.pointing.guidance.secondary_body[]": "a direction component of 1e-300: zero",
    "fsw.pointing.guidance.latitude_deg": "an angle of 1e-300 deg: the equator",
    "fsw.pointing.guidance.longitude_deg": "an angle of 1e-300 deg: Greenwich",
    "fsw.pointing.guidance.altitude_m": "a height of 1e-300 m: on the ellipsoid",
    "fsw.sequence.modes[].guidance.q_target[]": "a quaternion component of 1e-300",
    "fsw.sequence.modes[].guidance.boresight_body[]": "a direction component of 1e-300: zero",
    "fsw.sequence.modes[].guidance.secondary_body[]": "a direction component of 1e-300: zero",
    "fsw.sequence.modes[].guidance.latitude_deg": "an angle of 1e-300 deg: the equator",
    "fsw.sequence.modes[].guidance.longitude_deg": "an angle of 1e-300 deg: Greenwich",
    "fsw.sequence.modes[].guidance.altitude_m": "a height of 1e-300 m: on the ellipsoid",
    "fsw.sequence.modes[].transitions[].for_s": "a hold time of 1e-300 s: none",
    "fsw.sequence.commands[].start_s": "a start 1e-300 s after epoch: at epoch",
    "actuators.wheels.failed[].time_s": "a failure 1e-300 s after epoch: at epoch",
    "targets[].latitude_deg": "an angle of 1e-300 deg: the equator",
    "targets[].longitude_deg": "an angle of 1e-300 deg: Greenwich",
    "targets[].altitude_m": "a height of 1e-300 m: on the ellipsoid",
    "targets[].min_elevation_deg": "a mask of 1e-300 deg: the horizon",
    "targets[].earth_exclusion_deg": "an exclusion of 1e-300 deg: the limb itself",
    "targets[].sun_exclusion_deg": "an exclusion of 1e-300 deg: none",
    "requirements[].from_s": "from 1e-300 s: from the start",
    "requirements[].settling_s": "a settling time of 1e-300 s: none",
    "requirements[].bound": "a bound of 1e-300: one no design meets (verify fails it)",
}


def numeric_leaves(value, path=()):
    if isinstance(value, dict):
        for key, item in value.items():
            if key != "dispersions":
                yield from numeric_leaves(item, path + (key,))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from numeric_leaves(item, path + (i,))
    elif isinstance(value, int | float) and not isinstance(value, bool):
        yield path


def pattern(path) -> str:
    """``("fsw", "sequence", "modes", 0, "name")`` -> ``"fsw.sequence.modes[].name"``."""
    return "".join("[]" if isinstance(k, int) else f".{k}" for k in path)[1:]


def with_value(data, path, value):
    data = json.loads(json.dumps(data))  # a deep copy
    table = data
    for key in path[:-1]:
        table = table[key]
    table[path[-1]] = value
    return data


def outcome(data, path, value) -> str | None:
    """None when the scenario loads; otherwise the fault in the refusal (empty when none)."""
    try:
        scenario_from_dict(with_value(data, path, value))
    except ScenarioError as exc:
        message = str(exc)
        key = next(k for k in reversed(path) if isinstance(k, str))
        if "\n" in message or key not in message:
            return f"{pattern(path)} = {value}: not one line naming {key}: {message}"
        return ""
    return None


@pytest.mark.parametrize("preset", preset_names())
def test_absurd_magnitudes_are_refused_by_name(preset):
    data = load_scenario(preset).model_dump()
    faults = []
    for path in numeric_leaves(data):
        for value in (HUGE, -HUGE, TINY):
            result = outcome(data, path, value)
            if result is None and not (value == TINY and pattern(path) in TINY_IS_FINE):
                result = f"{pattern(path)} = {value} loads"
            if result:
                faults.append(result)
    assert not faults, "\n".join(faults)


def test_every_exception_is_a_field_of_some_preset():
    seen = {pattern(p) for name in preset_names()
            for p in numeric_leaves(load_scenario(name).model_dump())}
    assert set(TINY_IS_FINE) <= seen, set(TINY_IS_FINE) - seen
