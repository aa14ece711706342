"""Friction identification: experiment design, logs, fits (thesis chapter 4).

The lab workflow of the thesis, as a library:

1. :func:`design_experiments` — the constant-velocity motion of eq. 4.1 for one joint
   at a time over a list of speeds (each run at ±speed), the other joints held in a
   pose, exported with :meth:`ExperimentPlan.write_csv` to run on a robot;
2. :func:`read_log_csv` — the logs (CSV ``t,q1..qn,[qd1..qdn,]tau1..taun[,experiment]``,
   SI units, arm side; see :mod:`joulepath.identification.log`);
3. :func:`identify_friction` — constant-velocity windows, averages, gravity removed by
   (τ₊ − τ₋)/2 (eq. 4.8) or by a model, fits of Coulomb + viscous, Stribeck and
   per-direction polynomials with residuals and standard errors;
   :meth:`FrictionIdentification.write_yaml` writes the friction file robots load;
4. :func:`joulepath.identification.plots.plot_friction_map` — the friction map with the
   measured points (thesis figures 4.2–4.4).

:func:`simulate_experiments` produces logs with the closed-loop simulator from a known
true friction, to validate the chain.
"""

from joulepath.identification.experiment import (
    Experiment,
    ExperimentPlan,
    constant_velocity_profile,
    design_experiments,
)
from joulepath.identification.identify import (
    FrictionIdentification,
    JointFriction,
    Window,
    WindowOptions,
    aligned_positions,
    find_windows,
    identify_friction,
)
from joulepath.identification.log import FrictionLog, read_log_csv, savgol_derivative
from joulepath.identification.simulated import simulate_experiments

__all__ = [
    "Experiment",
    "ExperimentPlan",
    "FrictionIdentification",
    "FrictionLog",
    "JointFriction",
    "Window",
    "WindowOptions",
    "aligned_positions",
    "constant_velocity_profile",
    "design_experiments",
    "find_windows",
    "identify_friction",
    "read_log_csv",
    "savgol_derivative",
    "simulate_experiments",
]
