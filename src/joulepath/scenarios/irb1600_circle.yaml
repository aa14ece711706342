# The thesis scenario (NTNU thesis, ch. 5–7): the simplified 3-DOF ABB IRB 1600
# (joints 4–6 locked at 0) draws a horizontal circle, and every method is compared at
# the cycle time of a RAPID-like MoveC at v100. Numbers are SI; strings may carry units.
name: irb1600_circle
description: Thesis circle, simplified 3-DOF IRB 1600, RAPID-like baseline at v100
robot:
  builtin: irb1600
  simplified: true
path:
  segments:
    - circle:
        center: [0.60, 0.0, 0.13]      # m
        radius: 150 mm
        start: [0.75, 0.0, 0.13]       # the stretched-out point, thesis §7
energy_model: absolute                 # thesis eq. 6.8-6.9
cycle_time: {kind: industrial}         # compare at the baseline's cycle time
industrial: {speed: 0.1 m/s}           # RAPID speeddata v100
boundary: cyclic                       # the robot circles: thesis's periodic h(θ)
min_speed: 0.01 m/s                    # δ, thesis §6.1
grid: 500
methods: [industrial, time_optimal, fourier, energy_optimal]
fourier: {order: 7}
certificate: {n_s: 80, n_b: 160}
pareto: {points: 5, max_factor: 4.0}
simulation: {enabled: true, mass_scale: 1.1, friction_scale: 1.2, friction_feedforward: model}  # true robot: +10 % mass, +20 % friction
