import numpy as np

from joulepath import JointPath, PathDynamics, Profile, sample_trajectory
from joulepath.energy import Absolute, profile_energy
from joulepath.path import Circle
from joulepath.robots import irb1600

robot = irb1600(simplified=True)  # the thesis's 3-DOF model (joints 4-6 locked at 0)
circle = Circle(center=(0.60, 0, 0.13), radius=0.15, start=(0.75, 0, 0.13))
path = JointPath.from_cartesian(robot, circle, n=1000)  # IK + exact q'(s), q''(s)
dyn = PathDynamics.from_joint_path(robot, path)  # m(s), c(s), g(s) from RNEA
profile = Profile(path.s, 0.2**2 * np.sin(np.pi * path.s / path.length))  # rest to rest
print(profile.cycle_time, profile_energy(dyn, profile, Absolute()).total)
traj = sample_trajectory(dyn, profile)  # t, q, qd, qdd, tau, power at 4.032 ms
