"""``adcskit design`` from Python: the function behind each of its commands, under one name.

The command line adds the option checks, tables and JSON; these are the computations themselves
(numbers or a scenario in, a dict or arrays out), for notebooks and scripts::

    import adcskit.design as design

    case = design.design_case("compass1")       # the numbers the tools take from a scenario
    design.gg_stability(*case.orbit_inertia, case.mean_motion)
    result = design.tune("examples/tuning/slew-3u.toml",
                         ["fsw.pointing.natural_frequency_rad_s"], "settling-time",
                         ["peak-wheel-speed <= 350"], runs=4)
    result.scenario                             # the tuned Scenario, result.history its steps

``COMMANDS`` maps each command to its function (``floquet-sweep`` calls ``compass1_lqr`` per
q). The functions live where their layer puts them (tests/test_imports.py): the offline
calculators in ``adcskit.calculators``, gain synthesis in ``adcskit.synthesis``, the
linear-covariance budget in ``adcskit.analysis``, the tuner, which runs the loop, in
``adcskit.tuning``. This module sits above them all, beside the CLI, so importing it loads the
loop's runner (about 2 s); a script that needs one calculator can import its module instead.
"""

from adcskit.analysis.knowledge import knowledge_budget
from adcskit.calculators.coil_driver import driver_comparison
from adcskit.calculators.field_maps import field_maps
from adcskit.calculators.magnetometer import magnetometer_performance
from adcskit.calculators.magnetorquer import coil_design, magnetorquer_table
from adcskit.calculators.presets import design_case
from adcskit.calculators.sensor_accuracy import sensor_accuracy
from adcskit.calculators.sizing import dipole_field, disturbance_budget, sun_coverage
from adcskit.calculators.stability import gg_stability
from adcskit.calculators.torsion_pendulum import accuracy_budget
from adcskit.synthesis.default_gains import bdot_bound, normalised_bdot_gain
from adcskit.synthesis.linear import pole_placement, small_angle_model
from adcskit.synthesis.lqr import compass1_lqr
from adcskit.synthesis.pointing_gains import pd_gains
from adcskit.tuning import TuneResult, tune, write_outputs

COMMANDS = {
    "gg-stability": gg_stability,
    "linear-model": small_angle_model,
    "pole-placement": pole_placement,
    "lqr": compass1_lqr,
    "floquet-sweep": compass1_lqr,
    "bdot-gain": bdot_bound,
    "pd-gains": pd_gains,
    "magnetorquer": magnetorquer_table,
    "disturbance-budget": disturbance_budget,
    "sun-coverage": sun_coverage,
    "dipole-field": dipole_field,
    "sensor-accuracy": sensor_accuracy,
    "field-maps": field_maps,
    "torsion-pendulum": accuracy_budget,
    "coil-driver": driver_comparison,
    "magnetometer": magnetometer_performance,
    "knowledge": knowledge_budget,
    "tune": tune,
}

__all__ = ["COMMANDS", "TuneResult", "accuracy_budget", "bdot_bound", "coil_design",
           "compass1_lqr", "design_case", "dipole_field", "disturbance_budget",
           "driver_comparison", "field_maps", "gg_stability", "knowledge_budget",
           "magnetometer_performance", "magnetorquer_table", "normalised_bdot_gain", "pd_gains",
           "pole_placement", "sensor_accuracy", "small_angle_model", "sun_coverage", "tune",
           "write_outputs"]
