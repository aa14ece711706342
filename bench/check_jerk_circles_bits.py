"""The thesis circles' jerk-limited T_min, bit for bit (issue 17/18, jstage).

IRB 1600 6-DOF circle of bench_topp3.py (N = 250, 1000) and the 3-DOF one (N = 60),
jerk on, free cycle time: ``time_optimal.solve`` and ``topp.solve``; prints T (repr and
hex), the jerk stage's iterations and a hash of the profile's b. Run it on this tree and
on an earlier one (``git archive <commit> src | tar -x -C /tmp/base``, then
``PYTHONPATH=/tmp/base/src``) and compare the lines.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/check_jerk_circles_bits.py
"""

from __future__ import annotations

import hashlib
import time

from bench_jerk import problem

from joulepath.timelaw import CycleTime
from joulepath.timelaw.methods import time_optimal, topp
from joulepath.timelaw.solvers import _time_ipm


def main() -> None:
    print("module", _time_ipm.__file__)
    for simplified, n in ((False, 250), (False, 1000), (True, 60)):
        base = problem(simplified, n)
        pr = base.with_(jerk_max=base.robot.limits.jerk, cycle_time=CycleTime.free())
        for name, method in (("time_optimal", time_optimal), ("topp", topp)):
            c0 = time.process_time()
            sol = method.solve(pr)
            cpu = time.process_time() - c0
            assert sol.profile is not None
            h = hashlib.sha1(sol.profile.b.tobytes()).hexdigest()[:12]
            print(f"{'3' if simplified else '6'}-DOF N={n} {name}: {sol.status.value} "
                  f"T {sol.cycle_time!r} {sol.cycle_time.hex()} it "
                  f"{sol.info.get('jerk_ipm_iterations')} "
                  f"{sol.info.get('jerk_round_iterations')} b-hash {h} CPU {cpu:.2f} "
                  f"{sol.info.get('jerk_fast_failed', '')}", flush=True)


if __name__ == "__main__":
    main()
