"""Ephemeris stage: everything that depends only on position and time, computed once before
the attitude loop by vectorised numpy (orbit, time scales, Earth rotation, Sun, shadow,
geomagnetic field, atmosphere). ``adcskit.ephemeris.table.build_ephemeris`` assembles them."""
