import warnings

import adcskit  # noqa: F401  (enables float64 in JAX)

warnings.filterwarnings("ignore", message=".*dubious year.*")
