"""Gain synthesis: the default gains the build gives a spacecraft that names none (B-dot,
magnetic LQR, PD pointing), the LQR and pole-placement design math and Floquet multipliers.
Below the loop: ``adcskit.build`` imports it, it imports nothing that runs a simulation."""
