# Pick and place: one MoveC-like arc from the pick point over the fence to the place
# point, 3-DOF position task, cycle time given by the cell (at most 2.5 s).
name: pick_place_arc
description: Pick-and-place arc, simplified 3-DOF IRB 1600, 4 kg part, T <= 2.5 s
robot:
  builtin: irb1600
  simplified: true
tool:
  payload_mass: 4 kg
path:
  segments:
    - arc:
        start: [0.70, -0.35, 0.20]
        via:   [0.75,  0.00, 0.55]
        end:   [0.70,  0.35, 0.20]
energy_model: absolute
cycle_time: {kind: max, value: 2.5 s}
industrial: {speed: null}              # the baseline picks the speed that meets T
boundary: rest
min_speed: 0.01 m/s
grid: 300
methods: [industrial, time_optimal, energy_optimal]
certificate: {n_s: 60, n_b: 120}
pareto: {points: 4, max_factor: 3.0}
