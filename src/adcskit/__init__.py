"""adcskit: simulation and design toolkit for small-satellite ADCS.

JAX runs in float64 throughout: ``jax_enable_x64`` is set on import. The top-level names are
imported lazily so that ``adcskit --help`` stays fast.
"""

import jax

jax.config.update("jax_enable_x64", True)

__version__ = "0.1.0"
__all__ = ["Scenario", "ScenarioError", "load_scenario", "run", "run_batch"]


def __getattr__(name):
    if name in ("Scenario", "ScenarioError", "load_scenario"):
        from adcskit import scenario

        return getattr(scenario, name)
    if name in ("run", "run_batch"):
        from adcskit import sim

        return getattr(sim, name)
    raise AttributeError(f"module 'adcskit' has no attribute {name!r}")
