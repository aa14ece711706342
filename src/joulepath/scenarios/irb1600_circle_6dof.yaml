# The thesis circle with the full 6-DOF IRB 1600 holding a 100 mm tool pointing down.
# (With no tool the exactly vertical flange passes through the wrist singularity q5 = 0
# on this circle; joulepath refuses that path, see `joulepath check`.)
name: irb1600_circle_6dof
description: Thesis circle, 6-DOF IRB 1600, 100 mm tool pointing down
robot:
  builtin: irb1600
tool:
  offset: [0.0, 0.0, 100 mm]
path:
  segments:
    - circle:
        center: [0.60, 0.0, 0.13]
        radius: 150 mm
        start: [0.75, 0.0, 0.13]
energy_model: absolute
cycle_time: {kind: industrial}
industrial: {speed: 0.1 m/s}
boundary: cyclic
min_speed: 0.01 m/s
grid: 400
methods: [industrial, time_optimal, fourier, energy_optimal]
certificate: {n_s: 60, n_b: 120}
pareto: {points: 4, max_factor: 4.0}
simulation: {enabled: true, mass_scale: 1.1, friction_scale: 1.2, friction_feedforward: model}  # true robot: +10 % mass, +20 % friction
