"""Design and analysis tools."""
