# A whole weld-cell cycle read from a RAPID module: home, approach, a seam of two lines
# and a half circle at 12 mm/s, retract, unload the bracket with the gripper, home, and a
# wait for the next part. The tool (torch and gripper), the work object and the payload
# come from the module's tooldata, wobjdata and GripLoad; the cell's takt is 40 s.
name: weld_cell_program
description: RAPID weld cell (weld_cell.mod), 6-DOF IRB 1600, takt 40 s
robot:
  builtin: irb1600
program:
  rapid: weld_cell.mod                 # also at examples/programs/weld_cell.mod
  routine: main
  takt: 40 s
# Jerk: on (the default): every move is planned with the IRB 1600's jerk estimates, and
# the jerk-limited controller-like run takes 38.39 s of the 40 s takt. `limits: {jerk:
# off}` plans without jerk rows (a larger saving the controller could not run as
# planned: docs/programs.md, "Jerk in programs").
energy_model: electrical
cycle_time: {kind: industrial}
