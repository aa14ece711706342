"""Write friction_log.csv: the thesis's constant-velocity experiments, simulated.

The 3-DOF IRB 1600 runs the eq. 4.1 experiments (joints 1-3, 0.15/0.3/0.5/0.8 rad/s)
closed loop on a "true" robot whose friction is 1.3x the built-in estimate (so
joint_1 fc = 31.2 N·m, fv = 15.47 N·m·s/rad; joint_2 40.3, 10.79; joint_3 22.1, 12.22),
with encoder noise 20 µrad and torque noise 1 N·m; the log holds t, q, tau (no qd) and
the experiment label. Try it:

    joulepath identify-friction examples/friction_log/friction_log.csv \\
        --out friction.yaml --torque-timing hold --plot friction.png

(--torque-timing hold: joulepath's simulator logs the torque held over the next period.)
"""

from pathlib import Path

import numpy as np

from joulepath.identification import design_experiments, simulate_experiments
from joulepath.identification.simulated import SensorNoise
from joulepath.robots import irb1600
from joulepath.simulation import perturbed_robot

if __name__ == "__main__":
    robot = irb1600(simplified=True)
    true = perturbed_robot(robot, friction_scale=1.3)
    plan = design_experiments(robot, [0, 1, 2], [0.15, 0.3, 0.5, 0.8],
                              pose=np.array([0.0, 0.3, 0.2]), travel=0.8)
    log = simulate_experiments(plan, robot, plant=true, include_qd=False,
                               noise=SensorNoise(encoder=2e-5, torque=1.0, seed=7))
    out = Path(__file__).with_name("friction_log.csv")
    log.write_csv(out)
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
