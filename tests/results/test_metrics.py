"""The summary metrics against attitudes whose errors are known by construction."""

import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr
from scipy.spatial.transform import Rotation

from adcskit.dynamics.quaternion import quaternion_from_matrix
from adcskit.geometry import orbit_frame
from adcskit.results.metrics import attitude_error, mode_switches, nadir_error_deg


def circular(n=50):
    t = np.linspace(0, 3000, n)
    u = 2 * np.pi * t / 5900
    r = 7e6 * np.stack([np.cos(u), np.sin(u) * np.cos(1.7), np.sin(u) * np.sin(1.7)], -1)
    v = 7.5e3 * np.stack([-np.sin(u), np.cos(u) * np.cos(1.7), np.cos(u) * np.sin(1.7)], -1)
    return t, r, v


def dataset(t, r, v, A_bn, mode=None):
    q = np.asarray(quaternion_from_matrix(jnp.asarray(A_bn)))
    data = {"q_bn": (("time", "q_index"), q), "r_eci": (("time", "axis"), r),
            "v_eci": (("time", "axis"), v)}
    if mode is not None:
        data["mode"] = ("time", mode)
    return xr.Dataset(data, coords={"time": t})


@pytest.mark.parametrize("frame, convention, boresight", [
    ("compass1-orbit", "compass1", [0, 0, 1]), ("nadir-x-orbit", "nadir-x", [1, 0, 0])])
def test_known_rotation_gives_its_angles(frame, convention, boresight):
    t, r, v = circular()
    A_tn = orbit_frame(r, v, convention)
    rotvec = np.radians([3.0, -2.0, 5.0])
    A_bt = Rotation.from_rotvec(rotvec).as_matrix().T  # body rotated by rotvec from target
    ds = dataset(t, r, v, A_bt[None] @ A_tn)
    np.testing.assert_allclose(attitude_error(ds, frame), np.broadcast_to(rotvec, (t.size, 3)),
                               atol=1e-12)
    # the boresight's angle to nadir: the rotation moves it by the angle between b and R b
    b = np.asarray(boresight, float)
    expected = np.degrees(np.arccos(b @ Rotation.from_rotvec(rotvec).as_matrix() @ b))
    np.testing.assert_allclose(nadir_error_deg(ds, boresight), expected, atol=1e-9)


def test_mode_switches_are_listed_with_their_times():
    t, r, v = circular(6)
    ds = dataset(t, r, v, orbit_frame(r, v, "compass1"), mode=np.array([0, 0, 1, 1, 2, 1]))
    assert mode_switches(ds) == [{"time_s": t[2], "from": 0, "to": 1},
                                 {"time_s": t[4], "from": 1, "to": 2},
                                 {"time_s": t[5], "from": 2, "to": 1}]
