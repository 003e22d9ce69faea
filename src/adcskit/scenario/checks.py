"""The checks across a scenario's tables, one named check per concern.

Each takes a validated Scenario and raises ``ValueError`` with one line naming the field, the
value and what is expected. ``Scenario`` runs them in the order of ``CHECKS`` when it loads
and after every assignment; the flight-software laws add their own (``adcskit.scenario.laws``),
and the run budget comes last (``adcskit.scenario.budget``).
"""

from adcskit.scenario.budget import check_budget
from adcskit.scenario.common import is_multiple
from adcskit.scenario.dispersions import check_paths
from adcskit.scenario.laws import controller_rules, estimator_rules
from adcskit.scenario.required import missing_required


def required_values(sc) -> None:
    """Every value the scenario uses and must give (``adcskit.scenario.required``)."""
    missing = missing_required(sc)
    if missing:
        raise ValueError(missing)


def sample_periods(sc) -> None:
    """The flight software's period and the sensors' sample periods are whole steps."""
    step = sc.simulation.step_s
    periods = {} if sc.fsw.period_s is None else {"fsw.period_s": sc.fsw.period_s}
    for name in ("magnetometer", "sun", "horizon", "gyro", "star_tracker"):
        sensor = getattr(sc.sensors, name)
        if sensor is not None and sensor.rate_hz is not None:
            periods[f"sensors.{name}.rate_hz"] = 1.0 / sensor.rate_hz
    for key, period in periods.items():
        if not is_multiple(period, step):
            value = period if key == "fsw.period_s" else 1.0 / period
            raise ValueError(
                f"{key} = {value:.6g} gives a period of {period:.6g} s, not a multiple of "
                f"simulation.step_s = {step}; expected an integer number of steps")


def coil_measurement_window(sc) -> None:
    """The coils' multiplexing window is whole steps, shorter than the flight-software period."""
    step, window = sc.simulation.step_s, sc.actuators.magnetorquer.measurement_window_s
    if window > 0 and (not is_multiple(window, step) or window >= sc.fsw.period_s):
        raise ValueError(
            f"actuators.magnetorquer.measurement_window_s = {window}: expected a multiple of "
            f"simulation.step_s = {step} shorter than fsw.period_s = {sc.fsw.period_s}")


def field_model_epoch(sc) -> None:
    """IGRF-10 covers 2005.0-2010.0."""
    if sc.environment.igrf_model == "IGRF-10" and not "2005" <= sc.epoch_utc[:4] < "2010":
        raise ValueError(
            f"environment.igrf_model = \"IGRF-10\" covers 2005.0-2010.0, epoch_utc = "
            f"{sc.epoch_utc}; expected an epoch in 2005-2009 or igrf_model = \"IGRF-14\"")


def surfaces_for_surface_forces(sc) -> None:
    """Drag and solar pressure act on the spacecraft's surfaces: it needs some."""
    env = sc.environment
    if (env.drag or env.srp) and sc.spacecraft.geometry.preset == "none":
        raise ValueError(
            "environment.drag/srp need spacecraft.geometry.preset = cube, microsat or custom")


def deployment(sc) -> None:
    """A deployment time needs the deployed inertia."""
    if sc.spacecraft.deploy_time_s is not None and sc.spacecraft.inertia_deployed_kg_m2 is None:
        raise ValueError("spacecraft.deploy_time_s needs spacecraft.inertia_deployed_kg_m2")


def dispersion_paths(sc) -> None:
    """Every dispersed path names a number of the scenario (``check_paths``)."""
    if sc.dispersions:  # a drawn scenario has none: no dump of it to read
        check_paths(sc.dispersions, sc.model_dump(mode="json"))


def flight_software_laws(sc) -> None:
    """The checks of the controller and the estimator the scenario names."""
    controller_rules(sc).check(sc)
    estimator_rules(sc).check(sc)


def wheel_initial_speeds(sc) -> None:
    """One initial speed per wheel."""
    wheels = sc.actuators.wheels
    if wheels is not None and wheels.initial_speed_rpm is not None and \
            len(wheels.initial_speed_rpm) != len(wheels.axes):
        raise ValueError(
            f"actuators.wheels.initial_speed_rpm has {len(wheels.initial_speed_rpm)} values; "
            f"expected one per wheel ({len(wheels.axes)})")


CHECKS = (required_values, sample_periods, coil_measurement_window, field_model_epoch,
          surfaces_for_surface_forces, deployment, dispersion_paths, wheel_initial_speeds,
          flight_software_laws, check_budget)
