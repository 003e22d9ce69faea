"""The scenario schema: what a run needs, validated, SI units inside.

Keys carry their unit where it is not SI (``altitude_km``, ``inclination_deg``); a misspelled key
is an error, never ignored.
"""

import math
from typing import Annotated, Literal

import erfa
import numpy as np
from pydantic import Field, field_validator, model_validator

from adcskit.constants import MU_EARTH
from adcskit.scenario.budget import check_budget
from adcskit.scenario.common import (
    NonNegative,
    PositiveFloat,
    Strict,
    TimeRangeError,
    Vector3,
    parse_epoch,
    unit_quaternion,
)
from adcskit.scenario.common import is_multiple as _is_multiple
from adcskit.scenario.dispersions import Distribution, check_paths
from adcskit.scenario.hardware import Actuators, Geometry, Sensors
from adcskit.scenario.pointing import Pointing, Sequence
from adcskit.scenario.tle import check_tle_line, parse_tle, require_tle


class Spacecraft(Strict):
    inertia_kg_m2: list[list[float]] | Vector3 = Field(
        description="inertia about the centre of mass in body axes: 3x3 matrix or its diagonal"
    )
    inertia_deployed_kg_m2: list[list[float]] | Vector3 | None = Field(
        None, description="inertia after deployment (Pareschi §4); none: no deployment")
    deploy_time_s: Annotated[float, Field(ge=0)] | None = Field(
        None, description="deploy at this time (otherwise on the flight software's mode flag)")
    residual_dipole_am2: Vector3 = [0.0, 0.0, 0.0]
    """the spacecraft's own dipole, body axes [A m^2] (see environment.residual_dipole)"""
    cg_m: Vector3 = Field([0.0, 0.0, 0.0], description="centre of mass from the geometric centre")
    geometry: Geometry = Geometry()
    """the surfaces that drag and solar pressure act on"""
    mass_kg: PositiveFloat | None = Field(
        None, description="total mass [kg] (recorded with the results; the attitude loop does "
        "not need it)")

    @field_validator("inertia_kg_m2", "inertia_deployed_kg_m2")
    @classmethod
    def _physical_inertia(cls, v):
        if v is None:
            return v
        I = np.diag(v) if np.ndim(v) == 1 else np.asarray(v, float)
        if I.shape != (3, 3):
            raise ValueError(f"shape {I.shape}: expected a 3x3 matrix or 3 diagonal values")
        if not np.allclose(I, I.T, rtol=1e-12, atol=0):
            raise ValueError("not symmetric; expected a symmetric 3x3 matrix in kg m^2")
        ev = np.linalg.eigvalsh(I)
        if ev[0] <= 0:
            raise ValueError(
                f"eigenvalues {ev.tolist()} are not all positive; expected a positive-definite "
                "matrix in kg m^2"
            )
        if ev[0] + ev[1] < ev[2] * (1 - 1e-12):
            raise ValueError(
                f"principal moments {ev.tolist()} break the triangle inequality "
                "I1 + I2 >= I3 that every rigid body obeys"
            )
        return I.tolist()


class Orbit(Strict):
    model: Literal["sgp4", "kepler", "kepler-j2"] = Field(
        description="sgp4 from a TLE; kepler two-body; kepler-j2 with J2 secular drift"
    )
    tle_line1: str | None = None
    """sgp4: first line of the two-line element set (69 characters, checksum)"""
    tle_line2: str | None = None
    """sgp4: second line of the two-line element set"""
    semi_major_axis_km: Annotated[float, Field(gt=0, le=1e6)] | None = None
    """kepler: semi-major axis [km], at most 1e6 km (the Earth's sphere of influence is 0.9e6 km)"""
    eccentricity: Annotated[float, Field(ge=0, lt=1)] | None = None
    """kepler: eccentricity, 0 <= e < 1"""
    inclination_deg: Annotated[float, Field(ge=0, le=180)] | None = None
    """kepler: inclination to the GCRS equator [deg]"""
    raan_deg: float | None = None
    """kepler: right ascension of the ascending node [deg]"""
    arg_perigee_deg: float | None = None
    """kepler: argument of perigee [deg]"""
    true_anomaly_deg: float | None = None
    """kepler: true anomaly at epoch [deg]"""

    @field_validator("tle_line1", "tle_line2")
    @classmethod
    def _tle_line(cls, v, info):
        return v if v is None else check_tle_line(v, int(info.field_name[-1]))

    @property
    def period_s(self) -> float:
        """Orbital period [s]: 2 pi / n from the TLE's Kozai mean motion for SGP4,
        2 pi / sqrt(mu / a^3) for Keplerian elements."""
        if self.model == "sgp4":
            return 2 * math.pi / (parse_tle(self.tle_line1, self.tle_line2).no_kozai / 60.0)
        return 2 * math.pi / math.sqrt(MU_EARTH / (self.semi_major_axis_km * 1e3) ** 3)

    @model_validator(mode="after")
    def _complete(self):
        if self.model == "sgp4":
            require_tle(self, "model 'sgp4'")
        else:
            need = ["semi_major_axis_km", "eccentricity", "inclination_deg", "raan_deg",
                    "arg_perigee_deg", "true_anomaly_deg"]
            missing = [k for k in need if getattr(self, k) is None]
            if missing:
                raise ValueError(f"model {self.model!r} needs {', '.join(missing)}")
            perigee_km = self.semi_major_axis_km * (1 - self.eccentricity)
            if perigee_km < 6378.137:
                raise ValueError(
                    f"perigee radius {perigee_km:.1f} km is inside the Earth; expected "
                    "semi_major_axis_km * (1 - eccentricity) > 6378.137"
                )
        return self


class Environment(Strict):
    magnetic_field: Literal["igrf", "dipole", "orbit-dipole"] = Field(
        "igrf", description="igrf (spherical harmonics), dipole (tilted centred dipole, degree 1 "
        "IGRF), orbit-dipole (Gießelmann eq. 5.24)")
    igrf_degree: Annotated[int, Field(ge=1, le=13)] = 13
    """igrf: highest degree of the spherical-harmonic expansion (1..13)"""
    igrf_model: Literal["IGRF-14", "IGRF-10"] = Field(
        "IGRF-14", description="coefficients of igrf, dipole and the on-board field map: "
        "IGRF-14 (1900-2030) or IGRF-10 as printed in Gießelmann 2006, Appendix D (2005-2010)")
    gravity_gradient: bool = True
    """apply the gravity-gradient torque"""
    drag: bool = False
    """apply the aerodynamic torque of the facets (needs a geometry)"""
    srp: bool = False
    """apply the solar-radiation-pressure torque of the facets (needs a geometry)"""
    residual_dipole: bool = False
    """apply the torque of spacecraft.residual_dipole_am2 in the field"""
    srp_model: Literal["optical", "reflectance"] = Field(
        "optical", description="optical: Pareschi eq. 12; reflectance: Giesselmann eq. 3.5")
    reflectance: Annotated[float, Field(ge=0, le=1)] | None = None
    """srp_model = reflectance: the reflectivity r of Gießelmann eq. 3.5"""
    solar_flux_w_m2: PositiveFloat = 1361.0
    """solar flux at 1 AU [W/m^2]"""
    shadow: Literal["cylindrical", "conical"] = "cylindrical"
    """Earth's shadow: cylindrical (umbra only) or conical (umbra and penumbra)"""
    atmosphere: Literal["exponential", "exponential-table", "nrlmsis"] = "exponential-table"
    """drag density: exponential (one layer), exponential-table (layers), nrlmsis (2.1)"""
    exponential_rho0_kg_m3: PositiveFloat | None = Field(
        None, description="exponential: rho0 of rho = rho0 exp(-(h - h0) / H), required (the "
        "layer of the orbit's altitudes: Vallado 2013, Table 8-4, e.g. 1.585e-12 at 450 km)")
    exponential_h0_km: Annotated[float, Field(ge=0)] | None = Field(
        None, description="exponential: base altitude h0 [km], required")
    exponential_scale_height_km: PositiveFloat | None = Field(
        None, description="exponential: scale height H [km], required (Vallado 2013, Table 8-4: "
        "60.828 at 450 km)")
    f107_sfu: PositiveFloat = Field(150.0, description="F10.7 of the previous day (nrlmsis)")
    f107a_sfu: PositiveFloat = Field(150.0, description="81-day mean F10.7 (nrlmsis)")
    ap: Annotated[float, Field(ge=0, le=400)] = Field(15.0, description="daily Ap (nrlmsis)")


class Dynamics(Strict):
    kinematics: Literal["quaternion", "euler-312-313"] = "quaternion"
    """attitude state: a quaternion, or Euler angles switching 312/313 (Pareschi §5)"""
    euler_switch_tolerance: Annotated[float, Field(gt=0, lt=0.7)] = Field(
        0.1, description="switch 312 -> 313 when |cos theta| < tol, 313 -> 312 when |sin theta| "
        "< tol (Pareschi §5); below 0.7 so that the new set is never near its own singularity")
    wheel_gyroscopic: bool = Field(
        True, description="keep the wheels' gyroscopic torque -w x h_w in Euler's equation; "
        "false gives the plant of Pareschi eq. 32 (I w' = -w x I w + tau - h_w')")


class Initial(Strict):
    w_bn_body_rad_s: Vector3 = [0.0, 0.0, 0.0]
    """initial body rate, body axes [rad/s] (w.r.t. the frame of relative_to)"""
    q_bn: Annotated[list[float], Field(min_length=4, max_length=4)] = [0.0, 0.0, 0.0, 1.0]
    """initial quaternion [q1, q2, q3, q4], scalar last (w.r.t. the frame of relative_to)"""
    euler_312_deg: Vector3 | None = Field(
        None, description="initial attitude as 312 angles (phi, theta, psi); replaces q_bn")
    relative_to: Literal["inertial", "compass1-orbit", "nadir-x-orbit"] = Field(
        "inertial", description="q_bn / euler_312_deg / w_bn_body_rad_s given w.r.t. this "
        "frame at epoch: inertial, or an orbit frame (then the rate is w_bo in body axes)")

    @field_validator("q_bn")
    @classmethod
    def _unit(cls, v):
        return unit_quaternion(v)


MAX_SEED = 2**63 - 1  # the loop's random keys take a signed 64-bit seed


class Simulation(Strict):
    step_s: PositiveFloat = 0.1
    """integration step of the truth dynamics (RK4) [s]"""
    duration_s: PositiveFloat | None = None
    """run length [s] (or duration_orbits)"""
    duration_orbits: PositiveFloat | None = None
    """run length in orbital periods (or duration_s)"""
    log_interval_s: PositiveFloat = 1.0
    """interval of the logged samples in results.nc [s], a multiple of step_s"""
    ephemeris_step_s: PositiveFloat = 1.0
    """grid of the precomputed orbit and environment, interpolated in the loop [s]"""
    seed: Annotated[int, Field(ge=0, le=MAX_SEED)] = Field(
        0, description="seed of the run's random numbers")

    @model_validator(mode="after")
    def _duration(self):
        if (self.duration_s is None) == (self.duration_orbits is None):
            raise ValueError("give exactly one of duration_s and duration_orbits")
        if not _is_multiple(self.log_interval_s, self.step_s):
            raise ValueError(
                f"log_interval_s = {self.log_interval_s} is not a multiple of step_s = "
                f"{self.step_s}; expected an integer number of steps"
            )
        return self


class BDot(Strict):
    gain: Annotated[float, Field(lt=0)] | None = Field(
        None, description="C of m = C dB/dt [A m^2 s/T], negative; none: the bound "
        "-m_max / (|w_0| B_max) of Gießelmann eq. 7.3 for this spacecraft "
        "(adcskit.synthesis.default_gains)")
    cutoff_rad_s: PositiveFloat | None = Field(
        None, description="state-variable filter w_c [rad/s] of the field rate, required "
        "where B-dot runs (Gießelmann: 2.0)")
    discretisation: Literal["forward-euler", "exact"] = Field(
        "forward-euler", description="forward-euler (Gießelmann eq. 5.13) or exact exp(-w_c Ts)")
    engage_delay_s: Annotated[float, Field(ge=0)] = 0.0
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
    map_step_deg: PositiveFloat | None = None
    """field = map: grid step of the map [deg]"""

    @model_validator(mode="after")
    def _tle(self):
        if self.orbit != "truth":
            require_tle(self, f"orbit '{self.orbit}'")
        return self


class Determination(Strict):
    """Weights of [magnetometer, Sun, horizon]; when not given, the normalised inverse variances
    of the three directions, a_i = sigma_i^-2 / sum_j sigma_j^-2 (the QUEST measurement model,
    Shuster & Oh 1981; Markley & Crassidis 2014, ch. 5), from the sensors' own noise (see
    ``adcskit.build.determination_weights``)."""

    method: Literal["svd", "quest", "quest-sum-of-weights", "q-method", "triad"] = Field(
        "svd", description="quest-sum-of-weights: QUEST with the thesis's lambda ~ sum w "
        "(Gießelmann 2006, eq. 6.22) in place of the Newton-refined eigenvalue")
    weights: Vector3 | None = Field(
        None, description="weights of the magnetometer, Sun and horizon vectors; none: from "
        "the sensors' noise (inverse variance, normalised)")
    weights_no_horizon: Vector3 | None = Field(
        None, description="the weights while the horizon sensor sees no Earth; none: from the "
        "magnetometer's and Sun sensors' noise")


class Detumble(Strict):
    """Normalised B-dot D = -(k_w/|B|) d(B/|B|)/dt (Pareschi eq. 33-36)."""

    gain_kw: PositiveFloat | None = Field(
        None, description="k_w [kg m^2/s]; default 2 n (1 + sin xi) I_min (eq. 36)")
    xi_deg: float | None = Field(
        None, description="orbit inclination to the magnetic equator; default from the IGRF "
        "dipole axis at epoch")
    derivative_order: Annotated[int, Field(ge=1, le=8)] = 1
    """order of the Butterworth filter of the field derivative"""
    derivative_cutoff_rad_s: PositiveFloat | None = Field(
        None, description="cutoff of that filter [rad/s]; required when detumble-track starts "
        "in detumble (Pareschi: 0.06)")
    exit_rate_per_s: PositiveFloat | None = Field(
        None, description="leave detumble when the norm of the filtered d(B/norm B)/dt falls "
        "below this [1/s]; required unless exit_time_s is given (Pareschi: 0.003)")
    exit_time_s: PositiveFloat | None = Field(
        None, description="exit by timer instead (Giesselmann §7.5: one orbit)")
    min_time_s: Annotated[float, Field(ge=0)] | None = Field(
        None, description="stay in detumble at least this long (derivative filter settling) "
        "[s]; required with exit_rate_per_s (Pareschi: 60)")


class Tracking(Strict):
    """Nonlinear PD tracking of LVLH (Pareschi eq. 37-40) and its allocation."""

    k1: PositiveFloat | None = Field(
        None, description="proportional gain k1 of M = -k1 eps - k2 w_BL [N m] (Pareschi eq. "
        "40, eps of eq. 37), required for detumble-track (Pareschi: 0.001)")
    k2: PositiveFloat | None = Field(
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
    attitude_cutoff_rad_s: PositiveFloat | None = Field(
        None, description="its cutoff [rad/s], required with filters (Pareschi: 0.5)")
    rate_filter_order: Annotated[int, Field(ge=1, le=8)] = 1
    """order of the Butterworth filter on the rate estimate"""
    rate_cutoff_rad_s: PositiveFloat | None = Field(
        None, description="its cutoff [rad/s], required with filters (Pareschi: 1.0)")
    rate_source: Literal["attitude", "gyro"] = "attitude"
    """rate from differentiated attitudes, or from the gyro"""
    allocation: Literal["magnetorquers-wheels", "magnetorquers"] = "magnetorquers-wheels"
    """share the torque between torquers and wheels (Pareschi eq. 45-48), or torquers only"""
    wheel_threshold_t: PositiveFloat | None = None
    """magnetorquers-wheels: use the x wheel while |B_x| >= this, else the y wheel [T]
    (Pareschi eq. 45-48)"""


class LQR(Strict):
    """Magnetic LQR m = u x B - m_p, u = -K x (Giesselmann eq. 5.20, 7.8, 7.9); outage
    (§7.3.10): no command in eclipse or while the Sun is unseen or inside the cone of
    ``nadir_cone_deg`` about the payload boresight +b3 (needs sun sensors)."""

    gains: Literal["compass1", "reduced-yaw"] | list[list[float]] | None = Field(
        None, description="compass1 (eq. 7.8), reduced-yaw (eq. 7.9), a 3x6 matrix, or none: "
        "synthesised for this inertia and orbit as in eq. 5.31-5.44 "
        "(adcskit.synthesis.default_gains)")
    parasitic_dipole_am2: Vector3 = [0.0, 0.0, 0.0]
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


class MEKF(Strict):
    """Multiplicative EKF of attitude and gyro bias (Markley & Crassidis 2014, ch. 6; see
    adcskit.fsw.estimation). The noise it assumes comes from the sensors' tables unless
    given here."""

    initial_attitude_sigma_deg: PositiveFloat = Field(
        2.0, description="P0 attitude block: this 1 sigma per axis")
    initial_bias_sigma_deg_per_h: PositiveFloat = Field(
        10.0, description="P0 bias block: this 1 sigma per axis")
    initial_covariance: list[list[float]] | None = Field(
        None, description="6x6 P0 (rad^2, rad^2/s, rad^2/s^2) replacing the two sigmas")
    measurements: list[Literal["star_tracker", "magnetometer", "sun", "horizon"]] = Field(
        ["star_tracker", "magnetometer", "sun", "horizon"],
        description="updates used where the spacecraft has the sensor")
    sigma_v_deg_per_sqrt_h: NonNegative | None = Field(
        None, description="assumed angle random walk; default the gyro's")
    sigma_u_deg_per_h_per_sqrt_h: NonNegative | None = Field(
        None, description="assumed rate random walk; default the gyro's, with its bias "
        "instability's short-term drift 2 sigma_b^2 / tau added")
    field_model_sigma_deg: NonNegative = Field(
        0.5, description="error of the on-board field direction, added to the magnetometer's")
    vector_sigma_floor_deg: PositiveFloat = Field(
        0.05, description="least angular sigma of a unit-vector observation")
    reset_nis: PositiveFloat = Field(
        21.1, description="normalised innovation above which a step counts as diverging "
        "(chi-square, 3 dof, 1 - 1e-4)")
    reset_samples: Annotated[int, Field(ge=1)] = 5
    """consecutive samples above reset_nis before the filter restarts"""
    feeds_controller: bool = Field(
        True, description="the controller (magnetic-lqr, detumble-track, pointing and the "
        "pointing modes of a sequence) takes the estimate")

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


class FlightSoftware(Strict):
    period_s: PositiveFloat | None = Field(
        None, description="flight-software period [s], a multiple of simulation.step_s; "
        "required when there is flight software (a controller, an estimator); without it the "
        "sensors sample every step unless their rate_hz says otherwise")
    controller: Literal["bdot", "none", "detumble-track", "magnetic-lqr", "pointing",
                        "sequence"] = "bdot"
    """bdot (Gießelmann §5.1), detumble-track (Pareschi §7), magnetic-lqr (§5.2), pointing
    (quaternion feedback on reaction wheels), sequence (modes with transitions), none"""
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
    onboard: OnboardModels = OnboardModels()
    """the reference models the flight computer uses"""
    estimator: Literal["none", "mekf"] = Field(
        "none", description="mekf: attitude and gyro-bias filter in front of the controller")
    mekf: MEKF = MEKF()
    """mekf: initial covariance, noise, measurements and reset rule"""


class Metrics(Strict):
    """What summary.json reports; pointing metrics need a target frame."""

    detumble_threshold_rad_s: PositiveFloat = Field(
        0.005, description="detumbled once |w_bn| stays below this [rad/s] (the criterion of "
        "Gießelmann 2006, §7.2: a rate a controller can take over from)")
    target_frame: Literal["compass1-orbit", "nadir-x-orbit", "none"] | None = Field(
        None, description="attitude target: default compass1-orbit for magnetic-lqr, "
        "nadir-x-orbit for detumble-track, none otherwise")
    boresight_body: Vector3 | None = Field(
        None, description="payload boresight, body axes, nominally nadir: default +b3 for "
        "compass1-orbit, +x_b for nadir-x-orbit")
    settled_from_s: Annotated[float, Field(ge=0)] | None = Field(
        None, description="start of the settled window; default: the last half of the run")
    pointing_requirement_deg: PositiveFloat = Field(
        1.0, description="pointing controllers: the boresight error a slew must reach and the "
        "requirement line of the pointing plot")


def _coil_command(sc, user_controller: bool) -> str | None:
    """What in the flight software commands the coils (None: nothing does). A user's controller
    is checked when its command reaches the coils (``Magnetorquers.command``)."""
    fsw = sc.fsw
    if user_controller:
        return None
    if fsw.controller in ("bdot", "detumble-track", "magnetic-lqr"):
        return f"fsw.controller = \"{fsw.controller}\" commands the coils"
    if fsw.controller == "pointing" and fsw.pointing.dumping.enabled:
        return "fsw.pointing.dumping.enabled = true commands the coils"
    if fsw.controller == "sequence":
        for m in fsw.sequence.modes:
            if m.law == "bdot" or (m.law == "pointing" and m.dumping):
                return f"fsw.sequence mode \"{m.name}\" commands the coils"
    return None


def _runs_bdot(sc, user_controller: bool) -> str | None:
    fsw = sc.fsw
    if user_controller:
        return None
    if fsw.controller == "bdot":
        return "fsw.controller = \"bdot\" filters the field rate"
    if fsw.controller == "sequence":
        for m in fsw.sequence.modes:
            if m.law == "bdot":
                return f"fsw.sequence mode \"{m.name}\" runs B-dot"
    return None


def _lqr_outage(sc, user_controller: bool) -> str | None:
    if not user_controller and sc.fsw.controller == "magnetic-lqr" and sc.fsw.lqr.outage:
        return "fsw.lqr.outage = true stops commanding near the payload boresight"
    return None


def _flight_software(sc, user_controller: bool) -> str | None:
    """What makes the scenario run flight software (None: nothing does)."""
    if user_controller:
        return "a user's controller runs every fsw.period_s"
    if sc.fsw.controller != "none":
        return f"fsw.controller = \"{sc.fsw.controller}\" runs every fsw.period_s"
    if sc.fsw.estimator != "none":
        return f"fsw.estimator = \"{sc.fsw.estimator}\" runs every fsw.period_s"
    if sc.actuators.magnetorquer.measurement_window_s > 0:
        return "actuators.magnetorquer.measurement_window_s divides the flight-software period"
    return None


def _one_layer_atmosphere(sc, user_controller: bool) -> str | None:
    if sc.environment.atmosphere == "exponential":
        return "environment.atmosphere = \"exponential\" is one layer rho0 exp(-(h - h0) / H)"
    return None


def _tracks(sc, user_controller: bool) -> str | None:
    if not user_controller and sc.fsw.controller == "detumble-track":
        return "fsw.controller = \"detumble-track\" tracks with the PD of Pareschi eq. 40"
    return None


def _filters_tracking(sc, user_controller: bool) -> str | None:
    if _tracks(sc, user_controller) and sc.fsw.tracking.filters:
        return "fsw.tracking.filters = true filters the determined attitude"
    return None


def _hybrid_allocation(sc, user_controller: bool) -> str | None:
    if _tracks(sc, user_controller) and sc.fsw.tracking.allocation == "magnetorquers-wheels":
        return "fsw.tracking.allocation = \"magnetorquers-wheels\" picks a wheel by |B_x|"
    return None


def _detumbles(sc, user_controller: bool) -> str | None:
    if _tracks(sc, user_controller) and sc.fsw.initial_mode == "detumble":
        return "fsw.controller = \"detumble-track\" starts in detumble (fsw.initial_mode)"
    return None


def _exits_by_rate(sc, user_controller: bool) -> str | None:
    if _detumbles(sc, user_controller) and sc.fsw.detumble.exit_time_s is None:
        return "detumble ends on the field-direction rate (no fsw.detumble.exit_time_s)"
    return None


def _reflectance_srp(sc, user_controller: bool) -> str | None:
    if sc.environment.srp and sc.environment.srp_model == "reflectance":
        return "environment.srp_model = \"reflectance\" scales the pressure by (1 + r)"
    return None


def _field_map(sc, user_controller: bool) -> str | None:
    if sc.fsw.onboard.field == "map":
        return "fsw.onboard.field = \"map\" stores the field on a latitude-longitude grid"
    return None


#: values a scenario must give when it uses them (no mission's value is a default):
#: (dotted path, what makes it needed, what is expected)
REQUIRED = (
    ("fsw.period_s", _flight_software,
     "the flight-software period [s], a multiple of simulation.step_s"),
    ("actuators.magnetorquer.max_dipole_am2", _coil_command,
     "the saturation dipole of each coil [A m^2], one value or three (x, y, z)"),
    ("environment.exponential_rho0_kg_m3", _one_layer_atmosphere,
     "the layer's density [kg/m^3] (Vallado 2013, Table 8-4) or atmosphere = "
     "\"exponential-table\""),
    ("environment.exponential_h0_km", _one_layer_atmosphere, "the layer's base altitude [km]"),
    ("environment.exponential_scale_height_km", _one_layer_atmosphere,
     "the layer's scale height [km]"),
    ("fsw.bdot.cutoff_rad_s", _runs_bdot,
     "the state-variable filter's cutoff w_c [rad/s] (Gießelmann: 2.0)"),
    ("fsw.lqr.nadir_cone_deg", _lqr_outage,
     "the outage cone's half-angle about +b3 [deg] (Compass-1: 45)"),
    ("environment.reflectance", _reflectance_srp,
     "the surface's reflectivity r, 0..1 (Gießelmann Table 7.3: 0.6)"),
    ("fsw.onboard.map_step_deg", _field_map,
     "the map's grid step in latitude and longitude [deg] (Compass-1: 0.5, Gießelmann §6.3)"),
    ("fsw.tracking.k1", _tracks, "the proportional gain k1 [N m] (Pareschi: 0.001)"),
    ("fsw.tracking.k2", _tracks, "the derivative gain k2 [N m s] (Pareschi: 0.6)"),
    ("fsw.tracking.attitude_cutoff_rad_s", _filters_tracking,
     "the attitude filter's cutoff [rad/s] (Pareschi: 0.5) or filters = false"),
    ("fsw.tracking.rate_cutoff_rad_s", _filters_tracking,
     "the rate filter's cutoff [rad/s] (Pareschi: 1.0) or filters = false"),
    ("fsw.tracking.wheel_threshold_t", _hybrid_allocation,
     "the field component [T] above which the x wheel is used (Pareschi §10.2: 1e-5)"),
    ("fsw.detumble.derivative_cutoff_rad_s", _detumbles,
     "the field-derivative filter's cutoff [rad/s] (Pareschi: 0.06)"),
    ("fsw.detumble.exit_rate_per_s", _exits_by_rate,
     "the exit threshold on the field direction's rate [1/s] (Pareschi: 0.003) or "
     "exit_time_s"),
    ("fsw.detumble.min_time_s", _exits_by_rate,
     "the least time in detumble [s] while the derivative filter settles (Pareschi: 60)"),
)


def missing_message(path: str, reason: str) -> str:
    """The one-line error for the value ``REQUIRED`` at ``path``, needed for ``reason``."""
    expected = next(e for p, _, e in REQUIRED if p == path)
    return f"{path}: missing; {reason}; expected {expected}"


def missing_required(sc, user_controller: bool = False) -> str | None:
    """The one-line error for the first value ``REQUIRED`` that ``sc`` needs and lacks (with
    ``user_controller``: for a run whose controller replaces ``[fsw]``); None if complete."""
    for path, needed_by, _ in REQUIRED:
        value = sc
        for key in path.split("."):
            value = getattr(value, key)
        reason = needed_by(sc, user_controller) if value is None else None
        if reason:
            return missing_message(path, reason)
    return None


def _is_xy_pair(axes) -> bool:
    """Two wheels along +x and +y (the hybrid allocation of Pareschi eq. 45-48)."""
    a = np.asarray(axes, float)
    return a.shape == (2, 3) and np.allclose(a / np.linalg.norm(a, axis=1, keepdims=True),
                                             np.eye(3)[:2])


class Scenario(Strict):
    """A complete, validated scenario (SI units inside)."""

    name: Annotated[str, Field(min_length=1, max_length=200)] = "scenario"
    """the scenario's name (results, reports, campaign files)"""
    description: Annotated[str, Field(max_length=10_000)] = ""
    """what the scenario is and where its values come from (the results' comment)"""
    epoch_utc: str | None = Field(
        None, description="ISO-8601 UTC; defaults to the TLE epoch for sgp4 orbits")
    spacecraft: Spacecraft
    """mass properties, geometry and residual dipole of the spacecraft"""
    orbit: Orbit
    """the truth orbit: SGP4 from a TLE, or Keplerian elements"""
    environment: Environment = Environment()
    """the field, disturbances and atmosphere models along the orbit"""
    dynamics: Dynamics = Dynamics()
    """attitude kinematics of the truth model"""
    initial: Initial = Initial()
    """attitude and body rate at epoch"""
    simulation: Simulation
    """integration step, duration, logging and the run's seed"""
    fsw: FlightSoftware = FlightSoftware()
    """the flight software: rate, controller, determination, mode logic"""
    sensors: Sensors = Sensors()
    """magnetometer, sun sensors, horizon sensor and gyro models"""
    actuators: Actuators = Actuators()
    """magnetorquers and reaction wheels"""
    metrics: Metrics = Metrics()
    """what summary.json reports and against which target"""
    dispersions: dict[str, Distribution] = Field(
        {}, description="field path -> distribution, drawn per run from its seed "
        "(see adcskit.scenario.dispersions)")

    @field_validator("name", "description")
    @classmethod
    def _printable(cls, v, info):
        allowed = "\n\t" if info.field_name == "description" else ""
        bad = next((c for c in v if not c.isprintable() and c not in allowed), None)
        if bad is not None:
            raise ValueError(f"contains the control character {bad!r}; expected printable text")
        return v

    @field_validator("epoch_utc")
    @classmethod
    def _iso(cls, v):
        if v is None:
            return v
        try:
            parse_epoch(v)
        except TimeRangeError:
            raise
        except ValueError:
            raise ValueError("expected an ISO-8601 UTC date such as 2005-11-14T04:09:31Z") from None
        return v

    @model_validator(mode="after")
    def _resolve(self):
        if self.epoch_utc is None:
            if self.orbit.model != "sgp4":
                raise ValueError("epoch_utc is needed for Keplerian orbits")
            sat = parse_tle(self.orbit.tle_line1, self.orbit.tle_line2)
            y, mo, d, hmsf = erfa.d2dtf("UTC", 6, sat.jdsatepoch, sat.jdsatepochF)
            self.__dict__["epoch_utc"] = (  # not an assignment: nothing to validate again
                f"{y:04d}-{mo:02d}-{d:02d}T{hmsf[0]:02d}:{hmsf[1]:02d}:{hmsf[2]:02d}."
                f"{hmsf[3]:06d}Z"
            )
        missing = missing_required(self)
        if missing:
            raise ValueError(missing)
        step = self.simulation.step_s
        periods = {} if self.fsw.period_s is None else {"fsw.period_s": self.fsw.period_s}
        for name in ("magnetometer", "sun", "horizon", "gyro", "star_tracker"):
            sensor = getattr(self.sensors, name)
            if sensor is not None and sensor.rate_hz is not None:
                periods[f"sensors.{name}.rate_hz"] = 1.0 / sensor.rate_hz
        for key, period in periods.items():
            if not _is_multiple(period, step):
                value = period if key == "fsw.period_s" else 1.0 / period
                raise ValueError(
                    f"{key} = {value:.6g} gives a period of {period:.6g} s, not a multiple of "
                    f"simulation.step_s = {step}; expected an integer number of steps")
        window = self.actuators.magnetorquer.measurement_window_s
        if window > 0 and (not _is_multiple(window, step) or window >= self.fsw.period_s):
            raise ValueError(
                f"actuators.magnetorquer.measurement_window_s = {window}: expected a multiple of "
                f"simulation.step_s = {step} shorter than fsw.period_s = {self.fsw.period_s}")
        env = self.environment
        if env.igrf_model == "IGRF-10" and not "2005" <= self.epoch_utc[:4] < "2010":
            raise ValueError(
                f"environment.igrf_model = \"IGRF-10\" covers 2005.0-2010.0, epoch_utc = "
                f"{self.epoch_utc}; expected an epoch in 2005-2009 or igrf_model = \"IGRF-14\"")
        if (env.drag or env.srp) and self.spacecraft.geometry.preset == "none":
            raise ValueError(
                "environment.drag/srp need spacecraft.geometry.preset = cube, microsat or custom")
        if self.spacecraft.deploy_time_s is not None and self.spacecraft.inertia_deployed_kg_m2 \
                is None:
            raise ValueError("spacecraft.deploy_time_s needs spacecraft.inertia_deployed_kg_m2")
        if self.dispersions:  # a drawn scenario has none: no dump of it to read
            check_paths(self.dispersions, self.model_dump(mode="json"))
        lqr = self.fsw.lqr
        if self.fsw.controller == "magnetic-lqr" and (lqr.outage or lqr.attitude == "determined") \
                and self.sensors.sun is None:
            raise ValueError("fsw.lqr: outage and determined attitude need [sensors.sun]; "
                             "expected a sun-sensor table or outage = false, attitude = \"ideal\"")
        if self.fsw.estimator == "mekf":
            self._check_mekf()
        wheels = self.actuators.wheels
        if wheels is not None and wheels.initial_speed_rpm is not None and \
                len(wheels.initial_speed_rpm) != len(wheels.axes):
            raise ValueError(
                f"actuators.wheels.initial_speed_rpm has {len(wheels.initial_speed_rpm)} values; "
                f"expected one per wheel ({len(wheels.axes)})")
        check_budget(self)
        self.label_tables()
        return self

    def _check_mekf(self):
        gyro = self.sensors.gyro
        if gyro is None:
            raise ValueError("fsw.estimator = \"mekf\" needs [sensors.gyro]; expected a gyro "
                             "table or estimator = \"none\"")
        if gyro.rate_hz is not None and abs(gyro.rate_hz * self.fsw.period_s - 1) > 1e-9:
            raise ValueError(f"sensors.gyro.rate_hz = {gyro.rate_hz}: the MEKF propagates with "
                             "each gyro sample; expected the flight-software rate "
                             f"{1 / self.fsw.period_s:.6g} Hz (or no rate_hz)")
        present = {"star_tracker": self.sensors.star_tracker, "magnetometer": True,
                   "sun": self.sensors.sun, "horizon": self.sensors.horizon}
        used = [m for m in self.fsw.mekf.measurements if present[m] is not None]
        if "star_tracker" not in used and len(used) < 2:
            raise ValueError(f"fsw.mekf.measurements = {used} on this spacecraft: the filter "
                             "starts from one frame; expected the star tracker or two "
                             "unit-vector sensors (magnetometer with sun or horizon)")

    def _check_estimate_transitions(self):
        knows = self.fsw.estimator != "none" and self.fsw.mekf.feeds_controller
        for i, m in enumerate(self.fsw.sequence.modes):
            for j, tr in enumerate(m.transitions):
                if tr.when == "estimate-converged" and not knows:
                    raise ValueError(
                        f"fsw.sequence.modes[{i}].transitions[{j}].when = "
                        f"\"estimate-converged\" with fsw.estimator = "
                        f"\"{self.fsw.estimator}\" (feeds_controller = "
                        f"{str(self.fsw.mekf.feeds_controller).lower()}); expected "
                        "fsw.estimator = \"mekf\" feeding the controller")

    @model_validator(mode="after")
    def _pointing(self):
        fsw = self.fsw
        wheels = self.actuators.wheels
        hybrid = fsw.controller == "detumble-track" and wheels is not None and \
            fsw.tracking.allocation == "magnetorquers-wheels"
        if hybrid and not _is_xy_pair(wheels.axes):
            raise ValueError(
                f"actuators.wheels.axes = {wheels.axes}: fsw.tracking.allocation = "
                "\"magnetorquers-wheels\" (Pareschi eq. 45-48) drives one x and one y wheel; "
                "expected axes [[1, 0, 0], [0, 1, 0]], allocation = \"magnetorquers\" or "
                "fsw.controller = \"pointing\"")
        if fsw.controller == "sequence" and not fsw.sequence.modes:
            raise ValueError("fsw.controller = \"sequence\" needs fsw.sequence.modes")
        if fsw.controller == "sequence":
            self._check_estimate_transitions()
        uses_pointing = fsw.controller == "pointing" or (
            fsw.controller == "sequence" and any(m.law == "pointing" for m in fsw.sequence.modes))
        if not uses_pointing:
            return self
        if not self.fsw.pointing.has_gains():
            raise ValueError("fsw.pointing: no gains; expected natural_frequency_rad_s and "
                             "damping_ratio, or kp_nm and kd_nm_s")
        wheels = self.actuators.wheels
        if wheels is None:
            raise ValueError("fsw.controller = \"pointing\" needs [actuators.wheels]")
        working = [a for i, a in enumerate(wheels.axes) if i not in wheels.failed]
        unit = [np.asarray(a, float) / np.linalg.norm(a) for a in working]
        rank = np.linalg.matrix_rank(np.asarray(unit), tol=1e-6) if working else 0
        if rank < 3:
            raise ValueError(f"actuators.wheels.axes = {wheels.axes}: the {len(working)} working "
                             f"axes span {rank} dimension(s); expected axes spanning all three "
                             "for three-axis pointing")
        return self

    @property
    def inertia(self) -> np.ndarray:
        return np.asarray(self.spacecraft.inertia_kg_m2, float)

    @property
    def duration_s(self) -> float:
        """The run's length [s]: ``simulation.duration_s``, or ``duration_orbits`` periods."""
        sim = self.simulation
        if sim.duration_s is not None:
            return sim.duration_s
        return sim.duration_orbits * self.orbit.period_s
