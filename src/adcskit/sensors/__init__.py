"""Sensor models: each sampled at its own rate and held between samples; noise from the run's
seed (a key derived from the seed, the sensor and the step, so a run is a pure function of its
seed)."""
