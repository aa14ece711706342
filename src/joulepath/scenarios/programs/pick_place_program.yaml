# Pick and place written as program steps: from home, down to the part, grip, lift, an
# air move over to the place station, set it down, release, back home, and wait for the
# next part; the cell's takt is 7 s. Process moves use the path segment schema of
# `path:`; air moves give only their ends (the joint path between is free).
name: pick_place_program
description: Pick-and-place cycle as steps, 6-DOF IRB 1600, 2 kg part, takt 7 s
robot:
  builtin: irb1600
tool:
  offset: [0.0, 0.0, 120 mm]
  payload_mass: 1.5 kg                 # the gripper
  payload_com: [0.0, 0.0, 50 mm]
# Jerk: off (explicitly). With the IRB 1600's jerk estimates on (the default) this
# program does not fit its takt: the jerk-limited controller-like run takes 11.55 s against
# the 7 s takt, and the three moves' jerk-limited minimum times plus the waits alone
# are 7.57 s
# (docs/programs.md, "Jerk in programs"), so the example keeps the takt of the cell and
# plans without jerk rows; the report and summary.json measure the cycle's sampled jerk
# against the robot's limits and say by how much it exceeds them.
limits: {jerk: off}
program:
  takt: 7 s
  start: [0 deg, 0 deg, 0 deg, 0 deg, 30 deg, 0 deg]
  steps:
    - air:
        from: {joints: [0 deg, 0 deg, 0 deg, 0 deg, 30 deg, 0 deg]}
        to: [0.70, -0.30, 0.40]
        speed: 1.5 m/s
        zone: 20 mm
    - move:                            # down to the part
        segments: [{line: {start: [0.70, -0.30, 0.40], end: [0.70, -0.30, 0.25]}}]
        speed: 0.2 m/s
    - event: {name: gripper_close}
    - wait: {duration: 0.3 s}
    - load: {mass: 2 kg, com: [0.0, 0.0, 160 mm]}
    - move:                            # lift it
        segments: [{line: {start: [0.70, -0.30, 0.25], end: [0.70, -0.30, 0.40]}}]
        speed: 0.3 m/s
        process_speed: {min: 0.05 m/s, max: 0.5 m/s}
        zone: 10 mm
    - air:                             # over to the place station
        to: {position: [0.70, 0.30, 0.40], config: [0, 0, 0, 0]}
        speed: 1.5 m/s
        zone: 10 mm
    - move:                            # set it down
        segments: [{line: {start: [0.70, 0.30, 0.40], end: [0.70, 0.30, 0.25]}}]
        speed: 0.2 m/s
        process_speed: {min: 0.05 m/s, max: 0.3 m/s}
    - event: {name: gripper_open}
    - wait: {duration: 0.2 s}
    - load: {mass: 0 kg}
    - move:
        segments: [{line: {start: [0.70, 0.30, 0.25], end: [0.70, 0.30, 0.40]}}]
        speed: 0.3 m/s
        zone: 10 mm
    - air:
        to: {joints: [0 deg, 0 deg, 0 deg, 0 deg, 30 deg, 0 deg]}
        speed: 1.5 m/s
    - wait: {duration: 1.0 s}          # the next part arrives
energy_model: electrical
cycle_time: {kind: industrial}
