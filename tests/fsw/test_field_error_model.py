"""The on-board field map's error as the MEKF carries it (cubesat-3u-no-tracker): the
covariance the ground measures, mean(e e^T) on the ECI axes, and the Gauss-Markov states that
keep it as their steady state."""

import math

import jax.numpy as jnp
import numpy as np
import pytest

from adcskit.component import LoopClock
from adcskit.ephemeris.table import onboard_field_error
from adcskit.fsw.estimation import MEKF
from adcskit.scenario import load_scenario


@pytest.fixture(scope="module")
def preset():
    sc = load_scenario("cubesat-3u-no-tracker")
    return sc, onboard_field_error(sc)


def test_the_maps_error_covariance_is_its_rms_and_lies_across_the_orbit_normal(preset):
    """trace mean(e e^T) = mean |e|^2, and |e| = 2 sin(angle / 2) of the angle between the
    two unit vectors: the trace is the RMS angle squared to (angle^2 / 24) relative. In this
    polar orbit (RAAN 0: the orbit normal is ECI y) the field turns in the orbit plane and its
    direction error lies mostly there too: the variance along y is the smallest (half the
    next one's with the preset's least-squares nodes, a fifth with sampled ones, whose error
    is the chord's along the field's in-plane curvature)."""
    _, err = preset
    C = np.asarray(err["covariance_rad2"])
    np.testing.assert_allclose(C, C.T)
    np.testing.assert_allclose(np.trace(C), err["rms_rad"] ** 2,
                               rtol=err["max_rad"] ** 2 / 24 + 1e-12)
    assert C[1, 1] < min(C[0, 0], C[2, 2])
    # the scalar model the filter used before: 2 sigma^2 across the field, 3 sigma^2 in all
    assert math.isclose(2 * err["per_axis_rad"] ** 2, np.trace(C), rel_tol=1e-3)


def test_the_field_states_keep_the_measured_covariance_as_their_steady_state(preset):
    """P_f(0) = C and P_f(k + 1) = a^2 P_f(k) + (1 - a^2) C with a = exp(-dt / tau): the
    prior stays C exactly (no update), which is the stationary first-order Gauss-Markov
    process whose covariance the ground measured."""
    sc, err = preset
    f = MEKF.from_config(sc.fsw.mekf, LoopClock.of(sc), sc)
    assert f.field_states and f.field_model_correlation_s == err["correlation_s"]
    C = np.asarray(err["covariance_rad2"])
    P = f.initial_covariance()
    np.testing.assert_allclose(P[6:9, 6:9], C, rtol=1e-12)
    q, b, e = jnp.array([0.0, 0.0, 0.0, 1.0]), jnp.zeros(3), jnp.zeros(3)
    for _ in range(20):
        q, b, e, P = f.propagate(q, b, e, P, jnp.array([1e-3, 0.0, 0.0]))
    np.testing.assert_allclose(P[6:9, 6:9], C, rtol=1e-9, atol=1e-18)


@pytest.fixture(scope="module")
def along_the_orbit(preset):
    """The first orbit's on-board field error e = u_map - u and the stored covariance of the
    cell the on-board position lies in (fsw.onboard.map_cell_error), on the ECI axes."""
    from adcskit.ephemeris.table import build_ephemeris

    sc, _ = preset
    eph = build_ephemeris(sc, sc.orbit.period_s)
    u = eph.b_eci / np.linalg.norm(eph.b_eci, axis=-1, keepdims=True)
    return eph.onboard_b_eci - u, eph.onboard_b_error_cov_eci


def test_the_cells_covariance_holds_the_error_met_along_the_orbit(preset, along_the_orbit):
    """The ground's two computations of the same error: the mean |e|^2 along the first orbit
    and the mean trace of the cells' covariance along it agree (an orbit crosses about 150
    cells: 10 %); the cells tell where the error is large: where the cell's trace is above
    its median along the orbit, the mean |e|^2 is more than twice that of the cells below
    it (the cells' second moments, C = mean(e e^T) over each cell, are what the filter
    takes as the error's covariance there)."""
    e, C = along_the_orbit
    err2, trace = np.sum(e**2, -1), np.trace(C, axis1=1, axis2=2)
    assert np.mean(err2) / np.mean(trace) == pytest.approx(1.0, rel=0.10)
    high = trace > np.median(trace)
    assert np.mean(err2[high]) > 2 * np.mean(err2[~high])
    # ECEF -> ECI keeps each a covariance
    np.testing.assert_allclose(C, np.swapaxes(C, 1, 2), rtol=0, atol=1e-20)


def test_the_field_states_follow_the_covariance_of_the_cell(preset, along_the_orbit):
    """With the map's cells (``field_cell_covariance``) the filter reads C_f(r) from the
    references: a start takes the cell's C_f as the field states' prior, and the propagation
    is P_f(k + 1) = a^2 P_f(k) + (1 - a^2) C_f(r_k) with a = exp(-dt / tau), against that
    recursion written out in numpy."""
    sc, _ = preset
    f = MEKF.from_config(sc.fsw.mekf, LoopClock.of(sc), sc)
    assert f.field_cell_covariance and "onboard_b_error_cov_eci" in f.ephemeris_needs
    _, C = along_the_orbit
    refs = {"b_error_cov_eci": jnp.asarray(C[100])}
    np.testing.assert_array_equal(f.field_covariance(refs), C[100])
    P = f.initial_covariance(f.field_covariance(refs))
    np.testing.assert_array_equal(P[6:9, 6:9], C[100])
    a = math.exp(-f.sample_time_s / f.field_model_correlation_s)
    q, b, e, P_ref = jnp.array([0.0, 0.0, 0.0, 1.0]), jnp.zeros(3), jnp.zeros(3), C[100]
    for k in range(101, 161):
        q, b, e, P = f.propagate(q, b, e, P, jnp.array([1e-3, 0.0, 0.0]),
                                 f.field_covariance({"b_error_cov_eci": jnp.asarray(C[k])}))
        P_ref = a * a * P_ref + (1 - a * a) * C[k]
    np.testing.assert_allclose(P[6:9, 6:9], P_ref, rtol=1e-12, atol=1e-24)


def test_without_the_cells_the_filter_keeps_the_orbits_covariance(preset):
    """fsw.onboard.map_cell_error = false, or a field sigma the table sets: one covariance for
    the orbit, and no reference column more."""
    sc, err = preset
    clock = LoopClock.of(sc)
    plain = sc.model_copy(update={"fsw": sc.fsw.model_copy(update={
        "onboard": sc.fsw.onboard.model_copy(update={"map_cell_error": False})})})
    set_sigma = sc.model_copy(update={"fsw": sc.fsw.model_copy(update={
        "mekf": sc.fsw.mekf.model_copy(update={"field_model_sigma_deg": 0.02})})})
    for s in (plain, set_sigma):
        f = MEKF.from_config(s.fsw.mekf, clock, s)
        assert f.field_states and not f.field_cell_covariance
        assert "onboard_b_error_cov_eci" not in f.ephemeris_needs
    f = MEKF.from_config(plain.fsw.mekf, clock, plain)
    np.testing.assert_allclose(f.field_covariance({}), err["covariance_rad2"], rtol=1e-12)
