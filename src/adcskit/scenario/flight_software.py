"""The flight-software tables of a scenario: ``[fsw]`` and the tables of its laws.

Keys carry their unit where it is not SI (``cutoff_rad_s`` is SI and says so; the MEKF's noise
in deg/h and deg/sqrt(h), converted where the filter is built, ``adcskit.fsw.estimation``).
Which law runs is ``controller`` (and ``estimator``): a name of ``adcskit.scenario.laws``,
where each law's required values and checks are, or of a law added with
``adcskit.register``, whose own table then sits beside these as ``[fsw.<name>]``.
"""

from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from adcskit.scenario.common import (
    MAX_DIPOLE_AM2,
    MAX_FREQUENCY_RAD_S,
    MAX_GAIN,
    MAX_GYRO_DEG_PER_H,
    MAX_RATE_RAD_S,
    MAX_TIME_S,
    MIN_FREQUENCY_RAD_S,
    MIN_RATE_RAD_S,
    MIN_SIGMA_DEG,
    Angle,
    PositiveFloat,
    Strict,
    distinct,
    vector3,
    within,
)
from adcskit.scenario.laws import known_law
from adcskit.scenario.pointing import GuidanceTable, Pointing, Sequence
from adcskit.scenario.tle import require_tle

Cutoff = within(MIN_FREQUENCY_RAD_S, MAX_FREQUENCY_RAD_S)  # a filter's cutoff [rad/s]
Duration = within(0.0, MAX_TIME_S)
MAX_BDOT_GAIN = 1e12  # |C| [A m^2 s/T]: Compass-1's bound is 3.4e3
MAX_RESET_SAMPLES = 10**6
MAX_LQR_WEIGHT = 1e12  # q, k1, k2 of eq. 5.44: Compass-1's are 2e4, 1e-3, 1e-5
LQR_WEIGHTS = ("weight_q", "weight_k1", "weight_k2")


class BDot(Strict):
    gain: Annotated[float, Field(ge=-MAX_BDOT_GAIN, lt=0)] | None = Field(
        None, description="C of m = C dB/dt [A m^2 s/T], negative; none: the bound "
        "-m_max / (|w_0| B_max) of Gießelmann eq. 7.3 for this spacecraft "
        "(adcskit.synthesis.default_gains)")
    cutoff_rad_s: Cutoff | None = Field(
        None, description="state-variable filter w_c [rad/s] of the field rate, required "
        "where B-dot runs (Gießelmann: 2.0)")
    discretisation: Literal["forward-euler", "exact"] = Field(
        "forward-euler", description="forward-euler (Gießelmann eq. 5.13) or exact exp(-w_c Ts)")
    engage_delay_s: Duration = 0.0
    """no command for this long after the start (filter settling) [s]"""


class OnboardModels(Strict):
    """What the flight computer uses as references (Gießelmann §6.3): truth or on-board."""

    orbit: Literal["truth", "tle", "tle-sgp"] = Field(
        "truth", description="the on-board orbit: truth, or the stored TLE propagated by SGP4 "
        "(tle) or by SGP, Spacetrack Report No. 3 (tle-sgp), as Gießelmann §6.3.1 does")
    tle_line1: str | None = None
    """orbit = tle: first line of the on-board TLE"""
    tle_line2: str | None = None
    """orbit = tle: second line of the on-board TLE"""
    sun: Literal["truth", "low-precision"] = "truth"
    """on-board Sun: the truth, or the low-precision model (Gießelmann eq. 6.27-6.32)"""
    sun_constants: Literal["thesis", "almanac"] = "almanac"
    """low-precision Sun: the Astronomical Almanac's constants (the published standard) or the
    ones Gießelmann 2006 prints (thesis)"""
    field: Literal["truth", "map"] = "truth"
    """on-board field: the truth, or a latitude-argument map of the IGRF (Gießelmann §6.3)"""
    map_step_deg: within(0.01, 90.0) | None = None
    """field = map: grid step of the map [deg]"""
    earth_rotation: Literal["gmst", "gcrs"] = Field(
        "gmst", description="field = map: the Earth rotation the map is looked up with: gmst "
        "(Gießelmann eq. 6.43-6.44, a rotation of date about z) or gcrs (the full "
        "GCRS-to-ITRS rotation, precession-nutation included, the frame of the truth)")
    map_cell_error: bool = Field(
        False, description="field = map: the map's own error stored beside it, per cell the "
        "covariance of its lookup against the full IGRF (computed on the ground with the map, "
        "adcskit.ephemeris.onboard.cell_error_covariance); the MEKF's field-error states "
        "take the covariance of the cell the spacecraft is in")
    map_nodes: Literal["sampled", "least-squares"] = Field(
        "sampled", description="field = map: the map's node vectors: the IGRF's unit vector "
        "at each node (sampled, Gießelmann §6.3.4), or the nodes whose bilinear lookup is "
        "closest to the IGRF over the cells (least-squares: the same memory, 2.5x less error "
        "on a 2.5 deg grid, adcskit.ephemeris.onboard.least_squares_nodes)")

    @model_validator(mode="after")
    def _tle(self):
        if self.orbit != "truth":
            require_tle(self, f"orbit '{self.orbit}'")
        return self

    @model_validator(mode="after")
    def _options_of_a_map(self):
        if self.map_cell_error and self.field != "map":
            raise ValueError(f"map_cell_error = true: the error of an on-board map; expected "
                             f"field = \"map\", got \"{self.field}\"")
        if self.map_nodes != "sampled" and self.field != "map":
            raise ValueError(f"map_nodes = \"{self.map_nodes}\": the nodes of an on-board map; "
                             f"expected field = \"map\", got \"{self.field}\"")
        if (self.map_nodes == "least-squares" and self.map_step_deg is not None
                and abs(360.0 / self.map_step_deg - round(360.0 / self.map_step_deg)) > 1e-9):
            raise ValueError(f"map_step_deg = {self.map_step_deg}: a least-squares map closes "
                             f"on itself in longitude; expected a step that divides 360 deg")
        return self


Weights = Annotated[list[within(0.0, 1e6)], Field(min_length=3, max_length=3)]


class Determination(Strict):
    """Weights of [magnetometer, Sun, horizon]; when not given, the normalised inverse variances
    of the three directions, a_i = sigma_i^-2 / sum_j sigma_j^-2 (the QUEST measurement model,
    Shuster & Oh 1981; Markley & Crassidis 2014, ch. 5), from the sensors' own noise (see
    ``adcskit.fsw.vector_determination.determination_weights``)."""

    method: Literal["svd", "quest", "quest-sum-of-weights", "q-method", "triad"] = Field(
        "svd", description="quest-sum-of-weights: QUEST with the thesis's lambda ~ sum w "
        "(Gießelmann 2006, eq. 6.22) in place of the Newton-refined eigenvalue")
    weights: Weights | None = Field(
        None, description="weights of the magnetometer, Sun and horizon vectors; none: from "
        "the sensors' noise (inverse variance, normalised)")
    weights_no_horizon: Weights | None = Field(
        None, description="the weights while the horizon sensor sees no Earth; none: from the "
        "magnetometer's and Sun sensors' noise")


class Detumble(Strict):
    """Normalised B-dot D = -(k_w/|B|) d(B/|B|)/dt (Pareschi eq. 33-36)."""

    gain_kw: within(1e-9, MAX_GAIN) | None = Field(
        None, description="k_w [kg m^2/s]; default 2 n (1 + sin xi) I_min (eq. 36)")
    xi_deg: Angle | None = Field(
        None, description="orbit inclination to the magnetic equator; default from the IGRF "
        "dipole axis at epoch")
    derivative_order: Annotated[int, Field(ge=1, le=8)] = 1
    """order of the Butterworth filter of the field derivative"""
    derivative_cutoff_rad_s: Cutoff | None = Field(
        None, description="cutoff of that filter [rad/s]; required when detumble-track starts "
        "in detumble (Pareschi: 0.06)")
    exit_rate_per_s: within(MIN_RATE_RAD_S, MAX_RATE_RAD_S) | None = Field(
        None, description="leave detumble when the norm of the filtered d(B/norm B)/dt falls "
        "below this [1/s]; required unless exit_time_s is given (Pareschi: 0.003)")
    exit_time_s: within(0.0, MAX_TIME_S, low_excluded=True) | None = Field(
        None, description="exit by timer instead (Giesselmann §7.5: one orbit)")
    min_time_s: Duration | None = Field(
        None, description="stay in detumble at least this long (derivative filter settling) "
        "[s]; required with exit_rate_per_s (Pareschi: 60)")


class Tracking(Strict):
    """Nonlinear PD tracking of LVLH (Pareschi eq. 37-40) and its allocation."""

    k1: within(1e-9, MAX_GAIN) | None = Field(
        None, description="proportional gain k1 of M = -k1 eps - k2 w_BL [N m] (Pareschi eq. "
        "40, eps of eq. 37), required for detumble-track (Pareschi: 0.001)")
    k2: within(1e-9, MAX_GAIN) | None = Field(
        None, description="derivative gain k2 [N m s] (Pareschi eq. 40), required for "
        "detumble-track (Pareschi: 0.6)")
    filters: bool = Field(True, description="Butterworth filters on the determined attitude")
    gyroscopic_compensation: bool = Field(
        False, description="add w x (I w + h_w) to the PD torque (not in the document: without "
        "it a wheel's momentum h costs a steady error of about n h / (2 k1))")
    reference_rate: Literal["mean-motion", "orbit"] = Field(
        "mean-motion", description="w_LN as n z_L (eq. 38) or |r x v| / r^2 z_L (exact "
        "for a Keplerian orbit)")
    attitude_filter_order: Annotated[int, Field(ge=1, le=8)] = 2
    """order of the Butterworth filter on the determined attitude"""
    attitude_cutoff_rad_s: Cutoff | None = Field(
        None, description="its cutoff [rad/s], required with filters (Pareschi: 0.5)")
    rate_filter_order: Annotated[int, Field(ge=1, le=8)] = 1
    """order of the Butterworth filter on the rate estimate"""
    rate_cutoff_rad_s: Cutoff | None = Field(
        None, description="its cutoff [rad/s], required with filters (Pareschi: 1.0)")
    rate_source: Literal["attitude", "gyro"] = "attitude"
    """rate from differentiated attitudes, or from the gyro"""
    allocation: Literal["magnetorquers-wheels", "magnetorquers"] = "magnetorquers-wheels"
    """share the torque between torquers and wheels (Pareschi eq. 45-48), or torquers only"""
    wheel_threshold_t: within(1e-9, 1e-2) | None = None
    """magnetorquers-wheels: use the x wheel while |B_x| >= this, else the y wheel [T]
    (Pareschi eq. 45-48)"""


class LQR(Strict):
    """Magnetic LQR m = u x B - m_p, u = -K x (Giesselmann eq. 5.20, 7.8, 7.9); outage
    (§7.3.10): no command in eclipse or while the Sun is unseen or inside the cone of
    ``nadir_cone_deg`` about the payload boresight +b3 (needs sun sensors)."""

    gains: Literal["compass1", "reduced-yaw"] | list[list[float]] | None = Field(
        None, description="compass1 (eq. 7.8), reduced-yaw (eq. 7.9), a 3x6 matrix, or none: "
        "synthesised for this inertia and orbit as in eq. 5.31-5.44 "
        "(adcskit.synthesis.default_gains) with the weights below")
    weight_q: Annotated[float, Field(gt=0, le=MAX_LQR_WEIGHT)] | None = Field(
        None, description="q of the synthesised gain's state weight, Q = q^2/2 [k1^2 I, "
        "k1 k2 I; k1 k2 I, k2^2 I] (eq. 5.44); default 20000 (Gießelmann §5.2.6); not with "
        "gains")
    weight_k1: Annotated[float, Field(gt=0, le=MAX_LQR_WEIGHT)] | None = Field(
        None, description="k1 of eq. 5.44, on the attitude error (the error quaternion's "
        "vector part); default 0.001")
    weight_k2: Annotated[float, Field(gt=0, le=MAX_LQR_WEIGHT)] | None = Field(
        None, description="k2 of eq. 5.44, on its rate [s]; default 1e-5")
    parasitic_dipole_am2: vector3(MAX_DIPOLE_AM2) = [0.0, 0.0, 0.0]
    """known parasitic dipole m_p subtracted from the command, body axes [A m^2] (§7.3.7)"""
    attitude: Literal["determined", "ideal"] = "determined"
    """feed back the determined attitude, or the true one (ideal)"""
    outage: bool = False
    """no command in eclipse, with the Sun unseen or near the payload boresight (§7.3.10)"""
    nadir_cone_deg: Annotated[float, Field(ge=0, lt=90)] | None = Field(
        None, description="half-angle of the outage cone about +b3 [deg], required with outage "
        "(Compass-1: 45)")

    @field_validator("gains")
    @classmethod
    def _shape(cls, v):
        if isinstance(v, list) and np.shape(v) != (3, 6):
            raise ValueError(f"shape {np.shape(v)}: expected a 3x6 gain matrix")
        return v

    @model_validator(mode="after")
    def _gains_or_weights(self):
        given = [k for k in LQR_WEIGHTS if getattr(self, k) is not None]
        if self.gains is not None and given:
            raise ValueError(f"{given[0]} = {getattr(self, given[0])!r} with gains = "
                             f"{self.gains!r}: the weights set the synthesised gain; expected "
                             "one of gains and the weights")
        return self


class MEKFTable(Strict):
    """Multiplicative EKF of attitude and gyro bias (Markley & Crassidis 2014, ch. 6; see
    adcskit.fsw.estimation). The noise it assumes comes from the sensors' tables unless
    given here."""

    initial_attitude_sigma_deg: within(MIN_SIGMA_DEG, 180.0) | None = Field(
        None, description="P0 attitude block: this 1 sigma per axis; default: each start "
        "takes the covariance of the frame it starts from (the star tracker's, or QUEST's of "
        "the unit vectors, Shuster 1981)")
    initial_bias_sigma_deg_per_h: within(MIN_SIGMA_DEG, MAX_GYRO_DEG_PER_H) = Field(
        10.0, description="P0 bias block: this 1 sigma per axis")
    initial_covariance: list[list[float]] | None = Field(
        None, description="6x6 P0 (rad^2, rad^2/s, rad^2/s^2) replacing the two sigmas")
    measurements: list[Literal["star_tracker", "magnetometer", "sun", "horizon"]] = Field(
        ["star_tracker", "magnetometer", "sun", "horizon"],
        description="updates used where the spacecraft has the sensor")
    sigma_v_deg_per_sqrt_h: within(0.0, MAX_GYRO_DEG_PER_H) | None = Field(
        None, description="assumed angle random walk; default the gyro's")
    sigma_u_deg_per_h_per_sqrt_h: within(0.0, MAX_GYRO_DEG_PER_H) | None = Field(
        None, description="assumed rate random walk; default the gyro's, with its bias "
        "instability's short-term drift 2 sigma_b^2 / tau added")
    field_model_sigma_deg: within(0.0, 180.0) | None = Field(
        None, description="error of the on-board field direction per axis (1 sigma); default: "
        "none with the true field on board, the map's own error with fsw.onboard.field = map")
    field_model_correlation_s: within(0.0, MAX_TIME_S) | None = Field(
        None, description="its correlation time (first-order Gauss-Markov, estimated as three "
        "more filter states); 0: white, added to the magnetometer's noise; default: the 1/e "
        "time of the map error's autocorrelation over the first orbit (0 without a map)")
    magnetometer_bias_sigma_nt: within(0.0, 1e6) = Field(
        0.0, description="prior 1 sigma per axis of the magnetometer's bias [nT], estimated as "
        "three more filter states (random constants, as the gyro's bias); 0: none assumed")
    magnetometer_scale_sigma: within(0.0, 1.0) = Field(
        0.0, description="prior 1 sigma per axis of the magnetometer's scale-factor error "
        "(sensors.magnetometer.scale_factor: 0.01 is 1 %), estimated as three more filter "
        "states (random constants); 0: none assumed")
    consistency_window: Annotated[int, Field(ge=2, le=100_000)] = 40
    """updates in the moving mean of NIS / dof that says the filter is consistent
    (estimate-converged waits for it)"""
    vector_sigma_floor_deg: within(MIN_SIGMA_DEG, 180.0) = Field(
        0.05, description="least angular sigma of a unit-vector observation (the MEKF: of the "
        "magnetometer and horizon sensor, and the Sun's along its line)")
    reset_nis: within(1.0, 1e6) = Field(
        21.1, description="normalised innovation above which a step counts as diverging "
        "(chi-square, 3 dof, 1 - 1e-4)")
    reset_samples: Annotated[int, Field(ge=1, le=MAX_RESET_SAMPLES)] = 5
    """consecutive samples above reset_nis before the filter restarts"""
    feeds_controller: bool = Field(
        True, description="the controller (magnetic-lqr, detumble-track, pointing and the "
        "pointing modes of a sequence) takes the estimate")

    @field_validator("measurements")
    @classmethod
    def _distinct(cls, v):
        return distinct(v, "sensors")

    @field_validator("initial_covariance")
    @classmethod
    def _positive_definite(cls, v):
        if v is None:
            return v
        P = np.asarray(v, float)
        if P.shape != (6, 6):
            raise ValueError(f"shape {P.shape}: expected a 6x6 matrix")
        if not np.allclose(P, P.T, rtol=1e-12, atol=0):
            raise ValueError("not symmetric; expected a symmetric positive-definite 6x6 matrix")
        ev = np.linalg.eigvalsh(P)
        if ev[0] <= 0:
            raise ValueError(f"smallest eigenvalue {ev[0]:.3g}: expected a positive-definite "
                             "6x6 matrix")
        return v


MAX_EXTERNAL_PARAMETERS = 32  # ADCSKIT_FSW_MAX_PARAMETERS of adcskit_fsw.h


class ExternalFlightCode(Strict):
    """external: a team's compiled flight code through the C interface adcskit_fsw.h
    (docs/flight_software_in_the_loop.md), one process per run"""

    library: str | None = Field(
        None, description="the shared library (.so) built against adcskit_fsw.h, relative to "
        "the scenario file; required where fsw.controller = \"external\"")
    tick_time_limit_s: within(0.0, MAX_TIME_S, low_excluded=True) | None = Field(
        None, description="the most one tick may take on the flight computer [s] (none: "
        "fsw.period_s, real time); a tick past it ends the run")
    isolation: Literal["process", "library-copy"] = Field(
        "process", description="process: the flight code in a process of its own (a crash or "
        "a hung tick ends the run, not the simulator); library-copy: a private copy of the "
        "library loaded into the simulator's process (about 10x less time a tick; a crash "
        "ends the simulator, a hung tick hangs it)")
    parameters: Annotated[list[within(-1e300, 1e300)], Field(
        max_length=MAX_EXTERNAL_PARAMETERS)] = Field(
        [], description="the team's own numbers, passed in order to adcskit_fsw_init "
        "(config.parameters)")
    guidance: GuidanceTable | None = None
    """the reference A_RN, w_RN, w_RN' passed each tick (inputs A_rn ...; none: zeros)"""

    @field_validator("library")
    @classmethod
    def _exists(cls, v):
        if v is not None and not Path(v).is_file():
            raise ValueError(f"no such file ({Path(v).resolve()}); expected a shared library "
                             "built against adcskit_fsw.h, its path relative to the scenario "
                             "file")
        return v


class FlightSoftware(Strict):
    period_s: PositiveFloat | None = Field(
        None, description="flight-software period [s], a multiple of simulation.step_s; "
        "required when there is flight software (a controller, an estimator); without it the "
        "sensors sample every step unless their rate_hz says otherwise")
    controller: str = Field(
        "bdot", description="bdot (Gießelmann §5.1), detumble-track (Pareschi §7), "
        "magnetic-lqr (§5.2), pointing (quaternion feedback on reaction wheels), sequence "
        "(modes with transitions), external (compiled flight code, adcskit_fsw.h), none, or a "
        "law added with adcskit.register")
    initial_mode: Literal["detumble", "track"] = Field(
        "detumble", description="detumble-track: start in this mode")
    bdot: BDot = BDot()
    """bdot: gain and state-variable filter"""
    determination: Determination = Determination()
    """attitude determination from vector measurements"""
    detumble: Detumble = Detumble()
    """detumble-track: the normalised B-dot phase and its exit"""
    tracking: Tracking = Tracking()
    """detumble-track: the nonlinear PD tracking phase"""
    lqr: LQR = LQR()
    """magnetic-lqr: gains, parasitic dipole, outage"""
    pointing: Pointing = Pointing()
    """pointing: guidance, quaternion-feedback gains, slew limit, dumping"""
    sequence: Sequence = Sequence()
    """sequence: the modes and their transitions"""
    external: ExternalFlightCode = ExternalFlightCode()
    """external: the team's compiled flight code, its parameters and guidance"""
    onboard: OnboardModels = OnboardModels()
    """the reference models the flight computer uses"""
    estimator: str = Field(
        "none", description="mekf: attitude and gyro-bias filter in front of the controller; "
        "none; or an estimator added with adcskit.register")
    mekf: MEKFTable = MEKFTable()
    """mekf: initial covariance, noise, measurements and reset rule"""

    @field_validator("controller", "estimator")
    @classmethod
    def _registered(cls, v, info):
        return known_law(info.field_name, v)
