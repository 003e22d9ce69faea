"""Values a scenario must give where it uses them: no mission's value is a default.

Each is a ``Required`` (its path and what is expected) with the reason that makes it needed in
this scenario. The values of the spacecraft and its environment are listed here; those of a
flight-software law come with its rules (``adcskit.scenario.laws``), and count only where the
scenario's own ``[fsw]`` runs (a user's controller replaces it).
"""

from collections.abc import Iterator

from adcskit.scenario.laws import LAWS, Required, controller_rules, estimator_rules

FSW_PERIOD = Required("fsw.period_s",
                      "the flight-software period [s], a multiple of simulation.step_s")
MAX_DIPOLE = Required("actuators.magnetorquer.max_dipole_am2",
                      "the saturation dipole of each coil [A m^2], one value or three (x, y, z)")
RHO0 = Required("environment.exponential_rho0_kg_m3",
                "the layer's density [kg/m^3] (Vallado 2013, Table 8-4) or atmosphere = "
                "\"exponential-table\"")
H0 = Required("environment.exponential_h0_km", "the layer's base altitude [km]")
SCALE_HEIGHT = Required("environment.exponential_scale_height_km", "the layer's scale height [km]")
REFLECTANCE = Required("environment.reflectance",
                       "the surface's reflectivity r, 0..1 (Gießelmann Table 7.3: 0.6)")
MAP_STEP = Required("fsw.onboard.map_step_deg",
                    "the map's grid step in latitude and longitude [deg] (Compass-1: 0.5, "
                    "Gießelmann §6.3)")


def flight_software_reason(sc, user_controller: bool = False) -> str | None:
    """What makes the scenario run flight software (None: nothing does)."""
    if user_controller:
        return "a user's controller runs every fsw.period_s"
    if controller_rules(sc).runs:
        return f"fsw.controller = \"{sc.fsw.controller}\" runs every fsw.period_s"
    if estimator_rules(sc).runs:
        return f"fsw.estimator = \"{sc.fsw.estimator}\" runs every fsw.period_s"
    if sc.actuators.magnetorquer.measurement_window_s > 0:
        return "actuators.magnetorquer.measurement_window_s divides the flight-software period"
    return None


def coil_command_reason(sc, user_controller: bool = False) -> str | None:
    """What in the scenario's flight software commands the coils (None: nothing does). A
    user's controller is checked when its command reaches the coils
    (``adcskit.actuators.magnetorquer``)."""
    return None if user_controller else controller_rules(sc).coils(sc)


def _one_layer_atmosphere(sc) -> str | None:
    if sc.environment.atmosphere == "exponential":
        return "environment.atmosphere = \"exponential\" is one layer rho0 exp(-(h - h0) / H)"
    return None


def _reflectance_srp(sc) -> str | None:
    if sc.environment.srp and sc.environment.srp_model == "reflectance":
        return "environment.srp_model = \"reflectance\" scales the pressure by (1 + r)"
    return None


def _field_map(sc) -> str | None:
    if sc.fsw.onboard.field == "map":
        return "fsw.onboard.field = \"map\" stores the field on a latitude-longitude grid"
    return None


def needed(sc, user_controller: bool = False) -> Iterator[tuple[Required, str]]:
    """The (Required, reason) pairs of ``sc``: the spacecraft's and environment's, then its
    flight-software laws' (unless a user's controller replaces them)."""
    yield from ((r, why) for r, why in (
        (FSW_PERIOD, flight_software_reason(sc, user_controller)),
        (MAX_DIPOLE, coil_command_reason(sc, user_controller)),
        *((r, _one_layer_atmosphere(sc)) for r in (RHO0, H0, SCALE_HEIGHT)),
        (REFLECTANCE, _reflectance_srp(sc)), (MAP_STEP, _field_map(sc))) if why)
    if not user_controller:
        yield from controller_rules(sc).needed(sc)
        yield from estimator_rules(sc).needed(sc)


def missing_required(sc, user_controller: bool = False) -> str | None:
    """The one-line error for the first value ``sc`` needs and lacks (with
    ``user_controller``: for a run whose controller replaces ``[fsw]``); None if complete."""
    for required, reason in needed(sc, user_controller):
        value = sc
        for key in required.path.split("."):  # a value in an absent table is missing too
            value = None if value is None else getattr(value, key)
        if value is None:
            return required.message(reason)
    return None


def required_paths() -> set[str]:
    """Every path some scenario may be required to give (the reference's "required where
    used"): the ones above and those of every registered law."""
    paths = {r.path for r in (FSW_PERIOD, MAX_DIPOLE, RHO0, H0, SCALE_HEIGHT, REFLECTANCE,
                              MAP_STEP)}
    return paths | {required.path for kind in LAWS.values() for rules in kind.values()
                    for required, _ in rules.requires}
