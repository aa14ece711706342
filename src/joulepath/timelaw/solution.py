"""The result every time-law method returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import TypedDict, Unpack

import numpy as np

from joulepath.energy import (
    EnergyModel,
    EnergyResult,
    profile_energy,
)
from joulepath.energy.registry import reported_energy_models
from joulepath.profile import Profile
from joulepath.timelaw.problem import Problem
from joulepath.timelaw.verify import Verification, verify


class Status(StrEnum):
    """How a method ended."""

    OPTIMAL = "optimal"  # a (local) optimum of the method's problem, verified
    FEASIBLE = "feasible"  # a profile that meets every limit, not proven optimal
    INFEASIBLE = "infeasible"  # no profile meets the requirements; see the reason
    FAILED = "failed"  # the method could not produce an answer; see the reason


class SolutionInfo(TypedDict, total=False):
    """The diagnostics a method leaves in :attr:`Solution.info` (every key is optional).

    One key per concept, SI units (``_s`` for seconds where the name does not say it is
    a time); a method documents which keys it writes. Still a ``dict`` at run time, so
    ``info["key"]`` and ``info.get("key")`` work as before.
    """

    # every NLP/IPOPT method
    ipopt_status: str  # IPOPT's return status
    build_time_s: float  # building the CasADi NLP [s]
    ipopt_time_s: float  # inside IPOPT [s]
    # energy_optimal
    backend: str  # "fast" or "ipopt": which back end produced the solution
    fallback_reason: str  # why the fast back end handed over to IPOPT
    ipm_time_s: float  # inside the banded interior point [s]
    ipm_state: dict[str, np.ndarray]  # its final iterate, to warm-start a neighbour
    cycle_time_senses: int  # 2 when the fixed T bound from below (second solve)
    nlp_rounds: int  # NLP solves with added limit/jerk rows
    limit_rows: list[str]  # "kind:joint" rows kept by the screening
    fast_stage: str  # how the fast back end got there (retries, second start, floor)
    fast_start: str  # its start: "guess" (scaled constant speed), "time_optimal" or
    # "jerk_time_optimal" (the jerk-limited T_min law slowed smoothly, jerk rows only) or
    # "neighbour" (a solved neighbour's law slowed so, Reuse.neighbour_start)
    fast_mu_min: float  # the barrier level its answer ended at (default 1e-11)
    jerk_rows: list[str]  # joints with jerk rows
    resolved_from_dp: bool  # re-solved from the certificate's DP profile
    # the time-optimal methods (time_optimal, topp_own) and T_min
    t_min_s: float | None  # T_min [s] (energy_optimal: the second-order one, None if free)
    slowed_from: float  # the time-optimal T [s] a fixed-T law was slowed from
    active: list[tuple[float, float, str, str]]  # (s0, s1, joint, kind) on a limit
    friction: str  # how the method treats friction
    seam: str  # how a cyclic law's ends are joined
    passes: int  # time-optimal methods: friction linearisation passes
    scheme: str  # time_optimal: toppra's discretisation
    rounds: int  # time_optimal: interior-row and acceleration-margin rounds
    cyclic_backoff: float  # time_optimal: relative back-off of the cyclic end speed
    jerk: str  # what the jerk post-pass did
    t_min_no_jerk_s: float  # T_min without the jerk limits [s]
    t_jerk_slowed: float  # T after the uniform slow-down to the jerk rows [s]
    jerk_ipopt_status: str
    jerk_ipopt_time_s: float
    jerk_build_time_s: float
    jerk_rounds: int
    jerk_ipm_iterations: int  # the banded jerk-limited minimum time (timelaw/solvers/_time_ipm.py)
    jerk_ipm_time_s: float
    jerk_fast_failed: str  # why that one handed over to the IPOPT post-pass
    # fourier
    order: int
    coefficients: list[float]
    low_speed_penalty: bool
    # industrial
    speed: float  # programmed path speed [m/s]
    speed_requested: float | None  # as given (None: chosen to meet T) [m/s]
    peak_speed: float  # [m/s]
    ramp: str
    ramp_acceleration: float | None  # [m/s²]
    ramp_jerk: float | None  # [m/s³]
    ramp_time: float  # [s]
    ramp_distance: float  # [m]
    slowdowns: list[tuple[float, float]]  # (s_start, s_end) [m]
    slowdown_causes: list[str]
    acceleration_limited: list[tuple[float, float]]  # (s_start, s_end) [m]
    fastest_cycle_time: float  # infeasible T: the fastest the planner reaches [s]
    slowest_cycle_time: float  # infeasible T: the slowest it reaches [s]
    # dp (the certificate's dynamic programme)
    lam: float  # Lagrange multiplier of the cycle-time rule [J/s]
    dual_bound: float  # [J]
    n_b: int  # speed levels
    sweeps: int
    dp_energy: float  # [J]
    dp_grid_cycle_time: float  # [s]


@dataclass(frozen=True, eq=False)
class Solution:
    """A time law and what it costs.

    Attributes:
        method: the method's name.
        status: see :class:`Status`.
        reason: why the status is what it is (always set unless optimal/feasible).
        profile: the time law, or ``None`` when infeasible/failed.
        cycle_time: T [s] (NaN without a profile).
        energy: energy under the problem's model [J] (NaN without a profile).
        energies: energy under every model the robot supports, by model name.
        peak_power: largest total positive mechanical power along the path [W].
        verification: the independent limit check.
        solve_time: wall-clock time of the method [s].
        iterations: solver iterations (0 for closed-form methods).
        info: method-specific diagnostics (:class:`SolutionInfo`).
    """

    method: str
    status: Status
    reason: str = ""
    profile: Profile | None = None
    cycle_time: float = float("nan")
    energy: float = float("nan")
    energies: dict[str, EnergyResult] = field(default_factory=dict)
    peak_power: float = float("nan")
    verification: Verification | None = None
    solve_time: float = 0.0
    iterations: int = 0
    info: SolutionInfo = field(default_factory=lambda: SolutionInfo())

    @property
    def ok(self) -> bool:
        """A verified profile exists (status optimal or feasible)."""
        return self.status in (Status.OPTIMAL, Status.FEASIBLE)

    @property
    def utilisation(self) -> dict[str, np.ndarray]:
        """Peak limit utilisation per kind and joint (from the verification)."""
        return {} if self.verification is None else self.verification.utilisation


def all_models(problem: Problem) -> list[EnergyModel]:
    """The problem's model plus the registered ones the robot supports."""
    models = reported_energy_models(problem.robot)
    names = {m.name for m in models}
    if problem.energy_model.name not in names:
        models.append(problem.energy_model)
    else:
        models = [problem.energy_model if m.name == problem.energy_model.name else m
                  for m in models]
    return models


def failed(method: str, status: Status, reason: str, solve_time: float = 0.0,
           iterations: int = 0, **info: Unpack[SolutionInfo]) -> Solution:
    """A solution without a profile."""
    return Solution(method, status, reason, solve_time=solve_time, iterations=iterations,
                    info=info)


def evaluate(
    problem: Problem,
    profile: Profile,
    method: str,
    status: Status = Status.FEASIBLE,
    *,
    solve_time: float = 0.0,
    iterations: int = 0,
    reason: str = "",
    **info: Unpack[SolutionInfo],
) -> Solution:
    """Price a profile under every energy model and verify it independently.

    A profile that fails verification is returned with status ``failed`` and the
    violations as the reason: joulepath never hands out a profile that breaks a limit
    as feasible.
    """
    dyn = problem.dynamics
    energies = {m.name: profile_energy(dyn, profile, m) for m in all_models(problem)}
    power = dyn.torque(profile.a_nodes("right"), profile.b) * dyn.joint_velocity(profile.b)
    check = verify(problem, profile)
    if not check.passed:
        status = Status.FAILED
        reason = "independent check failed: " + "; ".join(check.violations)
    return Solution(
        method=method,
        status=status,
        reason=reason,
        profile=profile,
        cycle_time=profile.cycle_time,
        energy=energies[problem.energy_model.name].total,
        energies=energies,
        peak_power=float(np.max(np.sum(np.maximum(power, 0.0), axis=1))),
        verification=check,
        solve_time=solve_time,
        iterations=iterations,
        info=info,
    )
