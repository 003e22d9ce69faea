"""``adcskit.design``: the function behind every ``adcskit design`` command, giving the
command's numbers."""

import json
import subprocess
import sys

import pytest

import adcskit
import adcskit.design as design
import adcskit.tuning
from adcskit.design_cli import design_app


def test_every_command_has_its_function_under_its_own_name():
    commands = {c.name for c in design_app.registered_commands}
    assert set(design.COMMANDS) == commands
    for function in design.COMMANDS.values():
        assert function.__name__ in design.__all__
        assert getattr(design, function.__name__) is function
    assert design.tune is adcskit.tune is adcskit.tuning.tune


def command_json(*args):
    proc = subprocess.run([sys.executable, "-m", "adcskit", "design", *args, "--json"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_the_functions_give_the_commands_numbers_for_compass1():
    """gg-stability and bdot-gain on Compass-1, from Python and from the command line; the
    gain bound is Gießelmann's eq. 7.3 value, 3409.4 A m^2 s/T."""
    case = design.design_case("compass1")
    gg = design.gg_stability(*case.orbit_inertia, case.mean_motion)
    printed = command_json("gg-stability", "--preset", "compass1")
    assert list(gg["sigma"]) == pytest.approx(printed["sigma"], rel=1e-15)
    assert gg["region"] == printed["region"] and gg["stable"] is printed["stable"]
    bound = design.bdot_bound(case.m_max_am2, case.w_max_rad_s, case.b_max_t)
    assert bound == pytest.approx(command_json("bdot-gain", "--preset", "compass1")["c_bound"],
                                  rel=1e-15)
    assert bound == pytest.approx(3409.4, abs=0.05)
