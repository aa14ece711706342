"""Dynamics along a path: coefficients, energy and sampled trajectories."""

from joulepath.dynamics.path_dynamics import PathDynamics

__all__ = ["PathDynamics"]
