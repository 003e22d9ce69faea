"""Attitude estimation: the multiplicative extended Kalman filter (MEKF) of a gyro, a star
tracker and unit-vector sensors (Lefferts, Markley & Shuster 1982; Markley & Crassidis 2014,
ch. 6), and the analytic steady state it is checked against.

The estimator contract (shared with the pointing modes): an object with ``init()`` and
``step(state, readings, refs) -> (state, knowledge)``, knowledge = {"q_bn": (4,),
"w_bn_body": (3,), "bias": (3,), "P": (6, 6), "valid": ()}, the MEKF's with "nis" (the largest
normalised innovation squared of the step) and "updates" (how many updates it made) where a
mode sequence's divergence test reads them (``adcskit.fsw.sequence``). ``Estimated`` runs one in
front of any controller (or none), handing it the knowledge as ``readings["knowledge"]``.

MEKF (Markley & Crassidis 2014, §6.2.4, Table 6.3). The global state is q_bn (scalar last)
and the gyro bias b; the filter's state is the six-vector error x = (dtheta, db) with
A(q_true) = A(dq(dtheta)) A(q_hat) (eq. 6.22) and covariance P.

- Propagation over the flight-software period [t_k - dt, t_k] on the gyro's sample at t_k,
  w~, its mean rate over that interval (a rate-integrating gyro, ``adcskit.sensors.gyro``):
  w^ = w~ - b^, q^+ = Omega_bar(w^) q^ with Omega_bar = cos(|w^| dt / 2) I_4 +
  sin(|w^| dt / 2) / |w^| Omega(w^) (eq. 6.60), P+ = Phi P Phi^T + Q with Phi = exp(F dt)
  (``transition_matrix``), F = [[-[w^ x], -I], [0, 0]] (eq. 6.50) and Farrenkopf's discrete
  process noise (eq. 6.93)

      Q = [[(sigma_v^2 dt + sigma_u^2 dt^3 / 3) I, -(sigma_u^2 dt^2 / 2) I],
           [-(sigma_u^2 dt^2 / 2) I,                sigma_u^2 dt I]]

  sigma_v the angle random walk, sigma_u the rate random walk; a Gauss-Markov bias
  instability sigma_b with correlation time tau adds its short-term drift 2 sigma_b^2 / tau
  to sigma_u^2 (the random walk with the same initial slope of the bias variance).
- Star tracker update: y = 2 vec(q_st q^^-1) (sign of the scalar part positive),
  H = [I, 0], R = R_s diag(sigma_c^2, sigma_c^2, sigma_a^2) R_s^T (the datasheet's figures in
  the tracker frame R_s).
- Unit-vector update (magnetometer against the on-board field, Sun sensors against the
  on-board Sun, horizon sensor against the on-board nadir): y = b - A(q^) r,
  H = [[(A(q^) r) x], 0], R = sigma^2 I (the QUEST measurement model, eq. 6.40-6.41; sigma the
  sensor's angular error: magnetometer noise / |B| with the on-board field model's error
  added in quadrature when it is white). Optional extra states, each 3 (Lefferts, Markley &
  Shuster 1982's augmentation, as for the gyro bias): the on-board field's direction error e,
  first-order Gauss-Markov with the covariance C_f the ground measures for the map on the ECI
  axes (``onboard_field_error``; not isotropic: most of the error lies in the plane the field
  turns in), in the magnetometer's prediction A (r + e), H_e = A; where the map carries its
  own error per cell (``fsw.onboard.map_cell_error``), C_f is the covariance of the cell the
  spacecraft is in, C_f(r) (below); the
  magnetometer's bias m [T], a random constant, the reading less m^ as the observation,
  u = (b - m^) / |b - m^|, H_m = (I - u u^T) / |b - m^|; its per-axis scale-factor error s
  (the sensor's b_meas = (1 + s) * b + m + noise, ``adcskit.sensors.magnetometer``), a random
  constant too: the reading corrected, b_c = (b - m^) / (1 + s^) per axis, u = b_c / |b_c|,
  H_s = (I - u u^T) diag(u / (1 + s^)) and H_m = (I - u u^T) diag(1 / (1 + s^)) / |b_c|
  (first order in the errors of m^ and s^; Lefferts, Markley & Shuster 1982; Markley &
  Crassidis 2014, ch. 6), u in H_m and H_s the predicted direction A(q^) r / |A(q^) r|, the
  EKF's Jacobian at the estimate (on the measured direction, the noise in diag(u) correlates
  with the innovation's own and biases the scale's update, most where a field component is
  small). Only the direction is observed: an error along 1 + s^ (a scale common to the
  three axes) does not turn it, H_s (1 + s^) = 0, and keeps its prior.
- Each update in Joseph form P = (I - K H) P (I - K H)^T + K R K^T, K = P H^T (H P H^T + R)^-1
  (eq. 6.35), then the reset q^ = dq(dtheta) q^ (normalised), b^ = b^ + db (eq. 6.29).
- Initialisation from one frame: the star tracker's quaternion, or QUEST of the unit vectors
  (Shuster 1981), with the stated initial covariance P0 and zero bias.
- Divergence: when a normalised innovation y^T S^-1 y exceeds ``reset_nis`` (a chi-square
  quantile, 3 degrees of freedom) on ``reset_samples`` consecutive flight-software steps, or
  the state is not finite, the filter starts again from one frame.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np

from adcskit._linalg import mm, mv, unit
from adcskit._pytree import pytree_dataclass, static
from adcskit.component import Signal
from adcskit.constants import RAD_S_PER_DEG_H, rad_per_s_sqrt_s, rad_per_sqrt_s
from adcskit.controller import Law
from adcskit.dynamics.quaternion import (
    attitude_matrix,
    cross_matrix,
    normalize,
    omega_matrix,
    quaternion_conjugate,
    quaternion_multiply,
)
from adcskit.fsw import determination as det
from adcskit.fsw.vector_determination import (
    magnetometer_sigma_t,
    onboard_field_error,
    sun_sigma_rad,
)
from adcskit.scenario.laws import MEKF as MEKF_RULES
from adcskit.sensors.star_tracker import StarTracker

MEASUREMENTS = ("star_tracker", "magnetometer", "sun", "horizon")


def farrenkopf_process_noise(sigma_v, sigma_u, dt):
    """The discrete process noise of one axis, [[q_theta, q_theta_b], [q_theta_b, q_b]]
    (Markley & Crassidis 2014, eq. 6.93)."""
    return jnp.array([[sigma_v**2 * dt + sigma_u**2 * dt**3 / 3, -sigma_u**2 * dt**2 / 2],
                      [-sigma_u**2 * dt**2 / 2, sigma_u**2 * dt]])


def farrenkopf_steady_state(sigma_v, sigma_u, sigma_n, dt) -> dict:
    """Steady state of the per-axis angle-plus-bias filter (Farrenkopf 1978; Markley &
    Crassidis 2014, §6.4): theta(k+1) = theta(k) - dt b(k) + noise, b(k+1) = b(k) + noise,
    with the process noise of ``farrenkopf_process_noise``, an angle measurement of standard
    deviation sigma_n every dt. The discrete algebraic Riccati equation of that filter,
    solved exactly (Schur method), gives the attitude standard deviations before and after
    the update and the bias one after it [rad, rad/s]."""
    Phi = np.array([[1.0, -dt], [0.0, 1.0]])
    H = np.array([[1.0, 0.0]])
    import scipy.linalg  # here: building a loop without this steady state needs no scipy

    P_minus = scipy.linalg.solve_discrete_are(Phi.T, H.T, np.asarray(farrenkopf_process_noise(
        sigma_v, sigma_u, dt)), np.array([[sigma_n**2]]))
    K = P_minus @ H.T / (H @ P_minus @ H.T + sigma_n**2)
    P_plus = (np.eye(2) - K @ H) @ P_minus
    return {"sigma_att_post_rad": math.sqrt(P_plus[0, 0]),
            "sigma_att_pre_rad": math.sqrt(P_minus[0, 0]),
            "sigma_bias_rad_s": math.sqrt(P_plus[1, 1])}


def farrenkopf_continuous(sigma_v, sigma_u, r):
    """The continuous-measurement limit (Farrenkopf 1978): an angle measured continuously with
    noise spectral density r [rad^2 s] gives p_theta = sqrt(r) sqrt(sigma_v^2 + 2 sigma_u
    sqrt(r)) and p_b = sigma_u sqrt(sigma_v^2 + 2 sigma_u sqrt(r)) (the Riccati equation
    0 = F P + P F^T + Q - P H^T H P / r of F = [[0, -1], [0, 0]]). Returns the standard
    deviations (attitude [rad], bias [rad/s])."""
    root = math.sqrt(sigma_v**2 + 2 * sigma_u * math.sqrt(r))
    return math.sqrt(math.sqrt(r) * root), math.sqrt(sigma_u * root)


def transition_matrix(w, dt):
    """Phi = exp(F dt) of F = [[-[w x], -I], [0, 0]] in closed form (Markley & Crassidis 2014,
    eq. 6.83; theta = |w| dt, W = [w x]):

        Phi11 = I - W sin(theta) / |w| + W^2 (1 - cos theta) / |w|^2
        Phi12 = W (1 - cos theta) / |w|^2 - I dt - W^2 (theta - sin theta) / |w|^3

    with the coefficients written so that they stay exact as |w| -> 0."""
    theta = jnp.linalg.norm(w) * dt
    W = cross_matrix(w)
    s1 = dt * jnp.sinc(theta / jnp.pi)  # sin(theta) / |w|
    c1 = 0.5 * dt**2 * jnp.sinc(theta / (2 * jnp.pi)) ** 2  # (1 - cos theta) / |w|^2
    small = theta < 1e-3
    safe = jnp.where(small, 1.0, theta)
    s2 = dt**3 * jnp.where(small, 1 / 6 - theta**2 / 120, (safe - jnp.sin(safe)) / safe**3)
    eye = jnp.eye(3)
    W2 = mm(W, W)
    top = jnp.concatenate([eye - W * s1 + W2 * c1, W * c1 - eye * dt - W2 * s2], 1)
    return jnp.concatenate([top, jnp.concatenate([jnp.zeros((3, 3)), eye], 1)], 0)


def inverse_3x3(S):
    """S^-1 = adj(S) / det(S) (the innovation covariance, symmetric positive definite)."""
    adj = jnp.stack([jnp.cross(S[1], S[2]), jnp.cross(S[2], S[0]), jnp.cross(S[0], S[1])], 1)
    return adj / jnp.sum(S[0] * adj[:, 0])


def _small_rotation(dtheta):
    """The quaternion of a small rotation vector, (dtheta / 2, 1) normalised (eq. 6.29)."""
    return normalize(jnp.concatenate([0.5 * dtheta, jnp.ones(1)]))


def watches_divergence(scenario) -> bool:
    """A mode sequence's transition tests the estimator's innovations (estimate-diverged)."""
    return scenario.fsw.controller == "sequence" and any(
        tr.when == "estimate-diverged" for m in scenario.fsw.sequence.modes
        for tr in m.transitions)


NIS_DOF = {"star_tracker": 3, "magnetometer": 2, "sun": 2, "horizon": 2}
"""Degrees of freedom of each update's NIS: a unit-vector residual lies across the vector."""


@pytree_dataclass
class MEKF(Law):
    sample_time_s: float  # the flight-software period, the propagation step
    sigma_v: float  # rad/sqrt(s), angle random walk the filter assumes
    sigma_u: float  # rad/s^1.5, rate random walk (bias drift) the filter assumes
    P0: jnp.ndarray  # (6, 6) initial covariance, rad^2 and (rad/s)^2
    R_star_tracker: jnp.ndarray  # (3, 3) body axes, rad^2
    magnetometer_sigma_t: float  # noise of one axis [T]
    field_model_sigma_rad: float  # the on-board field's direction error, per axis
    sun_sigma_rad: float  # one head's slit-angle sigma (the one-frame start's weight)
    horizon_sigma_rad: float
    vector_sigma_floor_rad: float
    reset_nis: float
    field_model_correlation_s: float = 0.0  # 0: white (in R); > 0: augmented GM states
    magnetometer_bias_sigma_t: float = 0.0  # prior sigma of its bias per axis [T]
    magnetometer_scale_sigma: float = 0.0  # prior sigma of its scale-factor error per axis
    field_model_covariance: jnp.ndarray | None = None  # (3, 3) ECI [rad^2]; None: sigma^2 I
    consistent_nis: float = math.inf  # bound of the moving mean of NIS / dof
    consistency_window: int = 40  # updates in the moving mean of NIS / dof
    reset_samples: int = 5
    reports_innovations: bool = static(False)  # knowledge carries nis and updates
    measurements: tuple = static(MEASUREMENTS)  # the ones this spacecraft has and uses
    field_states: bool = static(False)  # the field's error is 3 more states (Gauss-Markov)
    #: their covariance is the map cell's (refs["b_error_cov_eci"]), not field_model_covariance
    field_cell_covariance: bool = static(False)
    magnetometer_bias_states: bool = static(False)  # its bias is 3 more states (constant)
    magnetometer_scale_states: bool = static(False)  # its scale factor too
    one_frame_covariance: bool = static(False)  # a start takes the frame's own covariance
    rules = MEKF_RULES

    @property
    def n_states(self) -> int:
        return (6 + 3 * self.field_states + 3 * self.magnetometer_bias_states
                + 3 * self.magnetometer_scale_states)

    @property
    def _field(self) -> slice:
        """Where the field error's estimate sits in the extra states ``e``."""
        return slice(0, 3 * self.field_states)

    @property
    def _magnetometer_bias(self) -> slice:
        """Where the magnetometer bias's estimate sits in ``e`` [T]."""
        first = 3 * self.field_states
        return slice(first, first + 3 * self.magnetometer_bias_states)

    @property
    def _magnetometer_scale(self) -> slice:
        """Where the magnetometer scale-factor error's estimate sits in ``e``."""
        first = 3 * self.field_states + 3 * self.magnetometer_bias_states
        return slice(first, first + 3 * self.magnetometer_scale_states)

    def corrected_magnetometer(self, b_meas, e):
        """The reading less the bias estimate and divided by (1 + the scale estimate), per
        axis, where they have states: b_c = (b - m^) / (1 + s^)."""
        b = b_meas - e[self._magnetometer_bias] if self.magnetometer_bias_states else b_meas
        return b / (1.0 + e[self._magnetometer_scale]) if self.magnetometer_scale_states else b

    @property
    def signals(self):
        per_sensor = tuple(x for m in self.measurements for x in (
            Signal(f"est_nis_{m}", "1", f"NIS of the {m} update of the step (0 without one; "
                   f"chi-square with {NIS_DOF[m]} dof when consistent)"),
            Signal(f"est_updated_{m}", "1", f"the {m} updated the MEKF at this step"),
            Signal(f"est_innovation_{m}", "1", f"the {m} innovation whitened, L^-1 y with "
                   "S = L L^T (unit covariance when consistent)", ("axis",))))
        return (
            Signal("q_est", "1", "MEKF estimate of A_BN, scalar last", ("q_index",)),
            Signal("w_est", "rad/s", "MEKF body-rate estimate (gyro minus estimated bias)",
                   ("axis",)),
            Signal("bias_est", "rad/s", "MEKF gyro-bias estimate, body axes", ("axis",)),
            Signal("sigma_att_deg", "deg", "MEKF attitude standard deviations (1 sigma, "
                   "square roots of the covariance's diagonal), body axes", ("axis",)),
            Signal("sigma_bias_est", "rad/s", "MEKF gyro-bias standard deviations (1 sigma)",
                   ("axis",)),
            Signal("P_est", "1", "MEKF error covariance (dtheta [rad], db [rad/s])",
                   ("error_state", "error_state_col")),
            Signal("est_valid", "1", "the MEKF is initialised"),
            Signal("est_nis", "1", "largest normalised innovation squared of the step"),
            Signal("est_nis_ratio", "1", "moving mean of NIS / dof over the last "
                   "fsw.mekf.consistency_window updates (1 when consistent)"),
            Signal("est_consistent", "1", "the moving mean of NIS / dof is inside its bound"),
            *per_sensor,
            Signal("att_error_est_deg", "deg", "attitude error of the estimate, truth against "
                   "estimate, body axes (2 vec(q_bn q_est^-1))", ("axis",)),
            *((Signal("magnetometer_bias_est", "T", "MEKF magnetometer-bias estimate, its axes",
                      ("axis",)),
               Signal("sigma_magnetometer_bias_est", "T", "its standard deviations (1 sigma)",
                      ("axis",))) if self.magnetometer_bias_states else ()),
            *((Signal("magnetometer_scale_est", "1", "MEKF magnetometer scale-factor-error "
                      "estimate, its axes", ("axis",)),
               Signal("sigma_magnetometer_scale_est", "1", "its standard deviations (1 sigma)",
                      ("axis",))) if self.magnetometer_scale_states else ()),
        )

    @property
    def ephemeris_needs(self):
        return ("onboard_r_eci", "onboard_sun_eci", "onboard_b_eci") + (
            ("onboard_b_error_cov_eci",) if self.field_cell_covariance else ())

    @classmethod
    def from_config(cls, table, clock, scenario):
        """``[fsw.mekf]``: the noise it assumes from the sensors' own models unless the table
        gives it (the gyro's ARW and RRW, a bias instability's drift 2 sigma_b^2 / tau added to
        sigma_u^2; the star tracker's arcsec in its frame; the magnetometer's sigma, or
        peak / sqrt(3); the sun heads' and horizon sensor's accuracy; the on-board field's
        error from ``onboard_field_error``, the map cell's covariance where the map stores
        it and the table sets no field_model_sigma_deg)."""
        from adcskit._chi_square import chi2_quantile

        cfg, sensors = table, scenario.sensors
        gyro = sensors.gyro
        sigma_v = rad_per_sqrt_s(cfg.sigma_v_deg_per_sqrt_h
                                 if cfg.sigma_v_deg_per_sqrt_h is not None
                                 else gyro.arw_deg_per_sqrt_h)
        if cfg.sigma_u_deg_per_h_per_sqrt_h is not None:
            sigma_u = rad_per_s_sqrt_s(cfg.sigma_u_deg_per_h_per_sqrt_h)
        else:
            sigma_b = gyro.bias_instability_deg_per_h * RAD_S_PER_DEG_H
            sigma_u = math.sqrt(rad_per_s_sqrt_s(gyro.rrw_deg_per_h_per_sqrt_h) ** 2
                                + 2 * sigma_b**2 / gyro.bias_correlation_s)
        one_frame = cfg.initial_covariance is None and cfg.initial_attitude_sigma_deg is None
        attitude_deg = 2.0 if one_frame else cfg.initial_attitude_sigma_deg  # before a start
        P0 = (np.asarray(cfg.initial_covariance) if cfg.initial_covariance is not None
              else np.diag([math.radians(attitude_deg) ** 2] * 3
                           + [(cfg.initial_bias_sigma_deg_per_h * RAD_S_PER_DEG_H) ** 2] * 3))
        present = {"star_tracker": sensors.star_tracker is not None, "magnetometer": True,
                   "sun": sensors.sun is not None, "horizon": sensors.horizon is not None}
        R_st = np.zeros((3, 3))
        if sensors.star_tracker is not None:
            st = StarTracker.from_config(sensors.star_tracker, clock, scenario)
            R_st = st.frame @ np.diag(np.asarray(st.sigma_sensor_rad) ** 2) @ st.frame.T
        field_sigma, field_tau, field_cov = onboard_field_error(scenario)
        measurements = tuple(m for m in cfg.measurements if present[m])
        field_states = "magnetometer" in measurements and field_sigma > 0 and field_tau > 0
        bias_sigma_t = cfg.magnetometer_bias_sigma_nt * 1e-9
        scale_sigma = cfg.magnetometer_scale_sigma
        # the moving mean of n chi-square(d) / d samples: below its 99.9 % quantile
        dof = min((NIS_DOF[m] for m in measurements), default=2)
        window = cfg.consistency_window
        return cls(
            sample_time_s=clock.fsw_period_s, sigma_v=sigma_v, sigma_u=sigma_u,
            P0=jnp.asarray(P0), R_star_tracker=jnp.asarray(R_st),
            magnetometer_sigma_t=magnetometer_sigma_t(scenario, clock),
            field_model_sigma_rad=field_sigma, field_model_correlation_s=field_tau,
            field_model_covariance=jnp.asarray(field_cov),
            sun_sigma_rad=sun_sigma_rad(scenario, clock),
            horizon_sigma_rad=math.radians(sensors.horizon.accuracy_deg) if sensors.horizon
            else 0.0, vector_sigma_floor_rad=math.radians(cfg.vector_sigma_floor_deg),
            reset_nis=cfg.reset_nis,
            consistent_nis=float(chi2_quantile(0.999, dof * window) / (dof * window)),
            consistency_window=window, reset_samples=cfg.reset_samples,
            measurements=measurements, one_frame_covariance=one_frame,
            field_states=field_states,
            field_cell_covariance=field_states and scenario.fsw.onboard.map_cell_error
            and cfg.field_model_sigma_deg is None,
            magnetometer_bias_sigma_t=bias_sigma_t,
            magnetometer_bias_states="magnetometer" in measurements and bias_sigma_t > 0,
            magnetometer_scale_sigma=scale_sigma,
            magnetometer_scale_states="magnetometer" in measurements and scale_sigma > 0,
            reports_innovations=watches_divergence(scenario))

    def init(self):
        zero = jnp.zeros(())
        return {"q": jnp.array([0.0, 0.0, 0.0, 1.0]), "b": jnp.zeros(3),
                "e": jnp.zeros(self.n_states - 6), "P": self.initial_covariance(),
                "ready": jnp.zeros((), bool), "w_gyro": jnp.zeros(3),
                "st_last": jnp.zeros((), jnp.int64), "high_nis": jnp.zeros((), jnp.int64),
                "nis": zero, "nis_ratio": jnp.asarray(2.0 * self.consistent_nis),
                "resets": jnp.zeros((), jnp.int64),
                "sensors": {m: {"nis": zero, "used": jnp.zeros((), bool),
                                "z": jnp.zeros(3)} for m in self.measurements},
                **({"updates": jnp.zeros((), jnp.int64)} if self.reports_innovations else {})}

    @property
    def _field_covariance(self):
        """The field error's steady-state covariance C_f on the ECI axes: the map's measured
        mean(e e^T) (``onboard_field_error``), or sigma_f^2 I."""
        if self.field_model_covariance is None:
            return self.field_model_sigma_rad**2 * jnp.eye(3)
        return self.field_model_covariance

    def field_covariance(self, refs):
        """C_f where the spacecraft is: the stored covariance of its map cell,
        refs["b_error_cov_eci"], with ``field_cell_covariance``; else the one of the orbit."""
        return refs["b_error_cov_eci"] if self.field_cell_covariance else \
            self._field_covariance

    def initial_covariance(self, field_covariance=None):
        """P0, the field error's steady state C_f (``field_covariance``, default the orbit's),
        the magnetometer bias's prior sigma_m^2 I and its scale factor's sigma_s^2 I when
        they have states."""
        if self.n_states == 6:
            return self.P0
        k = 3 * self.field_states
        extra = jnp.diag(jnp.concatenate([
            jnp.zeros(k),
            jnp.full(3 * self.magnetometer_bias_states, self.magnetometer_bias_sigma_t**2),
            jnp.full(3 * self.magnetometer_scale_states, self.magnetometer_scale_sigma**2)]))
        if self.field_states:
            extra = extra.at[:3, :3].set(self._field_covariance if field_covariance is None
                                         else field_covariance)
        return jnp.zeros((self.n_states,) * 2).at[:6, :6].set(self.P0).at[6:, 6:].set(extra)

    # --- the filter's steps ---------------------------------------------------------------
    def propagate(self, q, b, e, P, w_meas, field_covariance=None):
        """Over [t_k - dt, t_k] on the gyro's sample at t_k (its mean rate over that interval,
        ``adcskit.sensors.gyro``); the field error, if it has states, decays as
        a = exp(-dt / tau) with process noise C_f (1 - a^2) (C_f: ``field_covariance``,
        default the orbit's), the discrete first-order Gauss-Markov process whose covariance
        P_f(k + 1) = a^2 P_f(k) + (1 - a^2) C_f stays C_f where C_f is constant; with the
        map cell's C_f(r_k) (``field_cell_covariance``) the same driving noise follows the cell
        (spectral density 2 C_f(r) / tau), so that P_f is the cells' C_f along the track
        averaged over the last tau / 2 or so; the magnetometer bias and scale factor, if they
        have states, are random constants (Phi = I, no process noise)."""
        C_f = self._field_covariance if field_covariance is None else field_covariance
        dt = self.sample_time_s
        w = w_meas - b
        half = 0.5 * jnp.linalg.norm(w) * dt
        Omega_bar = jnp.cos(half) * jnp.eye(4) + 0.5 * dt * jnp.sinc(half / jnp.pi) * \
            omega_matrix(w)
        Phi = transition_matrix(w, dt)
        Q = jnp.kron(farrenkopf_process_noise(self.sigma_v, self.sigma_u, dt), jnp.eye(3))
        if self.n_states > 6:
            n = self.n_states
            a = jnp.exp(-dt / self.field_model_correlation_s) if self.field_states else 1.0
            decay = jnp.concatenate([jnp.full(3 * self.field_states, a),
                                     jnp.ones(3 * self.magnetometer_bias_states
                                              + 3 * self.magnetometer_scale_states)])
            noise = jnp.zeros((n - 6, n - 6))
            if self.field_states:
                noise = noise.at[:3, :3].set(C_f * (1 - a * a))
            Phi = jnp.zeros((n, n)).at[:6, :6].set(Phi).at[6:, 6:].set(jnp.diag(decay))
            Q = jnp.zeros((n, n)).at[:6, :6].set(Q).at[6:, 6:].set(noise)
            e = decay * e
        return normalize(mv(Omega_bar, q)), b, e, mm(mm(Phi, P), Phi.T) + Q

    def update(self, q, b, e, P, y, H, R):
        """Joseph-form update and multiplicative reset; returns (q, b, e, P, nis, z), z the
        whitened innovation L^-1 y (S = L L^T)."""
        HP = mm(H, P)
        S = mm(HP, H.T) + R
        S_inv = inverse_3x3(S)
        K = mm(S_inv, HP).T
        I_KH = jnp.eye(P.shape[0]) - mm(K, H)
        P_new = mm(mm(I_KH, P), I_KH.T) + mm(mm(K, R), K.T)
        dx = mv(K, y)
        nis = jnp.sum(y * mv(S_inv, y))
        z = jax.scipy.linalg.solve_triangular(jnp.linalg.cholesky(S), y, lower=True)
        return (normalize(quaternion_multiply(_small_rotation(dx[:3]), q)), b + dx[3:6],
                e + dx[6:], 0.5 * (P_new + P_new.T), nis, z)

    def star_tracker_residual(self, q, q_st):
        dq = quaternion_multiply(q_st, quaternion_conjugate(q))
        return 2.0 * dq[:3] * jnp.where(dq[3] < 0, -1.0, 1.0)

    def vector_observations(self, readings, refs, e=None):
        """{name: (measured unit vector, reference, valid, R (3, 3) [rad^2])} of the
        scenario's sensors: the magnetometer's sigma_B / |B| (with the field's error when it
        is white; its reading corrected by the bias and scale estimates of ``e`` where they
        have states, ``corrected_magnetometer``) and
        the horizon sensor's accuracy, each at least the floor, the sun
        assembly's own covariance (``sensors.sun_sensor``) with the floor's variance along
        the Sun line (the direction it has no error in, where S needs some)."""
        obs = {}
        floor2 = self.vector_sigma_floor_rad**2
        if "magnetometer" in self.measurements:
            b = readings["b_meas"] if e is None else self.corrected_magnetometer(
                readings["b_meas"], e)
            norm = jnp.linalg.norm(b)
            white = 0.0 if self.field_states else self.field_model_sigma_rad**2
            var = (self.magnetometer_sigma_t / jnp.where(norm > 0, norm, 1.0)) ** 2 + white
            # the norm above divides here too (a second norm of b would be fused otherwise
            # and round the observation differently)
            obs["magnetometer"] = (b / jnp.where(norm > 0, norm, 1.0), refs["b_eci"], norm > 0,
                                   jnp.maximum(var, floor2) * jnp.eye(3))
        if "sun" in self.measurements:
            s = readings["sun_meas"]
            along = jnp.where(readings["sun_valid"], jnp.outer(s, s), jnp.eye(3))
            obs["sun"] = (s, refs["sun_eci"], readings["sun_valid"],
                          readings["sun_cov"] + floor2 * along)
        if "horizon" in self.measurements:
            obs["horizon"] = (readings["nadir_meas"], -unit(refs["r_eci"]),
                              readings["nadir_valid"],
                              jnp.maximum(self.horizon_sigma_rad**2, floor2) * jnp.eye(3))
        return obs

    def vector_model(self, name, q, e, r_ref, b_meas):
        """(A r, H) of a unit-vector sensor's observation y = u - A r: H = [[(A r) x], 0, ...]
        and, for the magnetometer, the extra states' blocks: the field error's A, and of
        u = b_c / |b_c|, b_c = (b - m^) / (1 + s^) (``corrected_magnetometer``), the bias's
        (I - u u^T) diag(1 / (1 + s^)) / |b_c| and the scale's (I - u u^T) diag(u / (1 + s^)),
        u there the predicted direction A r / |A r| (the measured one would carry the noise
        into diag(u), correlated with the innovation's own: a bias of the scale's update)."""
        A = attitude_matrix(q)
        magnetometer = name == "magnetometer"
        field = self.field_states and magnetometer
        Ar = mv(A, r_ref + e[self._field]) if field else mv(A, r_ref)
        blocks = [cross_matrix(Ar), jnp.zeros((3, 3))]
        if self.field_states:
            blocks.append(A if field else jnp.zeros((3, 3)))
        extra = 3 * (self.magnetometer_bias_states + self.magnetometer_scale_states)
        if magnetometer and extra:
            u = unit(Ar)
            across = jnp.eye(3) - jnp.outer(u, u)
            per_axis = 1.0 / (1.0 + e[self._magnetometer_scale]) \
                if self.magnetometer_scale_states else 1.0
            if self.magnetometer_bias_states:
                norm = jnp.linalg.norm(self.corrected_magnetometer(b_meas, e))
                blocks.append(across * per_axis / jnp.where(norm > 0, norm, 1.0))
            if self.magnetometer_scale_states:
                blocks.append(across * (u * per_axis))
        elif extra:
            blocks.append(jnp.zeros((3, extra)))
        return Ar, jnp.concatenate(blocks, 1)

    def single_frame(self, readings, refs, st_fresh):
        """(q, P, ok): the star tracker's quaternion, or QUEST of the unit vectors; P is P0,
        or with ``one_frame_covariance`` P0 with the frame's own attitude covariance: the
        tracker's R, or the vectors' (sum_i sigma_i^-2 (I - b_i b_i^T))^-1 (Shuster 1981;
        sigma_i^2 half the trace of R_i across b_i, the on-board field's error added for the
        magnetometer; the field error's prior C_f the map cell's with
        ``field_cell_covariance``)."""
        obs = self.vector_observations(readings, refs)
        C_f = self.field_covariance(refs)
        P = self.initial_covariance(C_f)
        if len(obs) >= 2:
            names = list(obs)
            b, r, valid, R = (jnp.stack(x) for x in zip(*obs.values(), strict=True))
            # per axis across the vector: half the trace of (I - b b^T) R (I - b b^T)
            sigma2 = (jnp.trace(R, axis1=1, axis2=2) - jnp.einsum("ki,kij,kj->k", b, R, b)) / 2
            if self.field_states or self.magnetometer_bias_states or \
                    self.magnetometer_scale_states:
                # the extra states' prior across the field: half the trace of C_f across
                # the on-board field r, sigma_m^2 / |B|^2, and of the scale's
                # (I - u u^T) diag(u) sigma_s^2 diag(u) (I - u u^T): sigma_s^2 (1 - sum u^4) / 2
                norm = jnp.linalg.norm(readings["b_meas"])
                C, r_f = C_f, refs["b_eci"]
                across = (jnp.trace(C) - r_f @ C @ r_f) / 2 if self.field_states else 0.0
                if self.magnetometer_scale_states:
                    u = readings["b_meas"] / jnp.where(norm > 0, norm, 1.0)
                    across = across + self.magnetometer_scale_sigma**2 * (
                        1 - jnp.sum(u**4)) / 2
                sigma2 = sigma2.at[names.index("magnetometer")].add(
                    across + self.magnetometer_bias_states * (self.magnetometer_bias_sigma_t
                                                              / jnp.where(norm > 0, norm, 1.0))
                    ** 2)
            w = valid / sigma2
            q_v, ok_v = det.quest(b, r, w)
            info = jnp.einsum("k,kij->ij", w, jnp.eye(3) - b[:, :, None] * b[:, None, :])
            P_v = jnp.where(ok_v, P.at[:3, :3].set(jnp.linalg.inv(jnp.where(
                ok_v, info, jnp.eye(3)))), P) if self.one_frame_covariance else P
        else:
            q_v, ok_v, P_v = jnp.array([0.0, 0.0, 0.0, 1.0]), jnp.zeros((), bool), P
        if "star_tracker" in self.measurements:
            st_ok = st_fresh & readings["st_valid"]
            P_st = P.at[:3, :3].set(self.R_star_tracker) if self.one_frame_covariance else P
            return (jnp.where(st_ok, readings["st_q_meas"], q_v), jnp.where(st_ok, P_st, P_v),
                    st_ok | ok_v)
        return q_v, P_v, ok_v

    def step(self, s, readings, refs):
        ready = s["ready"]
        n = self.n_states
        x = self.propagate(s["q"], s["b"], s["e"], s["P"], readings["w_meas"],
                           self.field_covariance(refs))
        nis_max, ratio = jnp.zeros(()), s["nis_ratio"]
        updates = jnp.zeros((), jnp.int64)  # the updates applied in this step
        per_sensor = {}
        st_fresh = jnp.zeros((), bool)
        lam = 1.0 / self.consistency_window

        def apply(name, use, x, y, H, R):
            nonlocal nis_max, ratio, updates
            *updated, nis, z = self.update(*x, y, H, R)
            per_sensor[name] = {"nis": jnp.where(use, nis, 0.0), "used": use,
                                "z": jnp.where(use, z, 0.0)}
            nis_max = jnp.where(use, jnp.maximum(nis_max, nis), nis_max)
            ratio = jnp.where(use, (1 - lam) * ratio + lam * nis / NIS_DOF[name], ratio)
            if self.reports_innovations:
                updates = updates + use.astype(jnp.int64)
            return tuple(jnp.where(use, new, old) for new, old in zip(updated, x, strict=True))

        if "star_tracker" in self.measurements:
            st_fresh = readings["st_sample"] != s["st_last"]
            use = ready & st_fresh & readings["st_valid"]
            H = jnp.concatenate([jnp.eye(3), jnp.zeros((3, n - 3))], 1)
            y = self.star_tracker_residual(x[0], readings["st_q_meas"])
            x = apply("star_tracker", use, x, y, H, self.R_star_tracker)
        for name, (v_meas, r_ref, valid, R) in self.vector_observations(
                readings, refs, x[2]).items():
            Ar, H = self.vector_model(name, x[0], x[2], r_ref, readings["b_meas"])
            x = apply(name, ready & valid, x, v_meas - Ar, H, R)
        q, b, e, P = x
        high = jnp.where(nis_max > self.reset_nis, s["high_nis"] + 1, 0)
        finite = jnp.all(jnp.isfinite(q)) & jnp.all(jnp.isfinite(P)) & jnp.all(jnp.isfinite(b))
        diverged = ready & ((high >= self.reset_samples) | ~finite)
        q0, P_start, ok0 = self.single_frame(readings, refs, st_fresh)
        start = ~ready | diverged
        new = {
            "q": jnp.where(start, q0, q), "b": jnp.where(start, 0.0, b),
            "e": jnp.where(start, 0.0, e),
            "P": jnp.where(start, P_start, P),
            "ready": jnp.where(start, ok0, True), "w_gyro": readings["w_meas"],
            "st_last": readings["st_sample"] if "star_tracker" in self.measurements
            else s["st_last"],
            "high_nis": jnp.where(start, 0, high), "nis": nis_max,
            "nis_ratio": jnp.where(start, 2.0 * self.consistent_nis, ratio),
            "resets": s["resets"] + diverged.astype(jnp.int64), "sensors": per_sensor,
            **({"updates": updates} if self.reports_innovations else {})}
        return new, self.knowledge(new)

    def knowledge(self, s):
        """The estimate; ``consistent``: the moving mean of NIS / dof is below its chi-square
        bound (99.9 %) and not restarted since (it starts at twice the bound); with
        ``reports_innovations`` (a sequence tests divergence) also the step's largest NIS and
        its number of updates."""
        out = {"q_bn": s["q"], "w_bn_body": s["w_gyro"] - s["b"], "bias": s["b"],
               "P": s["P"][:6, :6], "valid": s["ready"],
               "consistent": s["nis_ratio"] < self.consistent_nis}
        if self.reports_innovations:
            out.update(nis=s["nis"], updates=s["updates"])
        return out

    def estimates(self, s):
        var = jnp.diagonal(s["P"])[:6]
        out = {"q_est": s["q"], "w_est": s["w_gyro"] - s["b"], "bias_est": s["b"],
               "sigma_att_deg": jnp.degrees(jnp.sqrt(var[:3])),
               "sigma_bias_est": jnp.sqrt(var[3:]), "P_est": s["P"][:6, :6],
               "est_valid": s["ready"], "est_nis": s["nis"], "est_nis_ratio": s["nis_ratio"],
               "est_consistent": s["nis_ratio"] < self.consistent_nis}
        for m, v in s["sensors"].items():
            out.update({f"est_nis_{m}": v["nis"], f"est_updated_{m}": v["used"],
                        f"est_innovation_{m}": v["z"]})
        if self.magnetometer_bias_states:
            k = self._magnetometer_bias
            out.update(magnetometer_bias_est=s["e"][k],
                       sigma_magnetometer_bias_est=jnp.sqrt(jnp.diagonal(s["P"])[6:][k]))
        if self.magnetometer_scale_states:
            k = self._magnetometer_scale
            out.update(magnetometer_scale_est=s["e"][k],
                       sigma_magnetometer_scale_est=jnp.sqrt(jnp.diagonal(s["P"])[6:][k]))
        return out


@pytree_dataclass
class Estimated:
    """An estimator in front of a controller (or of none): the controller sees the knowledge
    as ``readings["knowledge"]`` when ``feeds_controller``; both log their estimates (the
    estimator's win where the names meet)."""

    estimator: object
    controller: object = None
    feeds_controller: bool = static(True)

    @property
    def ephemeris_needs(self):
        inner = () if self.controller is None else tuple(getattr(
            self.controller, "ephemeris_needs", ()))
        return tuple(sorted(set(getattr(self.estimator, "ephemeris_needs", ())) | set(inner)))

    @property
    def signals(self):
        return tuple(getattr(self.controller, "signals", ())) + tuple(
            getattr(self.estimator, "signals", ()))

    def init(self):
        return {"estimator": self.estimator.init(),
                "controller": {} if self.controller is None else self.controller.init()}

    def step(self, s, readings, refs):
        est, knowledge = self.estimator.step(s["estimator"], readings, refs)
        if self.controller is None:
            return {"estimator": est, "controller": {}}, {}
        seen = {**readings, "knowledge": knowledge} if self.feeds_controller else readings
        ctrl, cmd = self.controller.step(s["controller"], seen, refs)
        return {"estimator": est, "controller": ctrl}, cmd

    def estimates(self, s):
        inner = {} if self.controller is None or not hasattr(self.controller, "estimates") \
            else self.controller.estimates(s["controller"])
        own = self.estimator.estimates(s["estimator"]) if hasattr(self.estimator, "estimates") \
            else {}
        return {**inner, **own}
