"""Rigid-body dynamics and attitude kinematics."""
