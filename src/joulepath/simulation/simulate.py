"""The closed loop: PD+ path-progress controller on a simulated true robot (design §5).

Timing model: the controller runs at the planning robot's sample time Ts. At sample k
(time t_k = k Ts) it measures the plant state, computes a torque, and that torque is
applied ``delay`` samples later, held constant over one period (zero-order hold): the
whole measurement-to-actuation delay is put on the actuation side. Compensation predicts
the state and the path coordinate ``delay + ½`` samples ahead (thesis §6.4.3, plus half a
sample for the hold).

Phases: a ramp (time-indexed quintic from the initial state to the reference's start
state, thesis §6.4.4; skipped if the robot starts there), then tracking (path
references: indexed by the path coordinate measured from the TCP, except the first and
last ``end_time`` of a rest-to-rest law, where ṡ → 0 and path progress would stall;
time references: by time since the ramp), then, for rest-to-rest paths and time
references, ``settle_time`` of holding the end point.

Path progress and friction: the controller forgives the robot any lag *along* the path
(the reference moves with the measured TCP), so friction that is not fed forward slows
the robot down instead of building up an along-path error; with stiction and no
feed-forward it can stall (thesis §6.1–6.2). Such a run ends at ``max_time`` with
``completed = False``. ``ControllerConfig(indexing="time")`` tracks the same law in time.

Energy: the torque is constant over each period, so the measured power is integrated
over the plant's sub-step velocities (trapezoid rule) for every energy model.

This module is the control loop; what a run returns is in
:mod:`~joulepath.simulation.result`, the evaluation after the loop (errors, cycle times,
energies) in :mod:`~joulepath.simulation.outcome`. ``SimulationResult``, ``Saturation``
and ``default_energy_models`` stay importable from here.
"""


from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from joulepath._validation import check_array
from joulepath.energy import EnergyModel
from joulepath.errors import InvalidInput
from joulepath.robot.robot import Robot
from joulepath.simulation._tables import Quintic
from joulepath.simulation.controller import ControllerConfig, SensorNoise
from joulepath.simulation.drive import TorqueLag
from joulepath.simulation.elastic import Elasticity, ElasticPlant
from joulepath.simulation.outcome import default_energy_models, finish
from joulepath.simulation.plant import FrictionEval, Plant
from joulepath.simulation.reference import PathReference, Reference, TimeReference
from joulepath.simulation.result import Saturation, SimulationResult

__all__ = ["Saturation", "SimulationResult", "default_energy_models", "simulate"]


def simulate(
    reference: Reference,
    robot: Robot,
    *,
    plant: Robot | None = None,
    controller: ControllerConfig | None = None,
    noise: SensorNoise | None = None,
    q0: Any = None,
    qd0: Any = None,
    substeps: int = 2,
    cycles: int = 1,
    settle_time: float = 0.25,
    max_time: float | None = None,
    energy_models: Sequence[EnergyModel] | None = None,
    elasticity: Elasticity | None = None,
    max_path_error: float = 0.05,
    drive_bandwidth: float | None = None,
) -> SimulationResult:
    """Simulate the PD+ controller of the planning robot on a (possibly different) plant.

    Args:
        reference: a :class:`PathReference` (path-progress control) or a
            :class:`TimeReference`.
        robot: the planning robot: the controller's model (M, C, g, friction
            feed-forward, forward kinematics) and its sample time.
        plant: the true robot that is simulated (see
            :func:`joulepath.simulation.perturbed_robot`); default ``robot``.
        controller: gains, delay, prediction, friction feed-forward, ramp.
        noise: measurement noise; default none.
        q0: initial joint angles (dof,) [rad]; default the reference's start.
        qd0: initial joint velocities (dof,) [rad/s]; default zero.
        substeps: RK4 sub-steps of the plant per controller period.
        cycles: passes of a cyclic path reference (the energy of each is reported).
        settle_time: time simulated after a rest-to-rest path or a time reference ends [s].
        max_time: stop after this simulated time [s] (the result is then marked not
            completed); default ramp + 3 × planned time × cycles + settle + 2 s.
        energy_models: models the measured energy is evaluated under; default
            :func:`default_energy_models` of the plant.
        elasticity: gearbox stiffness, damping and backlash of the plant
            (:class:`~joulepath.simulation.ElasticPlant`: the controller then reads
            motor-side encoders, the TCP and path errors are link-side, the energy is
            τ θ̇ at the motors); default (or infinite stiffness) the rigid plant, with
            the elasticity's axis servo if it has one (the K → ∞ limit).
        max_path_error: a run whose TCP leaves the path by more than this during tracking
            is ``failed`` (an unstable loop, a robot that lost the path) [m].
        drive_bandwidth: bandwidth of the drives' torque loops [Hz]
            (:class:`~joulepath.simulation.TorqueLag`: the plant receives the lagged torque,
            ``tau`` records it); default ``None``: the torque is the command.

    Returns:
        The result (time series, errors, energies, cycle time, saturation).

    Raises:
        InvalidInput: mismatched joint counts, bad options.
    """
    wall0 = time.perf_counter()
    ctrl = ControllerConfig() if controller is None else controller
    true = robot if plant is None else plant
    dof = robot.dof
    if true.dof != dof:
        raise InvalidInput("plant", f"a robot with {dof} joints like the model", f"{true.dof}")
    if not isinstance(reference, (PathReference, TimeReference)):
        raise InvalidInput("reference", "a PathReference or TimeReference",
                           type(reference).__name__)
    ref_dof = reference.path.dof if isinstance(reference, PathReference) else reference.q.shape[1]
    if ref_dof != dof:
        raise InvalidInput("reference", f"a reference for {dof} joints", f"{ref_dof}")
    if isinstance(cycles, bool) or not isinstance(cycles, (int, np.integer)) or cycles < 1:
        raise InvalidInput("cycles", "an integer ≥ 1", repr(cycles))
    if cycles > 1 and not reference.cyclic:
        raise InvalidInput("cycles", "1 for a reference that is not cyclic", repr(cycles))
    if not (np.isfinite(settle_time) and settle_time >= 0):
        raise InvalidInput("settle_time", "a non-negative number of seconds", repr(settle_time))
    ts = robot.sample_time
    kp, kd, ki = ctrl.pid_gains(dof)
    ff_models = ctrl.feedforward_models(robot)
    ff = FrictionEval(ff_models) if ff_models is not None else None
    if ff is not None and not ff.any:
        ff = None
    elastic = elasticity is not None and not elasticity.is_rigid(dof)
    if elasticity is not None:
        elastic = _resolvable(elasticity, true, ts / substeps, substeps) and elastic
    rigid_servo = elasticity.servo_gains(dof) if elasticity is not None else None
    sim: Plant | ElasticPlant = ElasticPlant(true, ts, substeps, elasticity) \
        if elastic and elasticity is not None else Plant(true, ts, substeps, rigid_servo)
    delay = int(ctrl.delay)
    predictor = Plant(robot, ts, 1) if ctrl.prediction == "model" else None
    tau_max = np.asarray(true.limits.tau_max, dtype=float)
    is_path = isinstance(reference, PathReference)

    start = reference.state(reference.s0) if isinstance(reference, PathReference) \
        else reference.state(0.0)
    q = start[0].copy() if q0 is None else check_array(q0, "q0", (dof,))
    v = np.zeros(dof) if qd0 is None else check_array(qd0, "qd0", (dof,))
    needs_ramp = ctrl.ramp_time > 0 and (np.max(np.abs(q - start[0])) > 1e-9 or
                                          np.max(np.abs(v - start[1])) > 1e-9)
    n_ramp = math.ceil(ctrl.ramp_time / ts - 1e-9) if needs_ramp else 0
    t_ramp = n_ramp * ts
    ramp = Quintic(np.stack([q, v, np.zeros(dof)]), start, t_ramp) if n_ramp else None
    planned = reference.duration
    if max_time is None:
        max_time = t_ramp + 3.0 * planned * cycles + settle_time + 2.0
    n_max = int(math.ceil(max_time / ts)) + 1

    # Buffers.
    rows = {name: np.full((n_max, dof), np.nan) for name in
            ("q", "qd", "qm", "vm", "tau", "tau_cmd", *(("th", "thd") if elastic else ()))}
    tcp = np.full((n_max, 3), np.nan)
    s_true = np.full(n_max, np.nan)
    s_ctrl = np.full(n_max, np.nan)
    nodes = np.zeros((n_max, substeps + 1, dof))
    servo = sim.servo
    tnodes = np.zeros((n_max, substeps + 1, dof)) if servo else None

    model_c, data_c = robot.model, robot.model.createData()
    fid_c = robot.tcp_frame_id
    model_p, data_p = true.model, true.model.createData()
    fid_p = true.tcp_frame_id
    same_kin = plant is None and not elastic
    sim.reset(q, v)
    rng = np.random.default_rng(noise.seed) if noise is not None else None
    hold = np.clip(pin.rnea(model_c, data_c, q, v, np.zeros(dof)), -tau_max, tau_max)
    queue: deque[np.ndarray] = deque(hold.copy() for _ in range(delay))
    drive = TorqueLag(drive_bandwidth, ts, hold) if drive_bandwidth is not None else None
    # Axis-servo references travel with the torque (same channel, same delay).
    rqueue: deque[tuple[np.ndarray, np.ndarray]] = deque(
        (q.copy(), np.zeros(dof)) for _ in range(delay))
    pred_mode = ctrl.prediction
    # The torque acts over [t + delay·Ts, t + (delay + 1)·Ts): aim at the middle of it.
    horizon = (delay + 0.5) * ts if pred_mode != "none" else 0.0
    lead = horizon
    blend2 = 2.0 * ctrl.blend**2
    s0 = reference.s0 if isinstance(reference, PathReference) else 0.0
    length = reference.length if isinstance(reference, PathReference) else 0.0
    s_finish = (s0 + cycles * length) if reference.cyclic else (s0 + length - ctrl.end_tolerance)
    # Rest-to-rest paths: the first and last ``end_time`` of the time law are indexed by
    # time (ṡ → 0 there, where path progress alone would stall, thesis §6.1).
    end_time = min(ctrl.end_time, 0.5 * planned) if is_path and not reference.cyclic else 0.0
    s_switch = s_finish
    if isinstance(reference, PathReference) and end_time > 0:
        s_switch = min(reference.advance(s0, planned - end_time), s_finish)
    t_switch = math.nan
    s_sw = math.nan
    t_done = math.nan
    by_time = ctrl.indexing == "time"
    if by_time and is_path and not reference.cyclic:
        t_done = t_ramp + planned
    s_prev = s0
    s_true_prev = s0
    extra = 0.0
    # Schedule hold (path progress tracks the planned ṡ(s), not a drifting one).
    sched_gain = float(ctrl.schedule_gain) if is_path and not by_time else 0.0
    sched_lim = float(ctrl.schedule_limit)
    # Integral action with anti-windup in torque units (M_jj at the start pose).
    use_int = bool(np.any(ki > 0))
    integ = np.zeros(dof)
    if use_int:
        m_diag = np.diag(pin.crba(model_c, data_c, q)).copy()
        with np.errstate(divide="ignore", invalid="ignore"):
            int_lim = np.where(ki > 0, ctrl.integral_limit * tau_max / (m_diag * ki), 0.0)
    qm_prev = q.copy()
    stop_at = math.inf
    finished = False
    diverged = math.nan  # the time the plant's state left finite values, if it did
    k = 0
    loop0 = time.perf_counter()
    while k < n_max:
        t = k * ts
        # ---- measure (motor-side encoders on the elastic plant)
        qe, ve = sim.measured(q, v)
        if rng is not None and noise is not None:
            qm = qe + rng.normal(0.0, noise.encoder, dof) if noise.encoder > 0 else qe.copy()
            if noise.velocity_source == "difference":
                vm = (qm - qm_prev) / ts if k > 0 else ve.copy()
            else:
                vm = ve + rng.normal(0.0, noise.velocity, dof) if noise.velocity > 0 \
                    else ve.copy()
            qm_prev = qm
        else:
            qm, vm = qe, ve
        pin.framesForwardKinematics(model_c, data_c, qm)
        p_meas = data_c.oMf[fid_c].translation.copy()
        if rng is None and same_kin:
            p_true = p_meas
        else:
            pin.framesForwardKinematics(model_p, data_p, q)
            p_true = data_p.oMf[fid_p].translation.copy()
        tcp[k] = p_true
        if isinstance(reference, PathReference):
            s_meas = reference.project(p_meas, s_prev)
            s_prev = s_meas
            s_true_prev = s_meas if (rng is None and same_kin) else \
                reference.project(p_true, s_true_prev)
            s_true[k] = s_true_prev
        else:
            s_meas = t - t_ramp
            s_true[k] = s_meas
        # ---- predict over the delay
        if predictor is not None:
            qh, vh = qm, vm
            for u in queue:
                qh, vh, _ = predictor.advance(qh, vh, u)
            qm_p, vm_p = qh, vh
        # ---- reference
        if t < t_ramp - 1e-12:
            ta = t + lead
            if ramp is not None and ta <= t_ramp:
                ref = ramp.eval(ta)
            elif isinstance(reference, PathReference):
                ref = reference.state(reference.advance(s0, ta - t_ramp))
            else:
                ref = reference.state(ta - t_ramp)
        elif isinstance(reference, PathReference):
            t_rel = t - t_ramp
            if by_time or (end_time > 0 and t_rel + lead < end_time):
                sh = reference.advance(s0, t_rel + lead)
            elif not math.isnan(t_switch):
                sh = reference.advance(s_sw, t - t_switch + lead)
            else:
                extra = 0.0  # schedule lead along the path [path units]
                if sched_gain > 0.0:
                    # Lag behind the plan's clock, x = s_plan(t) − s (> 0: late).
                    lag = reference.advance(s0, t_rel) - s_meas
                    cap = sched_lim * max(reference.law.speed(reference.wrap(s_meas))[0],
                                          1e-3 * reference.length / planned)
                    extra = min(max(sched_gain * lag, -cap), cap)
                if pred_mode == "kinematic":
                    sh = reference.advance(s_meas + extra, horizon)
                elif pred_mode == "model":
                    pin.framesForwardKinematics(model_c, data_c, qh)
                    sh = reference.advance(
                        reference.project(data_c.oMf[fid_c].translation, s_meas) + extra,
                        0.5 * ts)
                else:
                    sh = s_meas + extra
            s_ctrl[k] = sh
            ref = reference.state(sh)
        else:
            sh = s_meas + lead
            s_ctrl[k] = sh
            ref = reference.state(sh)
        if pred_mode == "kinematic":
            qh = qm + horizon * vm + (0.5 * horizon * horizon) * ref[2]
            vh = vm + horizon * ref[2]
        elif pred_mode == "model":
            half = 0.5 * ts
            qh = qm_p + half * vm_p + (0.5 * half * half) * ref[2]
            vh = vm_p + half * ref[2]
        elif pred_mode == "none":
            qh, vh = qm, vm
        # ---- control law
        err = ref[0] - qh
        acc = ref[2] + kp * err + kd * (ref[1] - vh)
        if use_int:
            integ = np.minimum(np.maximum(integ + ts * err, -int_lim), int_lim)
            acc = acc + ki * integ
        tau_c = pin.rnea(model_c, data_c, qh, vh, acc).copy()
        if ff is not None:
            if blend2 > 0.0:
                alpha = np.exp(-(ref[1] * ref[1]) / blend2)
                vf = alpha * ref[1] + (1.0 - alpha) * vh
            else:
                vf = vh
            tau_c += ff.torque(vf)
        tau_s = np.minimum(np.maximum(tau_c, -tau_max), tau_max)
        if delay:
            queue.append(tau_s)
            tau_apply = queue.popleft()
        else:
            tau_apply = tau_s
        if drive is not None:
            tau_apply = drive.step(tau_apply)
        servo_ref = None
        if servo:
            servo_ref = (ref[0] - (0.5 * ts) * ref[1], ref[1].copy())
            if delay:
                rqueue.append(servo_ref)
                servo_ref = rqueue.popleft()
        r = rows
        r["q"][k] = q
        r["qd"][k] = v
        r["qm"][k] = qm
        r["vm"][k] = vm
        r["tau"][k] = tau_apply
        r["tau_cmd"][k] = tau_c
        if elastic:
            r["th"][k] = qe
            r["thd"][k] = ve
        # ---- end of the motion
        if not finished and t >= t_ramp - 1e-12:
            if by_time and is_path and reference.cyclic:
                if t - t_ramp >= cycles * planned - 1e-12:
                    finished = True
                    stop_at = t
            elif isinstance(reference, PathReference) and not reference.cyclic:
                if not by_time and math.isnan(t_switch) and t - t_ramp + lead >= end_time and \
                        s_meas >= s_switch:
                    # Continue by time from where the schedule hold indexed the law.
                    t_switch, s_sw = t, s_meas + extra
                    t_done = t + planned - reference.law.time_at(min(s_sw, s0 + length) - s0)
                if t >= t_done - 1e-12:
                    finished = True
                    stop_at = t_done + settle_time
            elif is_path and s_meas >= s_finish:
                finished = True
                stop_at = t
            elif not is_path and s_meas >= reference.duration:
                finished = True
                stop_at = t + settle_time
        if finished and t >= stop_at - 1e-12:
            nodes[k] = ve
            if tnodes is not None:
                tnodes[k] = tau_apply
            k += 1
            break
        # ---- plant
        if servo and tnodes is not None:
            q, v, nd = sim.advance(q, v, tau_apply, servo_ref)
            tnodes[k] = sim.node_torque
        else:
            q, v, nd = sim.advance(q, v, tau_apply)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            # The plant diverged (a gearbox far too soft to hold the arm, a servo the step
            # does not resolve): stop with the last finite state, and say so.
            diverged = t
            k += 1
            break
        nodes[k] = nd
        k += 1
    loop_time = time.perf_counter() - loop0
    m = k if math.isnan(diverged) else k - 1
    completed = finished and math.isnan(diverged)
    reason = "" if completed else (
        f"the plant's state left finite values at t = {diverged:.4g} s (the joints could "
        "not be held: check the gear stiffness and the gains)" if not math.isnan(diverged)
        else f"stalled: not finished after {max_time:.3g} s, the path coordinate stopped at "
        f"s = {s_true[m - 1]:.4g} m of {s_finish:.4g} m" if is_path else
        f"not finished after {max_time:.3g} s")
    return finish(reference, robot, true, noise, rng, m, ts, t_ramp, t_done, by_time, ramp,
                  s0, length, cycles, rows, tcp, s_true, s_ctrl, nodes, sim, tau_max,
                  energy_models, completed, reason, wall0, loop_time, max_path_error,
                  tnodes)


#: Largest θ²h²K/B (gear stiffness over rotor inertia, per sub-step) the elastic plant's
#: implicit step resolves: beyond it the spring term swamps the inertia in the step's
#: linear system by more than 1e8 (K = 1e20 N·m/rad on the IRB 1600 gave closed-loop
#: energies 1.1 % below the rigid plant's and flipped the ranking; 1e9 and 1e14 matched
#: the rigid plant). Such a gearbox deflects less than the model resolves: the joint is
#: rigid.
STIFF_RATIO = 1e8
#: Largest ω h of the axis servo on the motor side (ω = √(K_s / B), K_s its position
#: gain, B the rotor inertia; h the plant's sub-step) the simulation resolves: a 1e4 Hz
#: servo loop on 2 ms sub-steps reported a "completed" closed loop drawing 1e5 J on a
#: plan of 89 J. The default 10 Hz gives ω h ≈ 0.1-0.5 on the IRB 1600.
SERVO_OMEGA_H = 2.0


def _resolvable(elasticity: Elasticity, true: Robot, h: float, substeps: int) -> bool:
    """Whether the elastic plant's stiffness needs the elastic step (else: rigid).

    Raises:
        InvalidInput: some joints stiffer than the step resolves and others not (name the
            largest stiffness it resolves), or an axis servo faster than the sub-step.
    """
    dof = true.dof
    k = elasticity.arrays(dof)[0]
    arm = np.asarray(true.model.armature, dtype=float)
    ks = elasticity.servo_gains(dof)[0]
    if np.any(ks > 0) and np.all(arm > 0):
        omega = np.sqrt(ks / arm)  # ≥ the servo's own ω: K_s = J ω², J ≥ B
        worst = int(np.argmax(omega))
        if omega[worst] * h > SERVO_OMEGA_H:
            factor = omega[worst] * h / SERVO_OMEGA_H
            raise InvalidInput("simulation.servo_bandwidth", f"an axis loop the "
                               f"{h * 1e3:.3g} ms sub-steps resolve (motor-side ω h at most "
                               f"{SERVO_OMEGA_H:g}): about {factor:.3g}x slower",
                               f"ω h = {omega[worst] * h:.3g} on joint "
                               f"'{true.joint_names[worst]}'")
    if np.all(np.isinf(k)) or not np.all(arm > 0):
        return True  # the rigid plant, or ElasticPlant says what is missing
    theta = float(elasticity.implicitness)
    ratio = (theta * h) ** 2 * k / arm
    stiff = ratio > STIFF_RATIO
    if np.all(stiff):
        return False  # every gearbox stiffer than resolvable: the rigid limit
    if np.any(stiff):
        j = int(np.argmax(ratio))
        top = STIFF_RATIO * arm[j] / (theta * h) ** 2
        raise InvalidInput("simulation.stiffness", f"at most {top:.3g} N·m/rad on joint "
                           f"'{true.joint_names[j]}' (the elastic step resolves no stiffer "
                           "gearbox), or every joint that stiff (the rigid plant)",
                           f"{k[j]:.3g} N·m/rad")
    return True
