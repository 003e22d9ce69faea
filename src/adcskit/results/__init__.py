"""Results: the Dataset schema, metrics and NetCDF output."""
