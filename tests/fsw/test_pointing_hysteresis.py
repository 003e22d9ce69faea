"""Hysteresis momentum dumping: on above start_nms of |h_w - h_t|, off below stop_nms."""

import jax.numpy as jnp
import numpy as np

from adcskit.fsw.pointing import MomentumDumping
from adcskit.simulate import execute, prepare

START, STOP = 1e-3, 3e-4  # N m s


def test_the_dumping_switch_follows_its_hysteresis_band():
    # From the law's definition: off -> on only above start, on -> off only below stop, so an
    # excess inside the band keeps whatever state it had.
    dumping = MomentumDumping(0.005, jnp.zeros(3), START, STOP, 0.2)
    b = jnp.array([0.0, 0.0, 3e-5])
    excess = [5e-4, 2e-3, 5e-4, 2e-4, 5e-4, 1.5e-3]
    expected = [False, True, True, False, False, True]
    active = jnp.zeros((), bool)
    for e, on in zip(excess, expected, strict=True):
        active, m = dumping.dipole(active, jnp.array([e, 0.0, 0.0]), b)
        assert bool(active) == on, (e, on)
        assert (float(jnp.linalg.norm(m)) > 0) == on, (e, on)


def test_closed_loop_dumping_switches_off_below_stop_and_stays_off(wheel_sat):
    # Nadir pointing, no disturbance: the body turns at n about y_b and the wheels' momentum
    # is fixed inertially, so with h_t along y_b |h_w - h_t| is constant whenever the coils
    # are off. Starting at 3.0e-3 N m s (> start) the coils run, through the band, until the
    # excess falls below stop = 3e-4, then stay off: the excess stays below stop (< start).
    # Over one 0.5 s sample it changes by at most m_max |B| dt = 0.2 * 4.7e-5 * 0.5 = 4.7e-6
    # N m s (|B| <= 4.7e-5 T at 520 km), the slack allowed between the logged excess and
    # the one the switch saw.
    target = np.array([0.0, 5e-4, 0.0])
    slack = 0.2 * 4.7e-5 * 0.5
    sc = wheel_sat(**{"fsw.controller": "pointing", "fsw.pointing.natural_frequency_rad_s": 0.1,
                      "fsw.pointing.damping_ratio": 0.7, "fsw.pointing.guidance.target": "nadir",
                      "fsw.pointing.dumping.enabled": True,
                      "fsw.pointing.dumping.gain_per_s": 0.005,
                      "fsw.pointing.dumping.target_momentum_nms": target.tolist(),
                      "fsw.pointing.dumping.start_nms": START,
                      "fsw.pointing.dumping.stop_nms": STOP,
                      "actuators.magnetorquer.max_dipole_am2": 0.2,
                      "actuators.wheels.initial_speed_rpm": [1900.0, -1400.0, 950.0],
                      "initial.relative_to": "nadir-x-orbit",
                      "simulation.step_s": 0.5, "fsw.period_s": 0.5,
                      "simulation.log_interval_s": 0.5, "simulation.duration_s": 3000.0})
    prep = prepare(sc)
    _, logs, _, _ = execute(prep, prep.initial_state(0))
    excess = np.linalg.norm(logs["wheel_speed"] * 1e-5 - target, axis=1)  # J = 1e-5 kg m^2
    on = np.linalg.norm(logs["dipole_dumping"], axis=1) > 0
    assert excess[0] > START and on[1]
    k_off = int(np.argmin(on[1:])) + 1  # the first sample with the coils off
    assert k_off > 1 and np.all(on[1:k_off]) and not np.any(on[k_off:])
    assert excess[k_off] < STOP + slack and excess[k_off - 1] > STOP - slack
    assert np.any(on & (excess < START - slack) & (excess > STOP + slack))  # on in the band
    assert np.all(excess[k_off:] < STOP + slack) and excess[-1] < START
