import adcskit  # noqa: F401  (enables float64 in JAX)
