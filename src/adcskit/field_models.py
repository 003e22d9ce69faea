"""The magnetic field models adcskit ships and the years their coefficients cover, read in
one place for the scenario's date checks (``adcskit.scenario.checks``) and the IGRF evaluator
(``adcskit.ephemeris.igrf``) alike.

- IGRF-14: the official IAGA file ``ephemeris/data/IGRF14.shc`` (1900-2030, 5-year epochs);
- IGRF-10: Gießelmann (2006), Appendix D: the 2005.0 main field and its secular variation,
  valid to 2010.0 (eq. 3.12).
"""

import functools
from importlib import resources

IGRF10_YEARS = (2005.0, 2010.0)


@functools.cache
def igrf14_rows() -> tuple[tuple[str, ...], ...]:
    """The rows of ``IGRF14.shc`` without its comments, split into fields: a header, the
    epochs' years, then n, m and the coefficient at each epoch."""
    text = resources.files("adcskit.ephemeris").joinpath("data/IGRF14.shc").read_text()
    return tuple(tuple(ln.split()) for ln in text.splitlines()
                 if ln.strip() and not ln.startswith("#"))


def model_years(model: str) -> tuple[float, ...]:
    """The years of a field model's coefficient epochs, first to last."""
    if model == "IGRF-10":
        return IGRF10_YEARS
    return tuple(float(y) for y in igrf14_rows()[1])
