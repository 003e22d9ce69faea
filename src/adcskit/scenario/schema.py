"""The scenario schema: what a run needs, validated, SI units inside.

Keys carry their unit where it is not SI (``altitude_km``, ``inclination_deg``); a misspelled key
is an error, never ignored.
"""

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from adcskit.scenario.budget import check_budget
from adcskit.scenario.common import PositiveFloat, Strict, Vector3
from adcskit.scenario.common import is_multiple as _is_multiple
from adcskit.scenario.dispersions import Distribution, check_paths
from adcskit.scenario.hardware import Actuators, Geometry, Sensors


class Spacecraft(Strict):
    inertia_kg_m2: list[list[float]] | Vector3 = Field(
        description="inertia about the centre of mass in body axes: 3x3 matrix or its diagonal"
    )
    inertia_deployed_kg_m2: list[list[float]] | Vector3 | None = Field(
        None, description="inertia after deployment (Pareschi §4); none: no deployment")
    deploy_time_s: Annotated[float, Field(ge=0)] | None = Field(
        None, description="deploy at this time (otherwise on the flight software's mode flag)")
    residual_dipole_am2: Vector3 = [0.0, 0.0, 0.0]
    cg_m: Vector3 = Field([0.0, 0.0, 0.0], description="centre of mass from the geometric centre")
    geometry: Geometry = Geometry()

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
    tle_line2: str | None = None
    semi_major_axis_km: Annotated[float, Field(gt=0, le=1e6)] | None = Field(
        None, description="at most 1e6 km (the Earth's sphere of influence is 0.9e6 km)")
    eccentricity: Annotated[float, Field(ge=0, lt=1)] | None = None
    inclination_deg: Annotated[float, Field(ge=0, le=180)] | None = None
    raan_deg: float | None = None
    arg_perigee_deg: float | None = None
    true_anomaly_deg: float | None = None

    @field_validator("tle_line1", "tle_line2")
    @classmethod
    def _tle_line(cls, v, info):
        from adcskit.ephemeris.orbit import check_tle_line

        return v if v is None else check_tle_line(v, int(info.field_name[-1]))

    @model_validator(mode="after")
    def _complete(self):
        if self.model == "sgp4":
            if self.tle_line1 is None or self.tle_line2 is None:
                raise ValueError("model 'sgp4' needs tle_line1 and tle_line2")
            from adcskit.ephemeris.orbit import parse_tle

            parse_tle(self.tle_line1, self.tle_line2)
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
    gravity_gradient: bool = True
    drag: bool = False
    srp: bool = False
    residual_dipole: bool = False
    srp_model: Literal["optical", "reflectance"] = Field(
        "optical", description="optical: Pareschi eq. 12; reflectance: Giesselmann eq. 3.5")
    reflectance: Annotated[float, Field(ge=0, le=1)] = 0.6
    solar_flux_w_m2: PositiveFloat = 1361.0
    shadow: Literal["cylindrical", "conical"] = "cylindrical"
    atmosphere: Literal["exponential", "exponential-table", "nrlmsis"] = "exponential-table"
    exponential_rho0_kg_m3: PositiveFloat = Field(1.585e-12, description="exponential: rho0")
    exponential_h0_km: Annotated[float, Field(ge=0)] = Field(450.0, description="exponential: h0")
    exponential_scale_height_km: PositiveFloat = Field(60.828, description="exponential: H")
    f107_sfu: PositiveFloat = Field(150.0, description="F10.7 of the previous day (nrlmsis)")
    f107a_sfu: PositiveFloat = Field(150.0, description="81-day mean F10.7 (nrlmsis)")
    ap: Annotated[float, Field(ge=0, le=400)] = Field(15.0, description="daily Ap (nrlmsis)")


class Dynamics(Strict):
    kinematics: Literal["quaternion", "euler-312-313"] = "quaternion"
    euler_switch_tolerance: Annotated[float, Field(gt=0, lt=0.7)] = Field(
        0.1, description="switch 312 -> 313 when |cos theta| < tol, 313 -> 312 when |sin theta| "
        "< tol (Pareschi §5); below 0.7 so that the new set is never near its own singularity")


class Initial(Strict):
    w_bn_body_rad_s: Vector3 = [0.0, 0.0, 0.0]
    q_bn: Annotated[list[float], Field(min_length=4, max_length=4)] = [0.0, 0.0, 0.0, 1.0]
    euler_312_deg: Vector3 | None = Field(
        None, description="initial attitude as 312 angles (phi, theta, psi); replaces q_bn")
    relative_to: Literal["inertial", "compass1-orbit", "nadir-x-orbit"] = Field(
        "inertial", description="q_bn / euler_312_deg / w_bn_body_rad_s given w.r.t. this "
        "frame at epoch: inertial, or an orbit frame (then the rate is w_bo in body axes)")

    @field_validator("q_bn")
    @classmethod
    def _unit(cls, v):
        n = float(np.linalg.norm(v))
        if abs(n - 1) > 1e-6:
            raise ValueError(f"norm {n:.9g}: expected a unit quaternion [q1, q2, q3, q4]")
        # normalise printed values; leave ones already unit to the last bits (round trips)
        return [x / n for x in v] if abs(n - 1) > 1e-12 else list(v)


MAX_SEED = 2**63 - 1  # the loop's random keys take a signed 64-bit seed


class Simulation(Strict):
    step_s: PositiveFloat = 0.1
    duration_s: PositiveFloat | None = None
    duration_orbits: PositiveFloat | None = None
    log_interval_s: PositiveFloat = 1.0
    ephemeris_step_s: PositiveFloat = 1.0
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
    gain: float = Field(-4000.0, lt=0, description="C of m = C dB/dt [A m^2 s/T], negative")
    cutoff_rad_s: PositiveFloat = Field(2.0, description="state-variable filter w_c")
    discretisation: Literal["forward-euler", "exact"] = Field(
        "forward-euler", description="forward-euler (Gießelmann eq. 5.13) or exact exp(-w_c Ts)")
    engage_delay_s: Annotated[float, Field(ge=0)] = 0.0


class OnboardModels(Strict):
    """What the flight computer uses as references (Gießelmann §6.3): truth or on-board."""

    orbit: Literal["truth", "tle"] = "truth"
    tle_line1: str | None = None
    tle_line2: str | None = None
    sun: Literal["truth", "low-precision"] = "truth"
    sun_constants: Literal["thesis", "almanac"] = "thesis"
    field: Literal["truth", "map"] = "truth"
    map_step_deg: PositiveFloat = 0.5

    @model_validator(mode="after")
    def _tle(self):
        if self.orbit == "tle":
            if self.tle_line1 is None or self.tle_line2 is None:
                raise ValueError("orbit 'tle' needs tle_line1 and tle_line2")
            from adcskit.ephemeris.orbit import parse_tle

            parse_tle(self.tle_line1, self.tle_line2)
        return self


class Determination(Strict):
    """Weights of [magnetometer, Sun, horizon] (Pareschi Table 7: alpha_1, alpha_2)."""

    method: Literal["svd", "quest", "q-method", "triad"] = "svd"
    weights: Vector3 = [0.80, 0.15, 0.05]
    weights_no_horizon: Vector3 = [0.80, 0.20, 0.0]


class Detumble(Strict):
    """Normalised B-dot D = -(k_w/|B|) d(B/|B|)/dt (Pareschi eq. 33-36)."""

    gain_kw: PositiveFloat | None = Field(
        None, description="k_w [kg m^2/s]; default 2 n (1 + sin xi) I_min (eq. 36)")
    xi_deg: float | None = Field(
        None, description="orbit inclination to the magnetic equator; default from the IGRF "
        "dipole axis at epoch")
    derivative_order: Annotated[int, Field(ge=1, le=8)] = 1
    derivative_cutoff_rad_s: PositiveFloat = 0.06
    exit_rate_per_s: PositiveFloat = 0.003
    exit_time_s: PositiveFloat | None = Field(
        None, description="exit by timer instead (Giesselmann §7.5: one orbit)")
    min_time_s: Annotated[float, Field(ge=0)] = Field(
        60.0, description="stay in detumble at least this long (derivative filter settling)")


class Tracking(Strict):
    """Nonlinear PD tracking of LVLH (Pareschi eq. 37-40) and its allocation."""

    k1: PositiveFloat = 0.001
    k2: PositiveFloat = 0.6
    filters: bool = Field(True, description="Butterworth filters on the determined attitude")
    gyroscopic_compensation: bool = Field(
        False, description="add w x (I w + h_w) to the PD torque (not in the document: without "
        "it a wheel's momentum h costs a steady error of about n h / (2 k1))")
    reference_rate: Literal["mean-motion", "orbit"] = Field(
        "mean-motion", description="w_LN as n z_L (eq. 38) or |r x v| / r^2 z_L (exact "
        "for a Keplerian orbit)")
    attitude_filter_order: Annotated[int, Field(ge=1, le=8)] = 2
    attitude_cutoff_rad_s: PositiveFloat = 0.5
    rate_filter_order: Annotated[int, Field(ge=1, le=8)] = 1
    rate_cutoff_rad_s: PositiveFloat = 1.0
    rate_source: Literal["attitude", "gyro"] = "attitude"
    allocation: Literal["magnetorquers-wheels", "magnetorquers"] = "magnetorquers-wheels"
    wheel_threshold_t: PositiveFloat = 1e-5


class LQR(Strict):
    """Magnetic LQR m = u x B - m_p, u = -K x (Giesselmann eq. 5.20, 7.8, 7.9); outage
    (§7.3.10): no command in eclipse or while the Sun is unseen or inside the cone of
    ``nadir_cone_deg`` about the payload boresight +b3 (needs sun sensors)."""

    gains: Literal["compass1", "reduced-yaw"] | list[list[float]] = "compass1"
    parasitic_dipole_am2: Vector3 = [0.0, 0.0, 0.0]
    attitude: Literal["determined", "ideal"] = "determined"
    outage: bool = True
    nadir_cone_deg: Annotated[float, Field(ge=0, lt=90)] = 45.0

    @field_validator("gains")
    @classmethod
    def _shape(cls, v):
        if isinstance(v, list) and np.shape(v) != (3, 6):
            raise ValueError(f"shape {np.shape(v)}: expected a 3x6 gain matrix")
        return v


class FlightSoftware(Strict):
    period_s: PositiveFloat = 0.5
    controller: Literal["bdot", "none", "detumble-track", "magnetic-lqr"] = "bdot"
    initial_mode: Literal["detumble", "track"] = Field(
        "detumble", description="detumble-track: start in this mode")
    bdot: BDot = BDot()
    determination: Determination = Determination()
    detumble: Detumble = Detumble()
    tracking: Tracking = Tracking()
    lqr: LQR = LQR()
    onboard: OnboardModels = OnboardModels()


class Metrics(Strict):
    """What summary.json reports; pointing metrics need a target frame."""

    detumble_threshold_rad_s: PositiveFloat = 0.005
    target_frame: Literal["compass1-orbit", "nadir-x-orbit", "none"] | None = Field(
        None, description="attitude target: default compass1-orbit for magnetic-lqr, "
        "nadir-x-orbit for detumble-track, none otherwise")
    boresight_body: Vector3 | None = Field(
        None, description="payload boresight, body axes, nominally nadir: default +b3 for "
        "compass1-orbit, +x_b for nadir-x-orbit")
    settled_from_s: Annotated[float, Field(ge=0)] | None = Field(
        None, description="start of the settled window; default: the last half of the run")


class Scenario(Strict):
    """A complete, validated scenario (SI units inside)."""

    name: Annotated[str, Field(min_length=1, max_length=200)] = "scenario"
    description: Annotated[str, Field(max_length=10_000)] = ""
    epoch_utc: str | None = Field(
        None, description="ISO-8601 UTC; defaults to the TLE epoch for sgp4 orbits")
    spacecraft: Spacecraft
    orbit: Orbit
    environment: Environment = Environment()
    dynamics: Dynamics = Dynamics()
    initial: Initial = Initial()
    simulation: Simulation
    fsw: FlightSoftware = FlightSoftware()
    sensors: Sensors = Sensors()
    actuators: Actuators = Actuators()
    metrics: Metrics = Metrics()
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
        from adcskit.ephemeris.time import parse_epoch

        try:
            parse_epoch(v)
        except ValueError:
            raise ValueError("expected an ISO-8601 UTC date such as 2005-11-14T04:09:31Z") from None
        return v

    @model_validator(mode="after")
    def _resolve(self):
        if self.epoch_utc is None:
            if self.orbit.model != "sgp4":
                raise ValueError("epoch_utc is needed for Keplerian orbits")
            from adcskit.ephemeris.orbit import parse_tle

            sat = parse_tle(self.orbit.tle_line1, self.orbit.tle_line2)
            import erfa

            y, mo, d, hmsf = erfa.d2dtf("UTC", 6, sat.jdsatepoch, sat.jdsatepochF)
            self.__dict__["epoch_utc"] = (  # not an assignment: nothing to validate again
                f"{y:04d}-{mo:02d}-{d:02d}T{hmsf[0]:02d}:{hmsf[1]:02d}:{hmsf[2]:02d}."
                f"{hmsf[3]:06d}Z"
            )
        step = self.simulation.step_s
        periods = {"fsw.period_s": self.fsw.period_s}
        for name in ("magnetometer", "sun", "horizon", "gyro"):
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
        if (env.drag or env.srp) and self.spacecraft.geometry.preset == "none":
            raise ValueError(
                "environment.drag/srp need spacecraft.geometry.preset = cube, microsat or custom")
        if self.spacecraft.deploy_time_s is not None and self.spacecraft.inertia_deployed_kg_m2 \
                is None:
            raise ValueError("spacecraft.deploy_time_s needs spacecraft.inertia_deployed_kg_m2")
        check_paths(self.dispersions, self.model_dump(mode="json"))
        lqr = self.fsw.lqr
        if self.fsw.controller == "magnetic-lqr" and (lqr.outage or lqr.attitude == "determined") \
                and self.sensors.sun is None:
            raise ValueError("fsw.lqr: outage and determined attitude need [sensors.sun]; "
                             "expected a sun-sensor table or outage = false, attitude = \"ideal\"")
        wheels = self.actuators.wheels
        if wheels is not None and wheels.initial_speed_rpm is not None and \
                len(wheels.initial_speed_rpm) != len(wheels.axes):
            raise ValueError(
                f"actuators.wheels.initial_speed_rpm has {len(wheels.initial_speed_rpm)} values; "
                f"expected one per wheel ({len(wheels.axes)})")
        check_budget(self)
        self.label_tables()
        return self

    @property
    def inertia(self) -> np.ndarray:
        return np.asarray(self.spacecraft.inertia_kg_m2, float)
