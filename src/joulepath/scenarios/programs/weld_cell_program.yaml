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
# Jerk: off (explicitly). With the IRB 1600's jerk estimates on (the default) the
# jerk-limited controller-like run takes 38.39 s of the 40 s takt and the plan saves
# 5.66 %, but planning takes minutes (docs/programs.md, "Jerk in programs"), so the
# example plans without jerk rows; the report and summary.json measure the cycle's
# sampled jerk against the robot's limits and say by how much it exceeds them.
limits: {jerk: off}
energy_model: electrical
cycle_time: {kind: industrial}
