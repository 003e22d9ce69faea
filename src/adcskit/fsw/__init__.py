"""Flight software: the algorithms that run on the satellite's computer, as a public library.

Each law the scenario names is one file (``bdot``, ``detumble_track``, ``magnetic_lqr``,
``pointing``, ``sequence``, ``idle``; the estimator ``estimation``), an ``adcskit.controller.Law``
that builds itself from its table; the algorithms they share (``control``, ``determination``,
``filters``, ``guidance``, ``vector_determination``) are functions and small modules.

Every function is JAX, batched over leading dimensions, and states its equation and source.
The on-board reference models (low-precision Sun, sidereal time, the int16 field map) live in
``adcskit.ephemeris.onboard``, where the ephemeris stage evaluates them; the orbit frames and the
shadow test in ``adcskit.geometry``. They are exported here as part of the library.
"""

from adcskit.ephemeris.onboard import FieldMap, build_field_map, gast, gmst, low_precision_sun
from adcskit.fsw.bdot import BDotController, StateVariableFilter
from adcskit.fsw.control import (
    K_LQR_COMPASS1,
    K_LQR_REDUCED_YAW,
    allocate_magnetorquers,
    allocate_magnetorquers_and_wheels,
    lqr_dipole,
    normalised_bdot_dipole,
    pd_tracking_torque,
)
from adcskit.fsw.determination import q_method, quest, svd_method, triad
from adcskit.fsw.detumble_track import DetumbleTrack
from adcskit.fsw.estimation import MEKF, Estimated, farrenkopf_steady_state
from adcskit.fsw.filters import (
    Butterworth,
    butterworth,
    orthonormalise,
    rate_from_attitude_matrices,
    rate_from_quaternions,
)
from adcskit.fsw.idle import Idle
from adcskit.fsw.magnetic_lqr import MagneticLQR
from adcskit.fsw.pointing import PointingController
from adcskit.fsw.sequence import SequenceController
from adcskit.fsw.vector_determination import VectorDetermination
from adcskit.geometry import in_cylindrical_shadow, orbit_frame
from adcskit.synthesis.default_gains import normalised_bdot_gain

__all__ = [
    "BDotController", "StateVariableFilter", "K_LQR_COMPASS1", "K_LQR_REDUCED_YAW",
    "allocate_magnetorquers", "allocate_magnetorquers_and_wheels", "lqr_dipole",
    "normalised_bdot_dipole", "normalised_bdot_gain", "pd_tracking_torque", "q_method", "quest",
    "svd_method", "triad", "Butterworth", "butterworth", "orthonormalise",
    "rate_from_attitude_matrices", "rate_from_quaternions", "DetumbleTrack", "MagneticLQR",
    "VectorDetermination", "FieldMap", "build_field_map", "in_cylindrical_shadow", "gast",
    "gmst", "low_precision_sun", "orbit_frame", "MEKF", "Estimated", "farrenkopf_steady_state",
    "Idle", "PointingController", "SequenceController",
]
