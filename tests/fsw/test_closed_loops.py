"""Closed loops with ideal sensors through the real attitude loop."""

import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from adcskit import run
from adcskit.dynamics.quaternion import attitude_matrix, quaternion_from_matrix
from adcskit.ephemeris.orbit import KeplerElements, kepler_orbit
from adcskit.geometry import orbit_frame
from adcskit.scenario import scenario_from_dict

MICROSAT_ORBIT = {"model": "kepler", "semi_major_axis_km": 6851.0, "eccentricity": 0.0018,
                  "inclination_deg": 97.4, "raan_deg": 0.0, "arg_perigee_deg": 101.58,
                  "true_anomaly_deg": 0.0}

# two wheels along x and y: the wheel values these tests were written with
WHEELS = {"axes": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], "rotor_inertia_kg_m2": 1.6e-3,
          "max_speed_rpm": 6000.0, "max_torque_nm": 0.1}


# the detumble-track values of Pareschi et al. 2024 (§8, §10.2.1, Fig. 8) these tests were
# written with, and the 60 s the derivative filter was given to settle
TRACKING = {"k1": 0.001, "k2": 0.6, "attitude_cutoff_rad_s": 0.5, "rate_cutoff_rad_s": 1.0,
            "wheel_threshold_t": 1e-5}
DETUMBLE = {"derivative_cutoff_rad_s": 0.06, "exit_rate_per_s": 0.003, "min_time_s": 60.0}
COMPASS1_COILS = {"max_dipole_am2": 0.052}  # Giesselmann 2006, Table 4.3


def pointing_error_deg(ds, convention):
    A = np.asarray(attitude_matrix(jnp.asarray(ds["q_bn"].values)))
    A_ln = orbit_frame(ds["r_eci"].values, ds["v_eci"].values, convention)
    E = A @ np.swapaxes(A_ln, 1, 2)
    return np.degrees(2 * np.arcsin(np.linalg.norm(E - np.eye(3), axis=(1, 2)) / (2 * np.sqrt(2))))


def test_pd_tracking_from_30_degrees_to_below_a_hundredth_with_wheels():
    el = KeplerElements(6851e3, 0.0018, np.radians(97.4), 0.0, np.radians(101.58), 0.0)
    r, v = kepler_orbit(el, np.array([0.0]))
    A_bl = Rotation.from_rotvec(np.radians(30) * np.ones(3) / np.sqrt(3)).as_matrix().T
    A_bn = A_bl @ orbit_frame(r, v, "nadir-x")[0]
    ideal = {"rate_hz": 10.0}
    ds = run(scenario_from_dict({
        "epoch_utc": "2023-12-16T12:00:00Z",
        "spacecraft": {"inertia_kg_m2": [22.9724, 7.7770, 23.1895]},
        "orbit": MICROSAT_ORBIT,
        "initial": {"w_bn_body_rad_s": (A_bl @ [0, 0, el.mean_motion]).tolist(),
                    "q_bn": np.asarray(quaternion_from_matrix(jnp.asarray(A_bn))).tolist()},
        "simulation": {"step_s": 0.1, "duration_s": 4000.0, "log_interval_s": 10.0},
        "fsw": {"controller": "detumble-track", "period_s": 0.1, "initial_mode": "track",
                "tracking": {**TRACKING, "filters": False, "reference_rate": "orbit",
                             "gyroscopic_compensation": True}},
        "sensors": {"magnetometer": ideal,
                    "sun": {"layout": "custom", "boresights": [[0, 0, 1]], "fov_deg": 180.0,
                            **ideal},
                    "horizon": {"boresight": [1.0, 0.0, 0.0], "fov_deg": 180.0,
                                "accuracy_deg": 0.0, **ideal}},
        "actuators": {"magnetorquer": {"max_dipole_am2": 15.0}, "wheels": WHEELS},
    }))
    err = pointing_error_deg(ds, "nadir-x")
    assert err[0] == pytest.approx(30.0, abs=1e-9)
    assert err[-50:].max() < 0.01  # the last 500 s
    assert np.all(ds["mode"].values == 1)
    assert np.abs(ds["wheel_speed"].values).max() < 6000 * 2 * np.pi / 60


@pytest.mark.parametrize("controller", ["bdot", "detumble-track"])
def test_both_bdot_forms_reduce_the_rate(controller):
    ds = run(scenario_from_dict({
        "epoch_utc": "2023-12-16T12:00:00Z",
        "spacecraft": {"inertia_kg_m2": [8.1667] * 3,
                       "inertia_deployed_kg_m2": [22.9724, 7.7770, 23.1895]},
        "orbit": MICROSAT_ORBIT,
        "initial": {"w_bn_body_rad_s": [0.05, -0.04, 0.03]},
        "simulation": {"step_s": 0.1, "duration_s": 3000.0, "log_interval_s": 10.0},
        "fsw": {"controller": controller, "period_s": 0.1,
                "bdot": {"gain": -2e6, "cutoff_rad_s": 2.0}, "tracking": TRACKING,
                "detumble": {**DETUMBLE, "exit_time_s": 1e6}},  # stays in detumble: 3000 s run
        "sensors": {"magnetometer": {"rate_hz": 10.0}},
        "actuators": {"magnetorquer": {"max_dipole_am2": 15.0}},
    }))
    w = np.linalg.norm(ds["w_bn_body"].values, axis=1)
    # measured over 3000 s: m = C dB/dt (C = -2e6) halves |w|; the normalised law more
    assert w[-1] < 0.7 * w[0]
    # kinetic energy never grows by more than the gravity-gradient exchange
    energy = 0.5 * 8.1667 * w**2
    assert np.all(np.diff(energy) < 1e-6 * energy[0])


def test_lqr_settles_compass1_to_sub_degree_in_two_orbits():
    """Gießelmann (2006) §7.3.2, Table 7.6: 30 deg Euler angles, (3.154, 0.69, -3) mrad/s,
    gravity gradient only, ideal attitude knowledge and continuous (here 10 Hz) control."""
    el = KeplerElements(7070.8e3, 0.0, np.radians(98.18), np.radians(139.48), 0.0, 0.0)
    r, v = kepler_orbit(el, np.array([0.0]))
    A_on = orbit_frame(r, v, "compass1")[0]
    q_bo = np.array([0.1768, 0.3062, 0.1768, 0.9186])
    q_bo /= np.linalg.norm(q_bo)
    A_bo = np.asarray(attitude_matrix(jnp.asarray(q_bo)))
    w_bn = np.array([3.154e-3, 0.69e-3, -3e-3]) + A_bo @ np.array([0, -el.mean_motion, 0])
    ds = run(scenario_from_dict({
        "epoch_utc": "2005-11-14T04:09:31.75Z",
        "spacecraft": {"inertia_kg_m2": [1.98e-3, 2.10e-3, 1.88e-3]},
        "orbit": {"model": "kepler", "semi_major_axis_km": 7070.8, "eccentricity": 0.0,
                  "inclination_deg": 98.18, "raan_deg": 139.48, "arg_perigee_deg": 0.0,
                  "true_anomaly_deg": 0.0},
        "initial": {"w_bn_body_rad_s": w_bn.tolist(),
                    "q_bn": np.asarray(quaternion_from_matrix(jnp.asarray(A_bo @ A_on))).tolist()},
        "simulation": {"step_s": 0.1, "duration_orbits": 3.0, "log_interval_s": 10.0},
        "fsw": {"controller": "magnetic-lqr", "period_s": 0.1,
                "lqr": {"attitude": "ideal", "outage": False, "gains": "compass1"}},
        "actuators": {"magnetorquer": COMPASS1_COILS},
    }))
    err = pointing_error_deg(ds, "compass1")
    t = ds["time"].values
    assert err[0] > 40
    assert err[t > 2.5 * 5917].max() < 1.0


def microsat_mission(**fsw_detumble):
    return scenario_from_dict({
        "epoch_utc": "2023-12-16T12:00:00Z",
        "spacecraft": {"inertia_kg_m2": [8.1667] * 3,
                       "inertia_deployed_kg_m2": [22.9724, 7.7770, 23.1895]},
        "orbit": MICROSAT_ORBIT,
        "initial": {"w_bn_body_rad_s": [0.02, -0.03, 0.01]},
        "simulation": {"step_s": 0.1, "duration_s": 2400.0, "log_interval_s": 10.0},
        "fsw": {"controller": "detumble-track", "period_s": 0.1, "tracking": TRACKING,
                "detumble": {**DETUMBLE, **fsw_detumble}},
        "sensors": {"magnetometer": {"rate_hz": 10.0},
                    "sun": {"layout": "custom", "boresights": [[0, 0, 1]], "fov_deg": 180.0,
                            "rate_hz": 10.0},
                    "horizon": {"boresight": [1.0, 0.0, 0.0], "fov_deg": 180.0,
                                "accuracy_deg": 0.0, "rate_hz": 10.0}},
        "actuators": {"magnetorquer": {"max_dipole_am2": 15.0}, "wheels": WHEELS},
    })


@pytest.mark.parametrize("criterion", [{}, {"exit_time_s": 600.0}])
def test_mode_manager_switches_to_tracking_and_deploys(criterion):
    ds = run(microsat_mission(**criterion))
    mode, deployed, t = ds["mode"].values, ds["deployed"].values, ds["time"].values
    switch = t[np.argmax(mode == 1)]
    assert mode[0] == 0 and mode[-1] == 1 and np.all(np.diff(mode) >= 0)
    np.testing.assert_array_equal(deployed, mode == 1)  # the inertia switch at that moment
    if criterion:
        assert switch == pytest.approx(600.0, abs=10.0)
    else:
        assert 60.0 <= switch < 2000.0  # |d(B/|B|)/dt| < 0.003 1/s, after the settling time
    # angular momentum is kept through the deployment: |w| drops by the inertia ratio
    assert np.all(np.isfinite(ds["w_bn_body"].values))
    assert np.linalg.norm(ds["w_bn_body"].values[-1]) < 0.01


def test_lqr_outage_in_eclipse_gives_zero_command():
    # RAAN 214.6 deg (the original UWE-1 orbit): eclipses in November 2005
    ds = run(scenario_from_dict({
        "epoch_utc": "2005-11-14T04:09:31.75Z",
        "spacecraft": {"inertia_kg_m2": [1.98e-3, 2.10e-3, 1.88e-3]},
        "orbit": {"model": "kepler", "semi_major_axis_km": 7070.8, "eccentricity": 0.0,
                  "inclination_deg": 98.18, "raan_deg": 214.62, "arg_perigee_deg": 0.0,
                  "true_anomaly_deg": 0.0},
        "simulation": {"step_s": 0.5, "duration_orbits": 1.0, "log_interval_s": 5.0},
        "fsw": {"controller": "magnetic-lqr", "period_s": 0.5,
                "lqr": {"attitude": "ideal", "outage": True, "nadir_cone_deg": 45.0,
                        "gains": "compass1"},
                "onboard": {"sun": "low-precision"}},
        "sensors": {"sun": {"layout": "compass1", "fov_deg": 140.0}},
        "actuators": {"magnetorquer": COMPASS1_COILS},
    }))
    mode = ds["mode"].values
    out = mode == 2
    assert 0.05 < out.mean() < 0.6
    np.testing.assert_array_equal(ds["m_cmd"].values[out], 0.0)
    assert np.abs(ds["m_cmd"].values[~out]).max() > 0
