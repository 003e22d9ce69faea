"""Flight software: the algorithms that run on the satellite's computer."""
