import jax.numpy as jnp
import numpy as np
import pytest

from adcskit.disturbances.facets import (
    box_facets,
    drag_force_torque,
    facets_from_arrays,
    srp_force_torque,
)
from adcskit.disturbances.gravity_gradient import gravity_gradient_torque

RHO, V, CD = 1e-12, 7500.0, 2.2


def plate(normal=(1.0, 0, 0), centre=(0.1, 0.2, 0.0), area=0.5, rho=(0.3, 0.2, 0.5)):
    return facets_from_arrays([area], [normal], [centre], [rho], [CD])


def test_flat_plate_drag_at_known_incidence():
    f = plate()
    inc = np.radians(30.0)  # flow 30 deg off the normal
    v_rel = V * np.array([np.cos(inc), np.sin(inc), 0.0])
    force, torque = drag_force_torque(f, jnp.asarray(v_rel), jnp.zeros(3), RHO)
    expected = -0.5 * RHO * CD * V**2 * np.cos(inc) * 0.5 * v_rel / V
    np.testing.assert_allclose(force, expected, rtol=1e-12)
    np.testing.assert_allclose(torque, np.cross([0.1, 0.2, 0.0], expected), rtol=1e-12)
    # flow from behind: the facet is in the wake and feels nothing
    force, _ = drag_force_torque(f, jnp.asarray(-v_rel), jnp.zeros(3), RHO)
    np.testing.assert_array_equal(force, 0.0)


def test_drag_includes_the_facets_own_rotation():
    f = plate(centre=(0.0, 1.0, 0.0))
    w = jnp.array([0.0, 0.0, -10.0])  # w x r = (10, 0, 0): the facet moves into the flow
    force, _ = drag_force_torque(f, jnp.array([V, 0.0, 0.0]), w, RHO)
    assert float(force[0]) == pytest.approx(-0.5 * RHO * CD * (V + 10.0) ** 2 * 0.5, rel=1e-12)


def test_flat_plate_srp_optical_and_reflectance():
    rho_s, rho_d = 0.3, 0.2
    f = plate(rho=(rho_s, rho_d, 0.5))
    inc = np.radians(40.0)
    s = np.array([np.cos(inc), 0.0, np.sin(inc)])
    P = 1361.0 / 299792458.0
    force, torque = srp_force_torque(f, jnp.asarray(s), 1.0, P, "optical")
    c = np.cos(inc)
    n = np.array([1.0, 0, 0])
    expected = -P * 0.5 * c * ((1 - rho_s) * s + (2 * rho_s * c + 2 / 3 * rho_d) * n)
    np.testing.assert_allclose(force, expected, rtol=1e-12)
    np.testing.assert_allclose(torque, np.cross([0.1, 0.2, 0.0], expected), rtol=1e-12)
    force, _ = srp_force_torque(f, jnp.asarray(s), 1.0, P, "reflectance", 0.6)
    np.testing.assert_allclose(force, -P * 0.5 * c * 1.6 * s, rtol=1e-12)
    # in shadow, or lit from behind: nothing
    np.testing.assert_array_equal(srp_force_torque(f, jnp.asarray(s), 0.0, P)[0], 0.0)
    np.testing.assert_array_equal(srp_force_torque(f, jnp.asarray(-s), 1.0, P)[0], 0.0)


def cube(cg=(0.0, 0.0, 0.0)):
    return facets_from_arrays(*box_facets([0.1] * 3, (0.4, 0.2, 0.4), CD), cg_m=cg)


@pytest.mark.parametrize("seed", range(5))
def test_symmetric_cube_feels_no_torque_about_its_centre(seed):
    d = np.random.default_rng(seed).normal(size=3)
    d /= np.linalg.norm(d)
    _, t_drag = drag_force_torque(cube(), jnp.asarray(V * d), jnp.zeros(3), RHO)
    _, t_srp = srp_force_torque(cube(), jnp.asarray(d), 1.0, 4.5e-6, "optical")
    assert float(jnp.linalg.norm(t_drag)) < 1e-22 and float(jnp.linalg.norm(t_srp)) < 1e-22


def test_drag_torque_sign_with_a_cg_offset():
    # CG moved +5 mm along x, flow along +y: the drag force (-y) acts at the centre of
    # pressure, 5 mm behind the CG in x: T = r x F = (-0.005, 0, 0) x (0, -F, 0) = +z * 0.005 F
    force, torque = drag_force_torque(cube(cg=(0.005, 0, 0)), jnp.array([0.0, V, 0.0]),
                                      jnp.zeros(3), RHO)
    F = 0.5 * RHO * CD * V**2 * 0.01
    np.testing.assert_allclose(force, [0, -F, 0], rtol=1e-12)
    np.testing.assert_allclose(torque, [0, 0, 0.005 * F], rtol=1e-9, atol=1e-24)


def test_gravity_gradient_vanishes_with_a_principal_axis_along_r():
    I = jnp.diag(jnp.array([1.98e-3, 2.10e-3, 1.88e-3]))
    for axis in range(3):
        r = jnp.zeros(3).at[axis].set(7e6)
        np.testing.assert_array_equal(gravity_gradient_torque(I, r), 0.0)
    # and equals 3 w0^2 (o3 x I o3) (Giesselmann eq. 2.30) for a tilted local vertical
    r = 7e6 * jnp.array([0.3, -0.2, 0.93]) / jnp.linalg.norm(jnp.array([0.3, -0.2, 0.93]))
    o3 = -r / jnp.linalg.norm(r)
    w0sq = 3.986004418e14 / 7e6**3
    np.testing.assert_allclose(gravity_gradient_torque(I, r), 3 * w0sq * jnp.cross(o3, I @ o3),
                               rtol=1e-12)
