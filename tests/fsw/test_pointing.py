"""Three-axis pointing: guidance rates, the quaternion-feedback PD against the second-order
solution, the saturation-limited eigenaxis slew, momentum dumping, a failed wheel."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from adcskit.constants import MU_EARTH
from adcskit.dynamics.quaternion import quaternion_from_axis_angle
from adcskit.fsw.guidance import Guidance
from adcskit.simulate import execute, prepare


def pointing(wn=0.05, zeta=0.7, **guidance):
    return {"fsw.controller": "pointing", "fsw.pointing.natural_frequency_rad_s": wn,
            "fsw.pointing.damping_ratio": zeta,
            **{f"fsw.pointing.guidance.{k}": v for k, v in guidance.items()}}


#: 70 deg about (1, -2, 3) from the nadir-x orbit frame: the +z_b boresight 111 deg off nadir
TILTED = np.asarray(quaternion_from_axis_angle(np.array([1.0, -2.0, 3.0]), np.radians(70.0))
                    ).tolist()


def run(sc):
    prep = prepare(sc)
    _, logs, _, _ = execute(prep, prep.initial_state(0))
    return logs


def circular_refs(sc):
    a = sc.orbit.semi_major_axis_km * 1e3
    v = np.sqrt(MU_EARTH / a)
    inc = np.radians(sc.orbit.inclination_deg)
    return {"r_eci": jnp.array([a, 0.0, 0.0]),
            "v_eci": jnp.array([0.0, v * np.cos(inc), v * np.sin(inc)]),
            "sun_eci": jnp.array([0.0, 0.0, 1.0])}, np.sqrt(MU_EARTH / a**3)


def test_nadir_reference_turns_at_the_mean_motion_about_the_orbit_normal(wheel_sat):
    # boresight +z_b on nadir, +x_b towards v: y_b = z_b x x_b = -r_hat x v_hat = -h_hat, so
    # the reference turns at n about -y_R, steadily on a circular orbit
    sc = wheel_sat(**pointing(target="nadir", boresight_body=[0, 0, 1], secondary_body=[1, 0, 0],
                              secondary_target="velocity"))
    refs, n = circular_refs(sc)
    A, w, w_dot = jax.jit(Guidance.from_config(sc.fsw.pointing.guidance, sc).reference)(refs, 0.0)
    np.testing.assert_allclose(np.asarray(A).T @ [0, 0, 1], -refs["r_eci"] / np.linalg.norm(
        refs["r_eci"]), atol=1e-15)
    np.testing.assert_allclose(w, [0.0, -n, 0.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(w_dot, 0.0, atol=1e-18)


def test_ground_target_reference_puts_the_boresight_on_the_point(wheel_sat):
    sc = wheel_sat(**pointing(target="target", latitude_deg=45.0, longitude_deg=10.0,
                              altitude_m=200.0))
    guide = Guidance.from_config(sc.fsw.pointing.guidance, sc)
    refs, _ = circular_refs(sc)
    for t in (0.0, 1234.5):
        A, _, _ = guide.reference(refs, t)
        los = guide.target_eci(t) - refs["r_eci"]
        np.testing.assert_allclose(np.asarray(A).T @ np.asarray(guide.boresight_body),
                                   los / np.linalg.norm(los), atol=1e-14)
    # the point keeps its distance from the centre and turns with the Earth
    p0, p1 = np.asarray(guide.target_eci(0.0)), np.asarray(guide.target_eci(3600.0))
    assert np.linalg.norm(p1) == pytest.approx(np.linalg.norm(p0), rel=1e-15)


@pytest.mark.parametrize("axis, zeta", [(2, 0.7), (0, 0.3)])
def test_small_angle_response_about_a_principal_axis_is_the_second_order_solution(
        wheel_sat, axis, zeta):
    # q_E,i = sin(theta/2) ~ theta/2 with Kp = 2 wn^2 I, Kd = 2 zeta wn I, gyroscopic terms
    # cancelled: theta'' + 2 zeta wn theta' + wn^2 theta = 0 from theta0 at rest. The flight
    # software holds its torque for T = 0.05 s (a delay of about T/2: a relative error of order
    # wn T / 2 = 1.3e-3) and sin(theta/2) differs from theta/2 by theta^2/24 = 1e-5 at 1 deg:
    # the tolerance is 0.5 % of theta0.
    wn, theta0 = 0.05, np.radians(1.0)
    e = np.eye(3)[axis]
    sc = wheel_sat(**pointing(wn, zeta, target="inertial"),
                   **{"initial.q_bn": np.asarray(quaternion_from_axis_angle(e, theta0)).tolist(),
                      "simulation.step_s": 0.05, "fsw.period_s": 0.05,
                      "simulation.duration_s": 150.0})
    logs = run(sc)
    q = logs["q_bn"]
    theta = 2 * np.arctan2(q[:, axis], q[:, 3])
    t = np.arange(len(theta)) * 1.0
    wd = wn * np.sqrt(1 - zeta**2)
    expected = theta0 * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2)
                                                 * np.sin(wd * t))
    np.testing.assert_allclose(theta, expected, rtol=0, atol=5e-3 * theta0)
    others = [i for i in range(3) if i != axis]
    assert np.abs(q[:, others]).max() < 1e-9  # the motion stays about the principal axis


def test_eigenaxis_slew_keeps_the_body_rate_within_its_limit(wheel_sat):
    # 90 deg rest-to-rest about a skewed axis, rate limit 1 deg/s: the rate levels off at the
    # limit about the eigenaxis (Wie, Bailey & Heiberg 2002). It leaves the limit where
    # (wn / zeta) sin(theta/2) = w_max, theta = 18.1 deg, after 72 s at 1 deg/s, then decays
    # with the envelope e^(-zeta wn t) to 0.01 deg in ln(1810) / 0.09 = 83 s: done by ~160 s,
    # and by 220 s to within 0.01 e^(-0.09 * 60) deg.
    limit = np.radians(1.0)
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    sc = wheel_sat(**pointing(0.1, 0.9, target="inertial"),
                   **{"fsw.pointing.rate_limit_rad_s": limit,
                      "initial.q_bn": np.asarray(quaternion_from_axis_angle(
                          axis, np.radians(90.0))).tolist(),
                      "simulation.duration_s": 220.0})
    logs = run(sc)
    w = logs["w_bn_body"]
    rate = np.linalg.norm(w, axis=1)
    assert rate.max() <= limit * 1.005
    assert rate.max() >= limit * 0.99  # the limit is reached, not merely respected
    plateau = rate > 0.99 * limit
    cos_axis = (w[plateau] @ axis) / rate[plateau]
    assert np.all(-cos_axis > np.cos(np.radians(0.5)))  # about the eigenaxis, towards zero
    assert logs["attitude_error_deg"][-1] < 0.01
    assert np.abs(logs["wheel_torque"]).max() <= 0.002 * (1 + 1e-12)


def test_dumping_drives_the_wheel_momentum_to_its_target_while_pointing(wheel_sat):
    # Nadir pointing turns the body at n about y_b (-orbit normal), so a target along y_b is a
    # steady state (w x h_t = 0). The dumping torque -k (h_w - h_t)_perp removes the part of
    # the excess perpendicular to B: the orbit-normal part nearly always (B lies close to the
    # plane of a polar orbit), the in-plane part on average at k/2: e^(-k t / 2) = e^(-28) after
    # two orbits. The 0.2 A m^2 coils (|m x B| <= 6e-6 N m) need at least 420 s for the first
    # 2.5e-3 N m s. Two orbits bring the excess below 5 % with a wide margin.
    target = np.array([0.0, 5e-4, 0.0])
    sc = wheel_sat(**pointing(0.1, 0.7, target="nadir"),
                   **{"fsw.pointing.dumping.enabled": True,
                      "fsw.pointing.dumping.gain_per_s": 0.005,
                      "fsw.pointing.dumping.target_momentum_nms": target.tolist(),
                      "actuators.magnetorquer.max_dipole_am2": 0.2,
                      "actuators.wheels.initial_speed_rpm": [1900.0, -1400.0, 950.0],
                      "initial.relative_to": "nadir-x-orbit",
                      "initial.q_bn": TILTED,
                      "simulation.step_s": 0.5, "fsw.period_s": 0.5,
                      "simulation.log_interval_s": 10.0, "simulation.duration_orbits": 2.0,
                      "simulation.duration_s": None})
    logs = run(sc)
    h = logs["wheel_speed"] * 1e-5  # orthogonal wheels, J = 1e-5 kg m^2: h_w = J Omega
    excess = np.linalg.norm(h - target, axis=1)
    assert excess[-1] < 0.05 * excess[0]
    assert np.all(logs["pointing_error_deg"][60:] < 0.05)  # still pointing after 10 min


def test_four_wheel_pyramid_with_one_failed_still_points(wheel_sat):
    sc = wheel_sat(**pointing(0.1, 0.7, target="nadir"),
                   **{"actuators.wheels.layout": "pyramid", "actuators.wheels.failed": [2],
                      "initial.relative_to": "nadir-x-orbit", "initial.q_bn": TILTED,
                      "simulation.duration_s": 200.0})
    logs = run(sc)
    assert np.all(logs["wheel_torque"][:, 2] == 0.0)
    assert logs["pointing_error_deg"][0] > 100 and logs["pointing_error_deg"][-1] < 0.01


def sequence(**over):
    modes = [
        {"name": "hold", "law": "pointing", "guidance": {"target": "inertial"},
         "transitions": [{"to": "nadir", "when": "timer", "for_s": 20.0}]},
        {"name": "nadir", "law": "pointing", "guidance": {"target": "nadir"}},
        {"name": "target", "law": "pointing",
         "guidance": {"target": "target", "latitude_deg": 40.0, "longitude_deg": 0.0}},
    ]
    return {"fsw.controller": "sequence", "fsw.pointing.natural_frequency_rad_s": 0.1,
            "fsw.pointing.damping_ratio": 0.7, "fsw.sequence.modes": modes,
            "fsw.sequence.commands": [{"mode": "target", "start_s": 40.0, "end_s": 50.0}],
            **over}


def test_mode_sequence_follows_its_timer_and_a_time_tagged_command(wheel_sat):
    logs = run(wheel_sat(**sequence(), **{"fsw.period_s": 0.5, "simulation.step_s": 0.1}))
    t = np.arange(len(logs["mode"])) * 1.0
    expected = np.where(t < 20.0, 0, np.where((t >= 40.0) & (t < 50.0), 2, 1))
    np.testing.assert_array_equal(logs["mode"], expected)
    # the logged error is the active mode's: nadir is 90 deg from the inertial hold's +z_b
    assert logs["pointing_error_deg"][19] < 1.0 and logs["pointing_error_deg"][20] > 30.0


def test_detumble_hands_over_when_the_rate_has_stayed_below_its_threshold(wheel_sat):
    modes = [{"name": "detumble", "law": "bdot", "transitions": [
        {"to": "idle", "when": "rate-below", "threshold_rad_s": 0.02, "for_s": 5.0}]},
        {"name": "idle", "law": "none"}]
    sc = wheel_sat(**{"fsw.controller": "sequence", "fsw.sequence.modes": modes,
                      "fsw.bdot.gain": -1e6, "fsw.bdot.cutoff_rad_s": 2.0,
                      "actuators.magnetorquer.max_dipole_am2": 0.2,
                      "initial.w_bn_body_rad_s": [0.02, -0.015, 0.02], "fsw.period_s": 0.5,
                      "simulation.duration_s": 600.0})
    logs = run(sc)
    rate = np.linalg.norm(logs["w_bn_body"], axis=1)
    k = int(np.argmax(logs["mode"] == 1))
    assert k > 0 and np.all(logs["mode"][k:] == 1)
    # below the threshold for the 5 s before the switch (1 s log), above before that
    assert np.all(rate[k - 5:k + 1] < 0.02) and rate[k - 7] >= 0.02


@pytest.mark.parametrize("over, field", [
    ({"fsw.sequence.commands": [{"mode": "tarrget", "start_s": 1.0, "end_s": 2.0}]},
     "fsw.sequence: commands[0].mode = 'tarrget': unknown mode"),
    ({"fsw.sequence.initial_mode": "safe"}, "fsw.sequence: initial_mode = 'safe'"),
    ({"fsw.pointing.rate_limit_rad_s": 0.0}, "fsw.pointing.rate_limit_rad_s = 0.0"),
    ({"fsw.pointing.ki_nm_per_s": -1.0}, "fsw.pointing.ki_nm_per_s"),
    ({"fsw.pointing.natural_frequency_rad_s": -0.1}, "fsw.pointing.natural_frequency_rad_s"),
    ({"fsw.pointing.natural_frequency_rad_s": None, "fsw.pointing.damping_ratio": None,
      "fsw.pointing.kp_nm": 0.001, "fsw.pointing.kd_nm_s": [0.01, 0.0, 0.01]},
     "fsw.pointing: kd_nm_s = [0.01, 0.0, 0.01]: expected a positive damping gain on every axis"),
])
def test_bad_sequences_and_gains_are_refused_in_one_line(wheel_sat, over, field):
    from adcskit.scenario import ScenarioError

    with pytest.raises(ScenarioError) as err:
        wheel_sat(**sequence(**over))
    assert "\n" not in str(err.value) and str(err.value).startswith(field), str(err.value)


def test_the_attitude_knowledge_is_pluggable(wheel_sat):
    # An estimator that reports the attitude 2 deg off about x_b: the controller zeroes the
    # error it sees, so the true error settles at those 2 deg, within the second-order
    # envelope 2 deg e^(-zeta wn t) / sqrt(1 - zeta^2) = 6e-4 deg at t = 120 s.
    from adcskit._pytree import pytree_dataclass
    from adcskit.component import LoopClock
    from adcskit.dynamics.quaternion import quaternion_multiply
    from adcskit.fsw.pointing import PointingController

    @pytree_dataclass
    class OffsetEstimator:
        offset: jnp.ndarray  # q of the error, body axes

        def init(self):
            return {"calls": jnp.zeros((), jnp.int64)}

        def step(self, state, readings, refs):
            q = quaternion_multiply(self.offset, readings["q_true"])
            return {"calls": state["calls"] + 1}, {"q_bn": q, "w_bn_body": readings["w_true"]}

    sc = wheel_sat(**pointing(0.1, 0.7, target="inertial"), **{"simulation.duration_s": 120.0})
    offset = quaternion_from_axis_angle(np.array([1.0, 0.0, 0.0]), np.radians(2.0))
    prep = prepare(sc, PointingController.from_config(
        sc.fsw.pointing, LoopClock.of(sc), sc, knowledge=OffsetEstimator(offset)))
    final, logs, _, _ = execute(prep, prep.initial_state(0))
    envelope = 2.0 * np.exp(-0.07 * 120.0) / np.sqrt(1 - 0.7**2)
    assert logs["attitude_error_deg"][-1] == pytest.approx(2.0, abs=envelope)
    # called at every 0.1 s sample: once per integration step the loop took
    assert int(final.fsw["knowledge"]["calls"]) == int(final.step) > 1000
