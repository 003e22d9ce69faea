"""Environmental disturbance torques."""
