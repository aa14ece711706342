"""Time laws along a fixed path: baselines, the thesis method, the energy optimum.

Every method is a module with one entry point ``solve(problem, **options) -> Solution``.
"""

from joulepath.timelaw.problem import Boundary, CycleTime, Problem
from joulepath.timelaw.solution import Solution, Status, evaluate
from joulepath.timelaw.verify import Verification, verify

__all__ = [
    "Boundary",
    "CycleTime",
    "Problem",
    "Solution",
    "Status",
    "Verification",
    "evaluate",
    "verify",
]
