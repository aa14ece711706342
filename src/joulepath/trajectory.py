"""Turn a time law along a joint path into a time-sampled trajectory."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from joulepath._validation import check_positive
from joulepath.dynamics.path_dynamics import PathDynamics
from joulepath.dynamics.rnea_batch import rnea_batch
from joulepath.errors import ResourceLimit
from joulepath.friction.at_rest import path_friction
from joulepath.profile import Profile

#: A remainder of the cycle time below this fraction of the sample time is merged into
#: the last sample (within the 1e-6 dt tolerance of the export's uniform-rate check).
MERGE_FRACTION = 1e-7

#: Most samples one trajectory may have: 2e6 samples of a 6-axis arm take ~1 GB over
#: the arrays of :class:`Trajectory` (8 h of motion at a 4 ms controller sample time
#: need 7.2e6). A time law slower than that is not a cycle a cell runs; it is what a
#: solver creeping towards standing still (a free cycle time with min_speed 0) leaves,
#: and sampling it would exhaust the memory (one such profile asked for 757 GiB).
MAX_SAMPLES = 2_000_000


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A trajectory sampled in time.

    Attributes:
        t: sample times, (M,) [s]: 0, dt, 2 dt, … and the cycle time as the last sample.
        s: path coordinate, (M,) [m].
        sd: path speed ṡ, (M,) [m/s].
        sdd: path acceleration s̈, (M,) [m/s²].
        q: joint angles, (M, dof) [rad].
        qd: joint velocities, (M, dof) [rad/s].
        qdd: joint accelerations, (M, dof) [rad/s²].
        tau: joint torques including friction, (M, dof) [N·m].
        power: mechanical joint power τ q̇, (M, dof) [W].
    """

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    power: np.ndarray

    @property
    def duration(self) -> float:
        """Cycle time [s]."""
        return float(self.t[-1])


def sample_trajectory(dyn: PathDynamics, profile: Profile, dt: float | None = None) -> Trajectory:
    """Sample a time law at a fixed rate.

    s(t) is exact under the profile's constant acceleration per interval (so b = 0 at
    rest-to-rest ends needs no special care); q, q', q'' between grid points come from
    the C² quintic Hermite interpolant through the exact grid values, q̇ = q' ṡ,
    q̈ = q' s̈ + q'' ṡ²; torques come from Pinocchio's RNEA at each sample plus
    friction, independently of the path coefficients m, c, g.

    Args:
        dyn: path dynamics (robot and joint path).
        profile: the time law on the path's grid.
        dt: sample time [s]; default the robot's controller sample time.

    Returns:
        The trajectory, with uniform samples and the exact end time as the last sample
        (strictly after the one before it: a remainder below :data:`MERGE_FRACTION` of
        a step is merged into the last regular sample).
    """
    robot = dyn.robot
    step = robot.sample_time if dt is None else check_positive(dt, "dt")
    dyn._same_grid(profile)
    total = profile.cycle_time
    count = total / step
    if not np.isfinite(count) or count > MAX_SAMPLES:
        raise ResourceLimit("trajectory samples (cycle time / sample time)", float(count),
                            MAX_SAMPLES, f"a cycle time of {total:.6g} s sampled every "
                            f"{step * 1e3:g} ms")
    t = np.arange(0.0, total, step)
    # The exact end time is the last sample; a remainder below MERGE_FRACTION of a step
    # moves the last regular sample onto it instead of adding a second sample a hair
    # later (which a CSV with 12 digits would print as the same timestamp twice).
    if total - t[-1] > MERGE_FRACTION * step:
        t = np.append(t, total)
    else:
        t[-1] = total
    s, sd, sdd = profile.state_at(t)
    q, dq, ddq = dyn.path.interpolate(s)
    qd = dq * sd[:, None]
    qdd = dq * sdd[:, None] + ddq * (sd**2)[:, None]
    tau = rnea_batch(robot.model, q, qd, qdd)
    # None for joints at rest along the path; at an instant with ṡ = 0, that of q̇ = 0.
    tau += path_friction(robot, dq, ddq, sd, one_sided=False)
    return Trajectory(t, s, sd, sdd, q, qd, qdd, tau, tau * qd)
