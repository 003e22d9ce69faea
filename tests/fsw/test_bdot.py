import jax.numpy as jnp
import numpy as np
import pytest

from adcskit.actuators.magnetorquer import (
    Magnetorquers,
    magnetic_torque,
    saturate_direction_preserving,
)
from adcskit.fsw.bdot import BDotController, StateVariableFilter


def run_filter(f, signal):
    b_hat, out = f.init(), []
    for b in signal:
        b_hat, d = f.step(b_hat, jnp.asarray(b))
        out.append(np.asarray(d))
    return np.array(out)


def test_forward_euler_at_wc_ts_one_is_the_backward_difference():
    rng = np.random.default_rng(0)
    b = rng.normal(size=(50, 3))
    d = run_filter(StateVariableFilter(2.0, 0.5, "forward-euler"), b)
    np.testing.assert_allclose(d[1:], (b[1:] - b[:-1]) / 0.5, rtol=0, atol=1e-14)


def test_forward_euler_diverges_beyond_wc_ts_two_and_exact_does_not():
    b = np.ones((60, 3))
    unstable = run_filter(StateVariableFilter(2.0, 1.1, "forward-euler"), b)  # w_c Ts = 2.2
    stable = run_filter(StateVariableFilter(2.0, 1.1, "exact"), b)
    assert np.abs(unstable[-1]).max() > 1e2
    assert np.abs(stable[-1]).max() < 1e-9


@pytest.mark.parametrize("form", ["forward-euler", "exact"])
def test_filter_differentiates_a_slow_sinusoid_within_one_percent(form):
    # A field seen at twice the orbital rate: H(jw) ~ jw for w << w_c.
    w, ts = 2 * 2 * np.pi / 5920.8, 0.5
    t = np.arange(0, 4000, ts)
    b = np.stack([np.sin(w * t), np.cos(w * t), np.zeros_like(t)], -1)
    d = run_filter(StateVariableFilter(2.0, ts, form), b)
    ref = np.stack([w * np.cos(w * t), -w * np.sin(w * t), np.zeros_like(t)], -1)
    settled = t > 20
    assert np.abs(d - ref)[settled].max() / w < 0.01


@pytest.mark.parametrize("form", ["forward-euler", "exact"])
def test_filter_differentiates_a_ramp_exactly(form):
    t = np.arange(0, 60, 0.5)
    b = np.stack([3e-7 * t, -1e-7 * t, 2e-5 + 0 * t], -1)
    d = run_filter(StateVariableFilter(2.0, 0.5, form), b)
    np.testing.assert_allclose(d[-1], [3e-7, -1e-7, 0.0], atol=1e-18)


def test_bdot_dissipates_energy_for_rotation_in_a_fixed_field():
    # m = C dB/dt with dB/dt = -w x B (field fixed inertially): torque . w = C |w x B|^2 <= 0.
    rng = np.random.default_rng(1)
    for _ in range(20):
        w, b = rng.normal(size=3), rng.normal(size=3) * 4e-5
        m = -4000.0 * np.cross(-w, b)  # m = C dB/dt, dB/dt = -w x B in body axes
        assert np.dot(np.asarray(magnetic_torque(jnp.asarray(m), jnp.asarray(b))), w) <= 0


def test_direction_preserving_saturation():
    m = jnp.array([0.2, -0.05, 0.01])
    s = np.asarray(saturate_direction_preserving(m, 0.052))
    assert np.isclose(np.abs(s).max(), 0.052)
    np.testing.assert_allclose(s / np.linalg.norm(s), m / jnp.linalg.norm(m), rtol=1e-14)
    small = jnp.array([0.01, 0.0, -0.02])
    np.testing.assert_array_equal(saturate_direction_preserving(small, 0.052), small)
    np.testing.assert_array_equal(saturate_direction_preserving(jnp.zeros(3), 0.052), 0.0)
    clip_torquers = Magnetorquers(jnp.full(3, 0.052), saturation="per-axis-clip")
    clip = np.asarray(clip_torquers.dipole_command(m))
    np.testing.assert_allclose(clip, [0.052, -0.05, 0.01])


def test_engage_delay_holds_the_command():
    c = BDotController(-4000.0, StateVariableFilter(2.0, 0.5), engage_delay_samples=10)
    s = c.init()
    for k in range(12):
        s, cmd = c.step(s, {"b_meas": jnp.array([1e-5 * k, 2e-5, 3e-5])})
        m = cmd["m_req"]
        assert (np.abs(np.asarray(m)).max() == 0) == (k < 10)
