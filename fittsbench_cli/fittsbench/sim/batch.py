"""The trial loop: a queue of trials run in lock step, one control step for all of them at a time.

A :class:`BatchRunner` holds ``n_slots`` trials of one scenario; a trial alone
(:func:`fittsbench.sim.trial.run_trial`) is a runner of one slot, so the step is written once,
here, in the order :mod:`fittsbench.sim.step` states. Every lock step it runs, for each slot,
the trial's operator through its batched form (:mod:`fittsbench.plugin.batch`: one call for all
the slots; an operator with only the per-trial form, or one a trial brings of its own, is
called slot by slot), then for the whole batch: the device, the robot's reference and the
scenario's conditions (:mod:`fittsbench.sim.conditions`, in their batched forms); the arbiters
through their batched forms (one call per arbiter for all the slots holding its trials; an
arbiter with only the per-trial form is called slot by slot); the IK
(:class:`fittsbench.sim.ik_batch.BatchIK`, one compiled update for all slots), the IK's checks,
the servo feed-forward and the contact guards' bounds (one compiled call), the physics (one
:class:`mujoco.batch.Batch` step of every slot's simulation), and the view, the effort measures
and the reach rule (one compiled call). A trial that ends (all targets reached, a fault, the
time-out) leaves its slot to the next trial of the queue. A scenario's condition plug-ins
(``conditions:``, :mod:`fittsbench.sim.conditions.plugged`) are called for the batch too: what
the operators are shown, before they act, and their commands, after the device.

Every trial keeps its own random generator (made by the caller, keyed per trial as the runner
does), its own operator, arbiter, kinematics and MuJoCo state, so the batch changes nothing a
trial computes: its reaches, trajectory, status and reason are bit for bit the same at any
batch size (``tests/sim/test_batch.py``, against each trial alone through its plug-ins'
per-trial forms). What differs is ``wall_s``: a trial's share of the batch's time (each lock
step's time divided among the slots it advanced), so that the trials' wall times still add up
to the batch's.

A trial's set-up (operator, reference, limits, arbiter context, log) is
:class:`fittsbench.sim.trial_setup.TrialSetup`'s, on the slot's rows.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import mujoco
import mujoco.batch
import numpy as np
from numba import njit

from fittsbench.core import interrupt
from fittsbench.core.errors import TrialFault
from fittsbench.core.schema import TrialResult, TrialSpec, TrialStatus
from fittsbench.plugin import (
    Arbiter,
    AutonomousReference,
    BatchArbiter,
    BatchHumanModel,
    BatchObservation,
    BatchStepState,
    ConditionState,
    HumanContext,
    HumanModel,
    Observation,
    PerTrialArbiters,
    batch_form,
    human_batch_form,
)
from fittsbench.sim.conditions import (
    BatchReferences,
    ConditionedReference,
    JointLimiter,
    delay_rows,
    limit_slot,
)
from fittsbench.sim.ik import Kinematics
from fittsbench.sim.ik_batch import BatchIK
from fittsbench.sim.kernels import accumulate_effort, contact_clear, feedforward
from fittsbench.sim.step import TrialStep
from fittsbench.sim.trial_setup import (
    TRAJECTORY_COLUMNS,
    WARNINGS_CHECKED,
    TrajectoryLog,
    TrialEnvironment,
    TrialSetup,
    make_arbiter,
    make_human,
    reach_record,
    servo_time_constants,
)

if TYPE_CHECKING:
    from fittsbench.sim.conditions.plugged import PluggedConditions
    from fittsbench.sim.robot import ContactGuard

__all__ = ["BatchRunner", "TrialPlugins", "run_batched"]

#: A callable making a failed result for a trial whose plug-in raised (the runner's own).
ErrorResult = Callable[[TrialSpec, Exception], TrialResult]
#: A step of the view or the command for some slots (a list and an array): the slots going on.
ViewStep = Callable[[list[int], np.ndarray], tuple[list[int], np.ndarray]]


@dataclass(frozen=True)
class TrialPlugins:
    """What a trial of the queue brings instead of the scenario's own (all optional).

    Attributes:
        human: the operator instance (reset for the trial), called per trial; unless it is
            ``replayable``, with contacts on (a person, in a live session, cannot be simulated
            again when the contact guard fires).
        arbiter: the arbiter instance (reset for the trial), called per trial.
        on_step: called after each control step's physics with the slot's simulation time
            [s] and its joint positions (a view), and once at the start posture.
        replayable: ``human`` gives the same commands when the trial is simulated again from
            its start with its generator restored (a model, not a person).
    """

    human: HumanModel | None = None
    arbiter: Arbiter | None = None
    on_step: Callable[[float, np.ndarray], None] | None = None
    replayable: bool = False


#: A trial of the queue: its spec and generator, and what it brings of its own.
QueuedTrial = (
    tuple[TrialSpec, np.random.Generator] | tuple[TrialSpec, np.random.Generator, TrialPlugins]
)
_NONE = TrialPlugins()

_CONTACT_OFF = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
_STAGE_NONE = int(mujoco.mjtStage.mjSTAGE_NONE)


# The lock step's per-slot arrays, grouped by shape so that a compiled call takes a few of them
# (a call's cost grows with its arguments): rows of the ring-plane (7, B, 2) array ...
_UH, _UR, _U2, _TCP2, _SEEN2, _UH_PREV, _GOAL = range(7)
# ... of the base-frame (3, B, 3) array ...
_U_H, _U_R, _U_WORLD = range(3)
# ... of the (3, B) floats, the (2, B) integers and the (5, B) int8 flags ...
_HALF_W2, _MAX_IK_ERROR, _NEXT_LOG = range(3)
_STEPS, _LOG_N = range(2)
_EVENTS, _IK_FLAG, _NEAR, _IK, _GUARDED = range(5)
# ... and the scenario's constants, floats and integers.
_OH, _OV, _INV_DT, _FAIL_ERR, _DT, _LOG_EVERY = range(6)
_H, _V, _LOG_MAX, _NEED_TCP2, _OBSERVE_COMMAND, _REACH_ON_COMMAND = range(6)
# Columns of the slots' reference state (an AutonomousReference's, copied at each activation).
_R_T0, _R_DURATION, _R_COSINE, _R_SX, _R_SY, _R_DX, _R_DY = range(7)
# A slot's reference: the plain one (_drive), the scenario's conditioned one
# (conditions.BatchReferences), or another, called per slot.
_PLAIN, _CONDITIONED, _PER_SLOT = range(3)


@njit(cache=True, fastmath=False)
def _commands(
    slots: np.ndarray,
    p2: np.ndarray,
    p3: np.ndarray,
    t_s: np.ndarray,
    i1: np.ndarray,
    par: np.ndarray,
    ipar: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """The human's and the robot's commands in the base frame (``StepState.u_h``, ``u_r``)
    and the trial time (``StepState.t_s``: steps * dt)."""
    h, v, oh, ov, dt = ipar[_H], ipar[_V], par[_OH], par[_OV], par[_DT]
    for k in range(slots.shape[0]):
        s = slots[k]
        p3[_U_H, s, h] = oh + p2[_UH, s, 0]
        p3[_U_H, s, v] = ov + p2[_UH, s, 1]
        p3[_U_R, s, h] = oh + p2[_UR, s, 0]
        p3[_U_R, s, v] = ov + p2[_UR, s, 1]
        t_s[s] = i1[_STEPS, s] * dt


@njit(cache=True, fastmath=False)
def _near(
    flags: np.ndarray,
    s: int,
    qpos: np.ndarray,
    g_qc: np.ndarray,
    g_w: np.ndarray,
    g_slack: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """Slot ``s``'s contact-guard test (:func:`fittsbench.sim.kernels.contact_clear`, the
    trial's guard): sets its ``_NEAR`` flag, and returns it, where a guarded slot's bound cannot
    prove a clearance at its posture."""
    near = bool(flags[_GUARDED, s]) and not contact_clear(qpos[s], g_qc[s], g_w, g_slack[s])
    flags[_NEAR, s] = 1 if near else 0
    return near


@njit(cache=True, fastmath=False)
def _to_servo(
    slots: np.ndarray,
    mode: int,
    p2: np.ndarray,
    p3: np.ndarray,
    residual: np.ndarray,
    ik_q: np.ndarray,
    q_ref: np.ndarray,
    q_prev: np.ndarray,
    tau: np.ndarray,
    ctrl: np.ndarray,
    f1: np.ndarray,
    flags: np.ndarray,
    par: np.ndarray,
    ipar: np.ndarray,
    qpos: np.ndarray,
    g_qc: np.ndarray,
    g_w: np.ndarray,
    g_slack: np.ndarray,
    lim: np.ndarray,
    clipped_steps: np.ndarray,
    clipped: np.ndarray,
    i1: np.ndarray,
) -> tuple[int, int, int]:  # pragma: no cover - compiled
    """From the IK's solutions to the servo commands.

    ``mode & 1``, for the slots that went through the IK: the checks of its residual (the
    ``_IK_FLAG`` flag: 1 above the scenario's ``fail_error_m``, 2 nan, a fault after the first
    step, where the slot's step ends here), the largest residual so far, and the joint targets from the IK. ``mode & 4``: the
    joint limits (``lim``: the speed limit's step, the lower and the upper bound, rows of a
    (3, nq) array; :func:`~fittsbench.sim.conditions.limit_slot`), ``clipped[s]`` 1 where
    they clipped a target (and its ``clipped_steps`` counted: the caller then sets the slot's
    TCP command, and its blended command, to the clipped targets'), 0 elsewhere. ``mode & 2``:
    the blended command in the ring plane, the servo command (:func:`feedforward`), ``q_prev``
    then taking ``q_ref``, and for a slot under a contact guard, the guard's bound at the
    posture the step starts from (:func:`_near`). Returns how many slots have an IK flag, how
    many a ``_NEAR`` flag, and how many were clipped."""
    h, v, oh, ov, fail_err = ipar[_H], ipar[_V], par[_OH], par[_OV], par[_FAIL_ERR]
    nq = q_ref.shape[1]
    n_ik = 0
    n_near = 0
    n_clipped = 0
    for k in range(slots.shape[0]):
        s = slots[k]
        if mode & 4:
            clipped[s] = 0
        if mode & 1:
            flags[_IK_FLAG, s] = 0
            if flags[_IK, s]:
                r = residual[s]
                if r > f1[_MAX_IK_ERROR, s]:
                    f1[_MAX_IK_ERROR, s] = r
                    if r > fail_err:
                        flags[_IK_FLAG, s] = 1
                        n_ik += 1
                        continue
                elif r != r:
                    flags[_IK_FLAG, s] = 2
                    if i1[_STEPS, s] > 0:
                        n_ik += 1
                        continue
                for c in range(nq):
                    q_ref[s, c] = ik_q[s, c]
        if mode & 4:
            if limit_slot(s, q_ref, q_prev, lim[0], lim[1], lim[2]):
                clipped_steps[s] += 1
                clipped[s] = 1
                n_clipped += 1
        if mode & 2:
            p2[_U2, s, 0] = p3[_U_WORLD, s, h] - oh
            p2[_U2, s, 1] = p3[_U_WORLD, s, v] - ov
            feedforward(q_ref[s], q_prev[s], tau, ctrl[s])
            for c in range(nq):
                q_prev[s, c] = q_ref[s, c]
            if _near(flags, s, qpos, g_qc, g_w, g_slack):
                n_near += 1
    return n_ik, n_near, n_clipped


@njit(cache=True, fastmath=False)
def _guards_clear(
    slots: np.ndarray,
    flags: np.ndarray,
    qpos: np.ndarray,
    g_qc: np.ndarray,
    g_w: np.ndarray,
    g_slack: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """The contact guards' bound (:func:`_near`) for the guarded slots among ``slots``
    at their posture (the ``_NEAR`` flag where it cannot prove a clearance); how many have it."""
    count = 0
    for k in range(slots.shape[0]):
        s = slots[k]
        if _near(flags, s, qpos, g_qc, g_w, g_slack):
            count += 1
    return count


@njit(cache=True, fastmath=False)
def _after_physics(
    slots: np.ndarray,
    tcp: np.ndarray,
    p2: np.ndarray,
    effort: np.ndarray,
    f1: np.ndarray,
    i1: np.ndarray,
    flags: np.ndarray,
    par: np.ndarray,
    ipar: np.ndarray,
    due: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """Each slot's TCP in the ring plane, the operator's view, the effort accumulators and the
    reach rule, after the physics; then its step count. Flags in
    ``_EVENTS`` what needs the slot's trial (1: the stability check, 2: a log row, 4: the
    active target reached); the slots with one go to ``due`` (in the order of ``slots``), and
    how many they are is returned."""
    h, v, oh, ov, inv_dt = ipar[_H], ipar[_V], par[_OH], par[_OV], par[_INV_DT]
    need_tcp2 = ipar[_NEED_TCP2] != 0
    observe_command = ipar[_OBSERVE_COMMAND] != 0
    reach_on_command = ipar[_REACH_ON_COMMAND] != 0
    log_max = ipar[_LOG_MAX]
    u2, tcp2, seen2, goal = p2[_U2], p2[_TCP2], p2[_SEEN2], p2[_GOAL]
    count = 0
    for k in range(slots.shape[0]):
        s = slots[k]
        if need_tcp2:
            tcp2[s, 0] = tcp[s, h] - oh
            tcp2[s, 1] = tcp[s, v] - ov
        if observe_command:
            seen2[s, 0], seen2[s, 1] = u2[s, 0], u2[s, 1]
        else:
            seen2[s, 0], seen2[s, 1] = tcp2[s, 0], tcp2[s, 1]
        accumulate_effort(p2[_UH, s], p2[_UH_PREV, s], p2[_UR, s], goal[s], inv_dt, effort[s])
        if reach_on_command:
            ex = u2[s, 0] - goal[s, 0]
            ey = u2[s, 1] - goal[s, 1]
        else:
            ex = tcp2[s, 0] - goal[s, 0]
            ey = tcp2[s, 1] - goal[s, 1]
        n = i1[_STEPS, s] + 1
        i1[_STEPS, s] = n
        e = 0
        if n % 25 == 0:
            e |= 1
        if n >= f1[_NEXT_LOG, s] and i1[_LOG_N, s] < log_max:
            e |= 2
        if ex * ex + ey * ey < f1[_HALF_W2, s]:
            e |= 4
        flags[_EVENTS, s] = e
        if e:
            due[count] = s
            count += 1
    return count


@njit(cache=True, fastmath=False)
def _copy_rows(
    slots: np.ndarray, a: np.ndarray, a_to: np.ndarray, b: np.ndarray, b_to: np.ndarray
) -> None:  # pragma: no cover - compiled
    """Rows ``slots`` of ``a`` into ``a_to``, and of ``b`` into ``b_to``."""
    for k in range(slots.shape[0]):
        s = slots[k]
        for c in range(a.shape[1]):
            a_to[s, c] = a[s, c]
        for c in range(b.shape[1]):
            b_to[s, c] = b[s, c]


@njit(cache=True, fastmath=False)
def _step_times(
    slots: np.ndarray,
    steps: np.ndarray,
    dt: float,
    timeout: float,
    plain: np.ndarray,
    t_s: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """Whether every slot of ``slots`` is plain (its operator, device and reference batched)
    and none is past ``timeout``: then each slot's trial time ``steps[s] * dt`` is written into
    ``t_s``; otherwise nothing is."""
    for k in range(slots.shape[0]):
        s = slots[k]
        if not plain[s] or steps[s] * dt > timeout:
            return False
    for k in range(slots.shape[0]):
        s = slots[k]
        t_s[s] = steps[s] * dt
    return True


@njit(cache=True, fastmath=False)
def _drive(
    slots: np.ndarray,
    t_s: np.ndarray,
    hands: np.ndarray,
    dev: np.ndarray,
    ref: np.ndarray,
    ref_mode: np.ndarray,
    p2: np.ndarray,
    line: np.ndarray,
    at: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """The device (:meth:`InputDevice.command`) of ``slots``, the command's delay line (the
    ring buffers ``line``, (B, steps + 1, 2), and their counts ``at``: :meth:`DelayLine.push`;
    none when ``line`` has one row) and, for the slots whose ``ref_mode`` is ``_PLAIN``, the
    robot's reference (:meth:`AutonomousReference.command`), with their arithmetic: the human's
    command and the reference into their ring-plane rows."""
    n = line.shape[1]
    for k in range(slots.shape[0]):
        s = slots[k]
        w, scale = dev[s, 1], dev[s, 0]
        if n > 1:
            i = at[s]
            row = line[s, i % n]
            for c in range(2):
                x = hands[s, c]
                row[c] = scale * (w if x > w else -w if x < -w else x)
            old = line[s, (i + 1) % n]
            p2[_UH, s, 0], p2[_UH, s, 1] = old[0], old[1]
            at[s] = i + 1
        else:
            for c in range(2):
                x = hands[s, c]
                p2[_UH, s, c] = scale * (w if x > w else -w if x < -w else x)
        if ref_mode[s] != _PLAIN:
            continue
        mu = (t_s[s] - ref[s, _R_T0]) / ref[s, _R_DURATION]
        if mu >= 1.0:
            frac = 1.0
        elif mu <= 0.0:
            frac = 0.0
        elif ref[s, _R_COSINE] != 0.0:
            frac = 0.5 * (1.0 - math.cos(math.pi * mu))
        else:
            frac = mu
        p2[_UR, s, 0] = ref[s, _R_SX] + frac * ref[s, _R_DX]
        p2[_UR, s, 1] = ref[s, _R_SY] + frac * ref[s, _R_DY]


# Columns of the batch's log rows (sim.trial.TRAJECTORY_COLUMNS's order).
(_L_T, _L_TARGET, _L_UH_Y, _L_UH_Z, _L_UR_Y, _L_UR_Z, _L_U_Y, _L_U_Z, _L_TCP_X, _L_TCP_Y,
 _L_TCP_Z, _L_Q_ERR, _L_ALPHA) = range(13)  # fmt: skip
_LOG_COLUMNS = ("t_s", "target", "uh_y", "uh_z", "ur_y", "ur_z", "u_y", "u_z", "tcp_x", "tcp_y",
                "tcp_z", "q_err_rad", "alpha")  # fmt: skip
assert set(_LOG_COLUMNS) == set(TRAJECTORY_COLUMNS) and len(_LOG_COLUMNS) == 13


@njit(cache=True, fastmath=False)
def _log_and_check(
    slots: np.ndarray,
    flags: np.ndarray,
    i1: np.ndarray,
    f1: np.ndarray,
    par: np.ndarray,
    p2: np.ndarray,
    tcp: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
    q_ref: np.ndarray,
    active: np.ndarray,
    warning: np.ndarray,
    checked: np.ndarray,
    logbuf: np.ndarray,
    bad: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """For the slots with events (:func:`_after_physics`'s flags): the stability check (1:
    ``bad`` 1 for a non-finite state, 2 + w for MuJoCo warning w; such a slot gets no log row)
    and the log row (2: all its columns but the arbiter's weight). Returns how many slots are
    ``bad``."""
    dt, log_every = par[_DT], par[_LOG_EVERY]
    u2 = p2[_U2]
    count = 0
    for k in range(slots.shape[0]):
        s = slots[k]
        e = flags[_EVENTS, s]
        bad[s] = 0
        if e & 1:
            finite = True
            for c in range(qpos.shape[1]):
                if not np.isfinite(qpos[s, c]):
                    finite = False
            for c in range(qvel.shape[1]):
                if not np.isfinite(qvel[s, c]):
                    finite = False
            if not finite:
                bad[s] = 1
            else:
                for w in checked:
                    if warning[s, w, 1]:
                        bad[s] = 2 + w
                        break
            if bad[s]:
                count += 1
                continue
        if e & 2:
            n = i1[_STEPS, s]
            j = i1[_LOG_N, s]
            row = logbuf[s, j]
            row[_L_T] = (n - 1) * dt
            row[_L_TARGET] = active[s]
            row[_L_UH_Y], row[_L_UH_Z] = p2[_UH, s, 0], p2[_UH, s, 1]
            row[_L_UR_Y], row[_L_UR_Z] = p2[_UR, s, 0], p2[_UR, s, 1]
            row[_L_U_Y], row[_L_U_Z] = u2[s, 0], u2[s, 1]
            row[_L_TCP_X], row[_L_TCP_Y], row[_L_TCP_Z] = tcp[s, 0], tcp[s, 1], tcp[s, 2]
            m = 0.0  # np.max(np.abs(qpos - q_ref)): nan if any is
            for c in range(qpos.shape[1]):
                d = abs(qpos[s, c] - q_ref[s, c])
                if d != d:
                    m = d
                    break
                if d > m:
                    m = d
            row[_L_Q_ERR] = m
            i1[_LOG_N, s] = j + 1
            f1[_NEXT_LOG, s] += log_every
    return count


class _SlotHuman(HumanModel):
    """A slot's operator, for its :class:`TrialStep`, when the operator has a batched form: the
    step's set-up resets the form's slot (the batch steps the form for all its slots; a step
    through this object is a call of the form for the one slot)."""

    def __init__(self, form: BatchHumanModel, slot: int) -> None:
        super().__init__()
        self.form, self.slot = form, slot
        self.ids = np.array([slot], dtype=np.int64)

    def reset(self, ctx: HumanContext) -> None:
        super().reset(ctx)
        self.form.reset(self.slot, ctx)

    def step(self, obs: Observation) -> np.ndarray:
        o, s = self.form.obs, self.slot
        o.t_s[s] = obs.t_s
        o.seen_2d[s] = obs.seen_2d
        o.target_2d[s] = obs.target_2d
        o.active[s], o.activated[s] = obs.active, obs.activated
        errors = self.form.step(self.ids, o.hand_2d)
        if errors:
            raise errors[s]
        return o.hand_2d[s]


def _group_order(item: tuple[object, list[int]]) -> tuple[int, int]:
    """The arbiters' calls in a lock step: the scenario's in their order, then given ones."""
    key, members = item
    return (0, key) if isinstance(key, int) else (1, members[0])


class _ContactPossible(Exception):
    """The slot's contact guard could not rule a contact out (simulate it with contacts on)."""


class _Slot:
    """One trial in its slot: its objects and what the lock step calls of them."""

    __slots__ = (
        "setup",
        "spec",
        "plugins",
        "group_key",
        "step",
        "obs",
        "group",
        "human_step",
        "batched_human",
        "ref_mode",
        "reference_command",
        "joints_out",
        "kin",
        "uh2",
        "ur2",
        "wall_s",
        "guard",
        "info",
        "rng_state",
        "rng",
    )

    setup: TrialSetup
    spec: TrialSpec
    plugins: TrialPlugins
    group_key: object  # the arbiter's index in the scenario, or the slot's own for a given one
    step: TrialStep | None  # None until the trial's step is made (a set-up can raise first)
    obs: Observation
    group: BatchArbiter  # the batched form of the trial's arbiter (its slot is the trial's)
    human_step: Callable[[Observation], np.ndarray]
    batched_human: bool  # the operator's batched form steps this slot with the others
    ref_mode: int  # _PLAIN, _CONDITIONED (computed for the batch) or _PER_SLOT
    reference_command: Callable[[float], np.ndarray]
    joints_out: bool
    kin: Kinematics
    uh2: np.ndarray
    ur2: np.ndarray
    wall_s: float
    guard: ContactGuard | None
    info: dict[str, Any]
    rng_state: Mapping[str, Any] | None
    rng: np.random.Generator


def _reference(sl: _Slot, t: float) -> None:
    """Slot ``sl``'s robot reference at ``t`` through its per-trial call, into the slot's row."""
    ur = sl.reference_command(t)
    ur2 = sl.ur2
    if ur is not ur2:
        ur2[0] = ur[0]
        ur2[1] = ur[1]


class BatchRunner:
    """``n_slots`` trials of one scenario in lock step (see the module docstring).

    Args:
        env: the process's environment of the scenario (robot, rings, start postures).
        n_slots: trials run together (>= 1).
    """

    def __init__(self, env: TrialEnvironment, n_slots: int) -> None:
        if n_slots < 1:
            raise ValueError(f"n_slots must be >= 1, got {n_slots}")
        self.env = env
        self.n_slots = n_slots
        self._simulation(env.robot, env.scenario)
        self._constants(env)
        self._rows(env.robot.nq)
        self._conditions(env)
        self._log_rows(env.robot.nq)
        self._guard_rows(env.robot.nq)
        self._views(env.robot.model)
        self._plug(env)

    def _simulation(self, robot: Any, sc: Any) -> None:
        """MuJoCo's batch of the slots' simulations, its rows, the slots' kinematics, IK and
        contact guards."""
        B, model = self.n_slots, robot.model
        self.batch = mujoco.batch.Batch(model, B, nthread=1)
        # mujoco.batch's compiled step, called directly for a subset of the slots (_step);
        # None where this MuJoCo's batch has another layout (its public step then).
        raw: Any = getattr(self.batch, "_b", None)
        self._raw_step: Callable[..., int] | None = (
            raw.step if callable(getattr(raw, "step", None)) and hasattr(self.batch, "_check")
            else None
        )  # fmt: skip
        self._ids_from: np.ndarray | None = None
        self._ids32 = np.zeros(0, dtype=np.int32)
        self.base_flags = int(model.opt.disableflags)
        self._flags: np.ndarray | None = None  # per-slot disable flags, once a slot needs them
        self.qpos = self.batch.bind("qpos")
        self.qvel = self.batch.bind("qvel")
        self.ctrl = self.batch.bind("ctrl")
        self.site_xpos = self.batch.bind("site_xpos")
        self.tcp = self.site_xpos[:, robot.tcp_site_id]  # (B, 3) live view
        self.warning = self.batch.warning
        self.kins = [Kinematics(robot) for _ in range(B)]
        self.ik = BatchIK(self.kins, sc.ik)
        self.time = self.batch.bind("time")
        # Contacts off under a guard (sim.robot.ContactGuard): each slot its own guard, whose
        # reference posture and slacks are its rows of the batch's (below). The guards share
        # the robot's guard's model, its MjData (a scratch space every distance computation
        # overwrites) and its weights.
        guard = getattr(robot, "guard", None)
        self.guards = [copy.copy(guard) for _ in range(B)] if guard is not None else None

    def _constants(self, env: TrialEnvironment) -> None:
        """The scenario's ring plane, rates, rules and limits the lock step reads."""
        sc = env.scenario
        # One origin, one pair of axes (sim.task.build_rings makes the rings so).
        ring = env.rings[0]
        for other in env.rings[1:]:
            if not (
                np.array_equal(other.origin, ring.origin)
                and np.array_equal(other.basis, ring.basis)
            ):
                raise ValueError("lock-step batches need one ring plane for all rings")
        self.h = int(np.argmax(ring.basis[:, 0]))
        self.v = int(np.argmax(ring.basis[:, 1]))
        self.oh = float(ring.origin[self.h])
        self.ov = float(ring.origin[self.v])
        self.dt = 1.0 / sc.rates.control_hz
        self.timeout = sc.task.trial_timeout_s
        self.substeps = max(1, int(round(self.dt / sc.robot.timestep_s)))
        self.reach_on_command = sc.task.reach_rule == "command"
        self.observe_command = (sc.human.observes or sc.task.reach_rule) == "command"
        self.need_tcp2 = not (self.reach_on_command and self.observe_command)
        self.fail_err = sc.ik.fail_error_m
        self.log_every = sc.rates.control_hz / sc.rates.log_hz
        self.log_max = len(TrajectoryLog(self.timeout, sc.rates.log_hz).cols["t_s"])
        self.inv_dt = 1.0 / self.dt

    def _rows(self, nq: int) -> None:
        """The per-slot arrays of the step's commands, display, books and flags."""
        B = self.n_slots
        # The per-slot arrays (see _UH and the other row names), each row a named view.
        self.p2 = p2 = np.zeros((7, B, 2))
        self.uh = p2[_UH]  # the human's command, ring plane [m] (TrialStep.uh_2d)
        self.ur = p2[_UR]  # the robot's reference, ring plane [m]
        self.u2 = p2[_U2]  # the blended command, ring plane [m]
        self.tcp2 = p2[_TCP2]  # the TCP, ring plane [m]
        self.seen2 = p2[_SEEN2]  # the display (TrialStep.seen_2d)
        self.uh_prev = p2[_UH_PREV]
        self.goal = p2[_GOAL]
        self.p3 = p3 = np.zeros((3, B, 3))
        self.u_h = p3[_U_H]  # StepState.u_h
        self.u_r = p3[_U_R]  # StepState.u_r
        self.u_world = p3[_U_WORLD]  # the arbiter's command (the IK's target), base frame
        self.f1 = f1 = np.zeros((3, B))
        self.half_w2 = f1[_HALF_W2]
        self.max_ik_error = f1[_MAX_IK_ERROR]
        self.next_log = f1[_NEXT_LOG]
        self.i1 = i1 = np.zeros((2, B), dtype=np.int64)
        self.steps = i1[_STEPS]  # control steps each trial completed
        self.log_n = i1[_LOG_N]
        self.flags = flags = np.zeros((5, B), dtype=np.int8)
        self.events = flags[_EVENTS]
        self.effort = np.zeros((B, 4))
        # Per slot: its operator steps with the batch's others and its reference is computed
        # for the batch (_Slot.ref_mode is not _PER_SLOT); and that mode.
        self.plain_flag = np.zeros(B, dtype=np.bool_)
        self.ref_mode = np.zeros(B, dtype=np.int8)

    def _conditions(self, env: TrialEnvironment) -> None:
        """The scenario's conditions as rows of the batch (:mod:`fittsbench.sim.conditions`)."""
        B, sc = self.n_slots, env.scenario
        # The scenario's conditions, as rows of the batch (sim.conditions): the delay
        # lines of the operator's view (what it is shown: self.shown) and of its command, the
        # conditioned references, the joint limits.
        self.view_delay, self.command_delay = (
            int(round(sc.teleoperation.view_delay_s / self.dt)) if sc.conditions_active else 0,
            int(round(sc.teleoperation.command_delay_s / self.dt)) if sc.conditions_active else 0,
        )
        self.view_line = np.zeros((B, self.view_delay + 1, 2))
        self.view_at = np.zeros(B, dtype=np.int64)
        self.shown = np.zeros((B, 2)) if self.view_delay else self.seen2
        self.command_line = np.zeros((B, self.command_delay + 1, 2))
        self.command_at = np.zeros(B, dtype=np.int64)
        self.refs = BatchReferences(B)
        self._per_slot_refs: set[int] = set()  # slots whose reference is called per slot
        self.limits = self._limits(env)
        lim = self.limits
        # The limits' step, lower and upper bounds as rows (_to_servo), none without limits.
        self.lim = (
            np.zeros((3, 0)) if lim is None else np.array([lim.step_max, lim.lower, lim.upper])
        )
        self.clipped_steps = np.zeros(B, dtype=np.int64)
        self.clipped = np.zeros(B, dtype=np.int8)

    def _log_rows(self, nq: int) -> None:
        """The log rows, the stability check's verdicts, the joint targets, the constants."""
        B = self.n_slots
        # The log rows of every slot (copied into the trial's log when it ends) and the
        # stability check's verdicts.
        self.logbuf = np.zeros((B, self.log_max, 13))
        self.bad = np.zeros(B, dtype=np.int64)
        self._due = np.zeros(B, dtype=np.int64)  # the slots with events (_after_physics)
        self.checked = np.array([int(w) for w in WARNINGS_CHECKED], dtype=np.int64)
        self.q_ref = np.zeros((B, nq))  # this step's joint targets (StepState.q_ref)
        self.q_prev = np.zeros((B, nq))  # the last step's
        self.par = np.array([self.oh, self.ov, self.inv_dt, self.fail_err, self.dt, self.log_every])
        self.ipar = np.array(
            [
                self.h,
                self.v,
                self.log_max,
                self.need_tcp2,
                self.observe_command,
                self.reach_on_command,
            ],
            dtype=np.int64,
        )

    def _guard_rows(self, nq: int) -> None:
        """The contact guards' rows."""
        B, guard = self.n_slots, getattr(self.env.robot, "guard", None)
        # The contact guards' reference postures (one per pair) and slacks, rows per slot (each
        # slot's guard works on its rows), and their lever weights, the same for all (one model).
        n_pairs = len(guard.pairs) if guard is not None else 0
        self.g_qc = np.zeros((B, n_pairs, nq))
        self.g_slack = np.full((B, n_pairs), -1.0)
        self.g_w = guard.weights.copy() if guard is not None else np.zeros((0, nq))
        if self.guards is not None:
            for s, g in enumerate(self.guards):
                self.g_qc[s], self.g_slack[s] = g.q_c, g.slack
                g.q_c, g.slack = self.g_qc[s], self.g_slack[s]
                g.min_distance_m, g.distance_checks = math.inf, 0

    def _views(self, model: Any) -> None:
        """What the compiled calls, the arbiters and the operators are given: the batch's
        rows, allocated once (the same objects every step)."""
        B = self.n_slots
        self.tau = servo_time_constants(model) / self.dt  # per step of q_ref
        # _to_servo's arrays after the slots (allocated once: the same objects every step).
        self._servo = (
            self.p2,
            self.p3,
            self.ik.last_residual_m,
            self.ik.q,
            self.q_ref,
            self.q_prev,
            self.tau,
            self.ctrl,
            self.f1,
            self.flags,
            self.par,
            self.ipar,
            self.qpos,
            self.g_qc,
            self.g_w,
            self.g_slack,
            self.lim,
            self.clipped_steps,
            self.clipped,
            self.i1,
        )
        # What the arbiters see (plugin.batch.BatchStepState): the batch's rows, and the
        # batched form of each of the scenario's arbiters, made when a trial first needs it.
        self.arb_state = BatchStepState(
            t_s=np.zeros(B),
            u_h=self.u_h,
            u_r=self.u_r,
            q=self.qpos,
            dq=self.qvel,
            q_ref=self.q_ref,
            tcp=self.tcp,
            active=np.zeros(B, dtype=np.int64),
            previous=np.zeros(B, dtype=np.int64),
            start_u=np.zeros((B, 3)),
            activated=np.zeros(B, dtype=np.bool_),
        )
        self.groups: dict[object, BatchArbiter] = {}
        # What a batched operator sees (plugin.batch.BatchObservation): the display, the
        # target, its index and activation are the batch's own rows; the hands its output.
        self.human_obs = BatchObservation(
            t_s=np.zeros(B),
            seen_2d=self.shown,
            target_2d=self.goal,
            active=self.arb_state.active,
            activated=self.arb_state.activated,
            hand_2d=np.zeros((B, 2)),
        )
        self._human: BatchHumanModel | None | bool = False  # False: not looked up yet
        # The plain device's gain and workspace, and the plain reference's state (_drive).
        self.dev = np.zeros((B, 2))
        self.ref = np.zeros((B, 7))
        self.slots: list[_Slot | None] = [None] * B
        self._fresh: list[int] = []  # slots whose step.activated is True
        # The slots whose trial observes its steps (TrialPlugins.on_step).
        self._on_step: dict[int, Callable[[float, np.ndarray], None]] = {}
        self.busy = False  # a queue is being run

    @staticmethod
    def _limits(env: TrialEnvironment) -> JointLimiter | None:
        """The scenario's joint limits (every trial's :class:`JointLimiter` is made alike), or
        None: none bind, or they are invalid (each trial's set-up then fails with the reason)."""
        sc = env.scenario
        if not (sc.conditions_active and sc.limits.active):
            return None
        try:
            return JointLimiter.of(sc, env.robot)
        except ValueError:
            return None

    def _plug(self, env: TrialEnvironment) -> None:
        """The scenario's own conditions (``conditions:``, :mod:`fittsbench.sim.conditions.
        plugged`), for a scenario that names one: their hooks take the place of the view's
        step (``_view_step``, None without a view delay or an observing condition) and follow
        the device (``_command_step``), so a scenario without them pays nothing per step."""
        self.plugged: PluggedConditions | None = None
        self._view_step: ViewStep | None = self._view_delayed if self.view_delay else None
        self._command_step: ViewStep | None = None
        sc = env.scenario
        if not sc.conditions:
            return
        from fittsbench.sim.conditions.plugged import PluggedConditions

        state = ConditionState(
            t_s=self.human_obs.t_s,
            seen_2d=self.shown,
            u_h_2d=self.uh,
            target_2d=self.goal,
            active=self.arb_state.active,
            activated=self.arb_state.activated,
        )
        self.plugged = plugged = PluggedConditions(sc, state, self.dt)
        if plugged.observers:
            if self.shown is self.seen2:  # what the operator is shown gets rows of its own
                self.shown = np.zeros((self.n_slots, 2))
                self.human_obs.seen_2d = state.seen_2d = self.shown
            self._view_step = self._view_conditioned
        if plugged.commanders:
            self._command_step = self._command_conditioned

    def _view_delayed(self, live: list[int], ids: np.ndarray) -> tuple[list[int], np.ndarray]:
        """What the operators of ``live`` (``ids``) are shown: the view's delay line."""
        delay_rows(ids, self.seen2, self.view_line, self.view_at, self.shown)
        return live, ids

    def _view_conditioned(self, live: list[int], ids: np.ndarray) -> tuple[list[int], np.ndarray]:
        """What the operators of ``live`` (``ids``) are shown: the display (behind the view's
        delay line), then the conditions' ``observe`` hooks. Returns the slots that go on."""
        if self.view_delay:
            delay_rows(ids, self.seen2, self.view_line, self.view_at, self.shown)
        else:
            self.shown[ids] = self.seen2[ids]
        assert self.plugged is not None
        return self.plugged.observe(live, ids, self._end)

    def _command_conditioned(
        self, live: list[int], ids: np.ndarray
    ) -> tuple[list[int], np.ndarray]:
        """The commands of the operators of ``live`` (``ids``) on their way to the arbiters:
        the conditions' ``command`` hooks. Returns the slots that go on."""
        assert self.plugged is not None
        return self.plugged.command(live, ids, self._end)

    # --- slots ---------------------------------------------------------------------------------

    def _start(
        self,
        s: int,
        spec: TrialSpec,
        rng: np.random.Generator,
        plugins: TrialPlugins = _NONE,
        on: bool = False,
    ) -> None:
        """Trial ``spec`` into slot ``s``, the arm at rest on the ring's first target (``on``:
        with contacts on, for a trial simulated again or a person's); raises where the trial's
        set-up fails."""
        env, sc, batch = self.env, self.env.scenario, self.batch
        on = on or (plugins.human is not None and not plugins.replayable)
        sl = _Slot()
        self.slots[s] = sl
        sl.spec, sl.rng, sl.plugins, sl.wall_s, sl.step = spec, rng, plugins, 0.0, None
        sl.guard = None if self.guards is None or on else self.guards[s]
        sl.rng_state = rng.bit_generator.state if sl.guard is not None else None
        sl.info = {"ring": env.rings[spec.ring_index].label,
                   "gamma": sc.autonomy.levels[spec.gamma_index]}  # fmt: skip
        self.steps[s] = 0
        self.max_ik_error[s] = 0.0
        if self._flags is not None or on:
            if self._flags is None:
                self._flags = batch.expand("opt.disableflags")
            self._flags[s] = self.base_flags & ~_CONTACT_OFF if on else self.base_flags
        sl.setup = setup = TrialSetup(env, spec, rng, TrajectoryLog(self.timeout, sc.rates.log_hz))
        # The arm at rest, the IK warm-started there.
        q0 = setup.q0
        ids = [s]
        batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
        self.qpos[s] = q0
        self.ctrl[s] = q0
        batch.forward(ids)
        self.ik.reset(s, q0, env.R_des)
        if plugins.on_step is not None:
            self._on_step[s] = plugins.on_step
            plugins.on_step(float(self.time[s]), self.qpos[s])
        else:
            self._on_step.pop(s, None)
        # The operator (reset with the trial's generator first), the device and the reference,
        # with the batch's rows as the display and command buffers.
        form = None if plugins.human is not None else self._human_form()
        human = (
            plugins.human if plugins.human is not None
            else make_human(sc) if form is None
            else _SlotHuman(form, s)
        )  # fmt: skip
        step = setup.make_step(human, self.seen2[s], self.uh[s])
        sl.step = step
        self._start_delays(s, step)
        if self.plugged is not None:
            self.plugged.start(s, spec, setup.gamma, setup.ring, step.start_2d)
        self.clipped_steps[s] = 0
        # The arbiter: the slot's trial in its batched form (plugin.batch).
        self._start_arbiter(s, sl)
        # The step's first commands: the operator's, the robot's and the blended one on the
        # ring's first target, the TCP there.
        u_world = setup.ring.to_world(step.start_2d)
        ast = self.arb_state
        self.u_h[s] = u_world
        self.u_r[s] = u_world
        ast.start_u[s] = u_world
        self.u_world[s] = u_world
        self.q_ref[s] = q0
        self.q_prev[s] = q0
        self.u2[s] = step.start_2d
        self.tcp2[s] = step.start_2d
        self.uh_prev[s] = step.start_2d
        self.effort[s] = 0.0
        self.goal[s] = step.goal_2d
        self.half_w2[s] = step.half_width2
        self.next_log[s] = 0.0
        self.log_n[s] = 0
        self._start_reference(s, sl, step, isinstance(human, _SlotHuman))
        sl.kin, sl.uh2 = self.kins[s], self.uh[s]
        self.flags[_IK, s], self.flags[_GUARDED, s] = not sl.joints_out, sl.guard is not None
        self._fresh.append(s)  # the first target is active from the first step
        if sl.guard is not None:  # contacts off: see _physics
            sl.guard.reset()

    def _start_delays(self, s: int, step: TrialStep) -> None:
        """Slot ``s``'s delay lines: the start shown, and the stick's start command sent, until
        the delay has passed (the rows of :func:`~fittsbench.sim.conditions.delay_rows`); the
        start shown in the operator's rows where they are not the display's."""
        if self.shown is not self.seen2:
            self.shown[s] = step.start_2d
            step.obs.seen_2d = self.shown[s]
        if self.view_delay:
            self.view_line[s] = step.start_2d
            self.view_at[s] = 0
        if self.command_delay:
            device = step.device
            self.command_line[s] = device.command(step.start_2d / device.scale, np.zeros(2))
            self.command_at[s] = 0

    def _start_arbiter(self, s: int, sl: _Slot) -> None:
        """Slot ``s``'s arbiter reset for its trial: in the batched form of the scenario's
        arbiter, or a given instance in a form of its own (called per trial)."""
        given = sl.plugins.arbiter
        if given is None:
            index = sl.spec.arbiter_index
            sl.group_key = index
            group = self.groups.get(index)
            if group is None:
                sc = self.env.scenario
                group = batch_form(lambda: make_arbiter(sc, index), self.arb_state)
                self.groups[index] = group
        else:
            sl.group_key = ("given", s)
            group = PerTrialArbiters(lambda: given, given, self.arb_state)
            self.groups[sl.group_key] = group
        group.reset(s, sl.setup.arbiter_context(self.kins[s]))
        sl.group = group
        sl.joints_out = group.output == "joints"

    def _start_reference(self, s: int, sl: _Slot, step: TrialStep, batched_human: bool) -> None:
        """How slot ``s``'s operator and reference are stepped: a batched operator with the
        batch's others (its rows of ``human_obs``); the plain and the scenario's conditioned
        reference computed for the batch (:func:`_drive`, ``BatchReferences``), another per
        slot; the device computed for the batch."""
        ur2 = self.ur[s]
        reference = step.reference
        if hasattr(reference, "bind_output"):
            reference.bind_output(ur2)  # the reference writes into the batch's row
        sl.obs = step.obs
        sl.human_step = step.human.step
        sl.batched_human = batched_human
        self.dev[s] = step.device.scale, step.device.workspace_m
        if type(reference) is AutonomousReference:
            sl.ref_mode = _PLAIN
            self._reference_row(s)
        elif type(reference) is ConditionedReference:
            sl.ref_mode = _CONDITIONED
            self.refs.load(s, reference)
        else:
            sl.ref_mode = _PER_SLOT
        self.ref_mode[s] = sl.ref_mode
        if sl.ref_mode != _CONDITIONED:
            self.refs.clear(s)
        if sl.ref_mode == _PER_SLOT:
            self._per_slot_refs.add(s)
        else:
            self._per_slot_refs.discard(s)
        self.plain_flag[s] = sl.batched_human and sl.ref_mode != _PER_SLOT
        sl.reference_command = reference.command
        sl.ur2 = ur2

    def _reference_row(self, s: int) -> None:
        """Slot ``s``'s reference state into its row (at the start and each activation)."""
        sl = self.slots[s]
        assert sl is not None and sl.step is not None
        r = cast("AutonomousReference", sl.step.reference)
        self.ref[s] = (
            r._t0,
            r.duration_s,
            float(r._cosine),
            r._start[0],
            r._start[1],
            r._delta[0],
            r._delta[1],
        )

    def _human_form(self) -> BatchHumanModel | None:
        """The scenario operator's batched form (made once), or None: it has none."""
        if self._human is False:
            sc = self.env.scenario
            self._human = human_batch_form(lambda: make_human(sc), self.human_obs)
        return cast("BatchHumanModel | None", self._human)

    def _result(self, s: int, status: TrialStatus, reason: str) -> TrialResult:
        sl = self.slots[s]
        assert sl is not None
        setup = sl.setup
        if sl.step is not None:
            sl.step.steps = int(self.steps[s])
        setup.max_ik_error = float(self.max_ik_error[s])
        log, n = setup.log, int(self.log_n[s])
        rows = self.logbuf[s, :n]
        for k, col in enumerate(_LOG_COLUMNS):
            log.cols[col][:n] = rows[:, k]
        log.n = n
        return TrialResult(
            spec=sl.spec,
            status=status,
            reason=reason,
            reaches=setup.reaches,
            trajectory=log.arrays(),
            wall_s=sl.wall_s,
            steps=setup.steps,
            max_ik_error_m=setup.max_ik_error,
            info=sl.info,
            limit_clipped_steps=int(self.clipped_steps[s]) if setup.limiter is not None else 0,
        )

    def _end(self, s: int, err: Exception) -> None:
        """Slot ``s``'s trial raised ``err``: its result (as :func:`run_trial` and the runner
        make it) into ``self._ended`` and the slot freed; or, when a contact was possible with
        contacts off, the trial again from its start with contacts on (after the lock step)."""
        sl = self.slots[s]
        assert sl is not None
        self._gone.add(s)
        if isinstance(err, _ContactPossible):
            self._again.append((s, str(err)))
            return
        if isinstance(err, TrialFault):
            result = self._result(s, TrialStatus.FAILED, str(err))
        elif isinstance(err, (FloatingPointError, np.linalg.LinAlgError)):
            result = self._result(s, TrialStatus.FAILED, f"numerical: {err}")
        else:  # a plug-in's bug: the runner's failed result
            result = self._on_error(sl.spec, err)
        self._ended.append((s, result))
        self.slots[s] = None

    def _begin(
        self, s: int, spec: TrialSpec, rng: np.random.Generator, plugins: TrialPlugins = _NONE
    ) -> None:
        try:
            self._start(s, spec, rng, plugins)
        except Exception as err:
            self._end(s, err)

    def _simulate_again(self) -> None:
        """The trials whose contact guard fired, from their start with contacts on."""
        while self._again:
            s, near = self._again.pop()
            old = self.slots[s]
            assert old is not None and old.rng_state is not None
            old.rng.bit_generator.state = old.rng_state
            info = f"simulated again with contacts on ({near})"
            try:
                self._start(s, old.spec, old.rng, old.plugins, on=True)
            except Exception as err:
                self._end(s, err)
            sl = self.slots[s]
            if sl is not None:
                sl.info["contacts"] = info
                sl.wall_s = old.wall_s
            elif self._ended and self._ended[-1][0] == s:
                self._ended[-1][1].info["contacts"] = info

    # --- the queue -----------------------------------------------------------------------------

    def run(self, trials: Iterable[QueuedTrial], on_error: ErrorResult) -> Iterator[TrialResult]:
        """Run ``trials`` (each with its generator), yielding each result as it finishes.

        Args:
            trials: the queue: (spec, generator) pairs, or (spec, generator, plug-ins), taken
                as slots free up.
            on_error: the failed result of a trial whose plug-in raised an unexpected error
                (the runner's).

        Raises:
            fittsbench.core.interrupt.Interrupt: on Ctrl-C / SIGTERM (checked every lock step);
                the unfinished trials are dropped.
        """
        self.busy = True
        try:
            yield from self._run(iter(trials), on_error)
        finally:
            self.busy = False

    def _run(self, queue: Iterator[QueuedTrial], on_error: ErrorResult) -> Iterator[TrialResult]:
        self.slots = [None] * self.n_slots  # nothing of an earlier queue is kept
        self._fresh = []
        self._on_step = {}
        self._on_error = on_error
        self._ended: list[tuple[int, TrialResult]] = []
        self._again: list[tuple[int, str]] = []
        self._gone: set[int] = set()
        slots = self.slots
        free = list(range(self.n_slots - 1, -1, -1))
        stop = interrupt.FLAG
        queued = True  # the queue may have trials left
        active: list[int] = []
        act = np.zeros(0, dtype=np.int64)
        while True:
            # Free slots take the next trials (one that ends in its set-up leaves it free).
            if free and queued:
                while free:
                    item = next(queue, None)
                    if item is None:
                        queued = False
                        break
                    s = free[-1]
                    self._begin(s, *item)
                    if self._again:
                        self._simulate_again()
                    if slots[s] is not None:
                        free.pop()
                active = [s for s in range(self.n_slots) if slots[s] is not None]
                act = np.array(active, dtype=np.int64)
            for _, result in self._ended:
                yield result
            self._ended.clear()
            if not active:
                return
            if stop.signum:
                raise interrupt.Interrupt(stop.signum)
            t0 = time.perf_counter()
            self._gone.clear()
            self._lock_step(active, act)
            if self._again:
                self._simulate_again()
            share = (time.perf_counter() - t0) / len(active)
            ended = self._ended
            if not ended:
                for s in active:
                    sl = slots[s]
                    assert sl is not None
                    sl.wall_s += share
                continue
            for s in active:
                sl = slots[s]
                if sl is not None:
                    sl.wall_s += share
            for s, result in ended:
                result.wall_s += share
                free.append(s)
            free.sort(reverse=True)
            for _, result in ended:
                yield result
            ended.clear()
            active = [s for s in range(self.n_slots) if slots[s] is not None]
            act = np.array(active, dtype=np.int64)

    # --- one control step of every active slot ------------------------------------------------

    def _lock_step(self, active: list[int], act: np.ndarray) -> None:
        """One control step of the slots ``active`` (``act``, as an int64 array): the step's
        operations in the order of :mod:`fittsbench.sim.step`, per trial where a plug-in is
        called per trial, for the batch at once elsewhere."""
        slots, ast = self.slots, self.arb_state
        for s in self._fresh:  # a target activated: the sequence fields of the batch's rows
            sl = slots[s]
            if sl is not None and sl.step is not None:
                ast.active[s], ast.previous[s] = sl.step.active, sl.step.previous
                ast.activated[s] = True
        # 1-2. The operator sees the display and moves the stick; the robot's reference.
        if _step_times(act, self.steps, self.dt, self.timeout, self.plain_flag, self.human_obs.t_s):
            # Every slot's operator batched and its reference computed for the batch, none past
            # its time: all in the operator's one call and a few compiled ones.
            live = self._operators(active, act)
        else:  # i * dt there, slot by slot
            live = self._operators_per_slot(active, self.steps.tolist())
        if not live:
            return
        # live is ordered as active is: the same slots when as many
        ids = act if len(live) == len(active) else np.array(live, dtype=np.int64)
        self._mix(live, ids)

    def _operators_per_slot(self, active: list[int], steps: list[int]) -> list[int]:
        """Steps 1-2 for the slots ``active`` where some operator is not batched or some
        reference is called per slot, or a trial is past its time: the operators slot by slot
        (the batched ones together); returns the slots that go on."""
        slots, dt, timeout, end = self.slots, self.dt, self.timeout, self._end
        human_t, hands = self.human_obs.t_s, self.human_obs.hand_2d
        going: list[int] = []
        for s in active:
            sl = slots[s]
            assert sl is not None and sl.step is not None  # an active slot holds a started trial
            t = steps[s] * dt
            if t > timeout:
                step = sl.step
                end(
                    s,
                    TrialFault(
                        "timeout",
                        f"trial exceeded {timeout:g} s after {step.k - 1} of {step.n_moves} "
                        "movements",
                    ),
                )
                continue
            human_t[s] = t
            going.append(s)
        if not going:
            return going
        if self._view_step is not None:  # the view's delay line, the conditions' hooks
            going, _ = self._view_step(going, np.array(going, dtype=np.int64))
            if not going:
                return going
        live: list[int] = []
        batched: list[int] = []  # slots whose operator's batched form steps them together
        for s in going:
            sl = slots[s]
            assert sl is not None and sl.step is not None
            if sl.batched_human:
                batched.append(s)
                continue
            try:
                obs = sl.obs
                obs.t_s = float(human_t[s])
                obs.activated = sl.step.activated
                hand = sl.human_step(obs)
                obs.hand_2d = hand
                hands[s] = hand
            except Exception as err:
                end(s, err)
                continue
            live.append(s)
        if batched:
            live += self._step_operators(batched, np.array(batched, dtype=np.int64))
            live.sort()
        return self._drive(live)

    def _step_operators(self, batched: list[int], ids: np.ndarray) -> list[int]:
        """The batched operator's one call for the slots ``batched`` (``ids``); returns the
        slots whose operator did not fail."""
        form = self._human_form()
        assert form is not None
        try:
            errors = form.step(ids, self.human_obs.hand_2d)
        except Exception as err:
            for s in batched:
                self._end(s, err)
            return []
        if not errors:
            return batched
        for s in sorted(errors):
            self._end(s, errors[s])
        return [s for s in batched if s not in errors]

    def _drive(self, live: list[int], ids: np.ndarray | None = None) -> list[int]:
        """Step 2 for the slots ``live`` (``ids`` as an array, if at hand), whose operators
        have moved: the device and the command's delay line, and the robot's reference
        (compiled for the batch, per slot for a reference called per slot). Returns the slots
        that go on."""
        if not live:
            return live
        if ids is None:
            ids = np.array(live, dtype=np.int64)
        t_s, p2 = self.human_obs.t_s, self.p2
        _drive(
            ids, t_s, self.human_obs.hand_2d, self.dev, self.ref, self.ref_mode, p2,
            self.command_line, self.command_at,
        )  # fmt: skip
        if self._command_step is not None:  # the conditions' hooks on the operators' commands
            live, ids = self._command_step(live, ids)
            if not live:
                return live
        if self.refs.used:  # the slots holding a conditioned reference (the kernel skips others)
            self.refs.command(ids, t_s, p2[_UH], p2[_UR])
        if not self._per_slot_refs:
            return live
        going: list[int] = []
        for s in live:
            sl = self.slots[s]
            assert sl is not None
            if sl.ref_mode == _PER_SLOT:
                try:
                    _reference(sl, float(t_s[s]))
                except Exception as err:
                    self._end(s, err)
                    continue
            going.append(s)
        return going

    def _mix(self, live: list[int], ids: np.ndarray) -> None:
        """Steps 3-4 for the slots ``live`` (``ids``), whose operators have moved: the
        arbiters, the IK, the servo commands, the physics, the view and the reach rule."""
        slots, end, gone = self.slots, self._end, self._gone
        u_world, ik = self.u_world, self.ik
        ast = self.arb_state
        p2, p3, f1, flags, par, ipar = self.p2, self.p3, self.f1, self.flags, self.par, self.ipar
        # The commands in the base frame and the trial times.
        _commands(ids, p2, p3, ast.t_s, self.i1, par, ipar)
        # 3. The arbiters, each in one call of its batched form for its slots; the TCP
        # commands through the IK, all at once.
        ik_ids = self._arbiters(live, ids)
        if len(ik_ids):
            for s in ik.solve(ik_ids, u_world):
                end(
                    s,
                    TrialFault(
                        "ik",
                        f"IK diverged (non-finite solution for target {u_world[s].tolist()})",
                    ),
                )
        if gone:
            live = [s for s in live if s not in gone]
            if not live:
                return
            ids = np.array(live, dtype=np.int64)
        # The IK's checks and targets, the joint limits, the servo commands with velocity
        # feed-forward and the contact guards' bounds, in one call; then the clipped slots' TCP
        # commands (their targets' TCP: after the servo commands, which do not
        # read them).
        mode = 3 if self.limits is None else 7
        n_ik, n_near, n_clipped = _to_servo(ids, mode, *self._servo)
        if n_ik:
            self._ik_faults(ids)
        if n_clipped:
            self._clipped(ids)
        if n_near:  # contact guards whose bound failed (IK faults are gone already)
            self._near(ids)
        if gone:
            live = [s for s in live if s not in gone]
            if not live:
                return
            ids = np.array(live, dtype=np.int64)
        # The physics: one batch step.
        self._physics(live, ids)
        if self._on_step:
            self._observe(live)
        if gone:
            live = [s for s in live if s not in gone]
            if not live:
                return
            ids = np.array(live, dtype=np.int64)
        # 4. The view, the effort, the step count and the reach rule, all at once; then, per
        # trial where due, the stability check, a row of the log and the next target.
        n_due = _after_physics(
            ids, self.tcp, p2, self.effort, f1, self.i1, flags, par, ipar, self._due
        )
        fresh, self._fresh = self._fresh, []
        activated = self.arb_state.activated
        for s in fresh:  # the flag holds for the step a target activated in
            activated[s] = False
            sl = slots[s]
            if sl is not None and s not in gone:
                assert sl.step is not None
                sl.step.activated = False
        if n_due:
            self._after_events(self._due[:n_due])

    def _observe(self, live: list[int]) -> None:
        """The slots among ``live`` whose trial observes its steps: their time and posture."""
        for s in live:
            on_step = self._on_step.get(s)
            if on_step is not None and s not in self._gone:
                try:
                    on_step(float(self.time[s]), self.qpos[s])
                except Exception as err:
                    self._end(s, err)

    def _arbiters(self, live: list[int], ids: np.ndarray) -> np.ndarray:
        """Step 3 for the slots ``live`` (``ids``): every arbiter's command through its batched
        form; a joint-target arbiter's targets and their TCP point set. Returns the slots whose
        command goes through the IK (in slot order)."""
        slots, groups = self.slots, self.groups
        if len(groups) == 1:
            (group,) = groups.values()
            return self._arbiter_call(group, ids, live)
        by_group: dict[object, list[int]] = {}
        for s in live:
            sl = slots[s]
            assert sl is not None
            by_group.setdefault(sl.group_key, []).append(s)
        ik: list[np.ndarray] = []
        for key, members in sorted(by_group.items(), key=_group_order):
            ik.append(self._arbiter_call(groups[key], np.array(members, dtype=np.int64), members))
        return np.sort(np.concatenate(ik))

    def _operators(self, batched: list[int], ids: np.ndarray) -> list[int]:
        """Steps 1-2 for the slots ``batched`` (``ids``), every one with a batched operator and
        a reference computed for the batch, none past its time: the view's delay line, the
        operator's one call, the device and the reference. Returns the slots that go on."""
        if self._view_step is not None:  # the view's delay line, the conditions' hooks
            batched, ids = self._view_step(batched, ids)
            if not batched:
                return batched
        going = self._step_operators(batched, ids)
        return self._drive(going, ids if len(going) == len(batched) else None)

    def _arbiter_call(self, group: BatchArbiter, ids: np.ndarray, members: list[int]) -> np.ndarray:
        """One call of ``group`` for its slots ``ids`` (``members``); the slots among them that
        go through the IK."""
        joints = group.output == "joints"
        out = self.q_ref if joints else self.u_world
        try:
            errors = group.command(ids, out)
        except Exception as err:
            for s in members:
                self._end(s, err)
            return ids[:0]
        if errors:
            for s, fault in sorted(errors.items()):
                self._end(s, fault)
        if not joints:
            if errors:
                return np.array([s for s in members if s not in errors], dtype=np.int64)
            return ids
        q_ref, u_world, gone, slots = self.q_ref, self.u_world, self._gone, self.slots
        tcp = group.target_tcp
        if tcp is not None:  # the arbiter's own (an ended slot's row is not read); the IK's
            _copy_rows(ids, tcp, u_world, q_ref, self.ik.q)  # start for the next step
            return ids[:0]
        for s in members:
            if s in gone:
                continue
            try:
                sl = slots[s]
                assert sl is not None
                sl.kin.tcp_into(q_ref[s], u_world[s])
            except Exception as err:
                self._end(s, err)
        # The IK's start for the next step (an ended slot's row is reset with its next trial).
        self.ik.q[ids] = q_ref[ids]
        return ids[:0]

    def _clipped(self, ids: np.ndarray) -> None:
        """The slots among ``ids`` whose targets the limits clipped this step (still running):
        their TCP command the clipped targets' TCP (the slot's kinematics), and its ring-plane
        blended command with it; a joint-target arbiter's next start the clipped targets."""
        q_ref, u_world, ik_q, u2 = self.q_ref, self.u_world, self.ik.q, self.u2
        h, v, oh, ov = self.h, self.v, self.oh, self.ov
        for s in ids[self.clipped[ids] != 0].tolist():
            sl = self.slots[s]
            if sl is None or s in self._gone:
                continue
            try:
                sl.kin.tcp_into(q_ref[s], u_world[s])
            except Exception as err:
                self._end(s, err)
                continue
            u2[s, 0] = u_world[s, h] - oh
            u2[s, 1] = u_world[s, v] - ov
            if sl.joints_out:
                ik_q[s] = q_ref[s]

    def _ik_faults(self, ids: np.ndarray) -> None:
        """The trials among ``ids`` whose IK residual :func:`_to_servo` flagged: a fault."""
        ik, end, dt, flags = self.ik, self._end, self.dt, self.flags[_IK_FLAG]
        for s in ids[flags[ids] != 0].tolist():
            i = int(self.steps[s])
            t = i * dt
            if flags[s] == 1:
                residual = float(ik.last_residual_m[s])
                fail = self.fail_err
                end(
                    s,
                    TrialFault(
                        "ik",
                        f"IK error {residual * 1000:.2f} mm at t = {t:.3f} s exceeds "
                        f"{fail * 1000:.2f} mm",
                    ),
                )
            elif i > 0:  # nan: diverged (no residual at the first step)
                end(s, TrialFault("ik", f"IK diverged (non-finite solution) at t = {t:.3f} s"))

    def _near(self, ids: np.ndarray) -> None:
        """The slots among ``ids`` (still running) whose contact guard's bound failed: the
        distances computed at their posture (:meth:`ContactGuard.recenter`); where a contact is
        possible, the trial is to be simulated again with contacts on."""
        gone, near = self._gone, self.flags[_NEAR]
        for s in ids[near[ids] != 0].tolist():
            if s in gone:
                continue
            sl = self.slots[s]
            assert sl is not None and sl.guard is not None
            guard = sl.guard
            if not guard.recenter(self.qpos[s]):
                t = int(self.steps[s]) * self.dt
                gap = guard.min_distance_m * 1000
                self._end(s, _ContactPossible(f"two links {gap:.2f} mm apart at t = {t:.3f} s"))

    def _physics(self, live: list[int], ids: np.ndarray) -> None:
        """The MuJoCo steps of the slots ``ids`` (``live``). With contacts off under a guard,
        the posture each MuJoCo step starts from is proved clear of contact first
        (sim.robot.ContactGuard); :func:`_to_servo` checked the first."""
        substeps = self.substeps
        if self.guards is None or substeps == 1:
            self._step(ids, substeps)
            return
        self._step(ids, 1)
        for _ in range(substeps - 1):
            if self._gone:
                ids = np.array([s for s in live if s not in self._gone], dtype=np.int64)
            if _guards_clear(ids, self.flags, self.qpos, self.g_qc, self.g_w, self.g_slack):
                self._near(ids)
                ids = np.array([s for s in live if s not in self._gone], dtype=np.int64)
            self._step(ids, 1)

    def _step(self, ids: np.ndarray, nstep: int) -> None:
        """``nstep`` MuJoCo steps of the slots ``ids``; a slot whose simulation MuJoCo refuses
        ends with MuJoCo's message."""
        if len(ids) == 0:
            return
        try:
            if len(ids) == self.n_slots:
                self.batch.step(None, nstep)
            elif self._raw_step is not None:
                # The slots as MuJoCo's batch takes them (int32), without its validation of
                # every call's ids (sorted, unique, in range: the batch's own always are),
                # which costs more than a slot's physics step; a failure raises as step() does.
                if ids is not self._ids_from:
                    self._ids_from, self._ids32 = ids, ids.astype(np.int32)
                nfail = self._raw_step(self._ids32, nstep, _STAGE_NONE)
                if nfail:
                    self.batch._check(self._ids32, nfail)
            else:
                self.batch.step(ids, nstep)
        except mujoco.batch.SimulationError as err:
            for s in err.ids.tolist():
                self._end(int(s), RuntimeError(self.batch.error(int(s))))

    def _after_events(self, due: np.ndarray) -> None:
        """The slots ``due``, whose step has events (:func:`_after_physics`'s flags): the
        stability check and the log rows for all of them in one call (:func:`_log_and_check`),
        then per slot the arbiter's weight in its row, a fault, a reached target."""
        events = self.events
        ast = self.arb_state
        n_bad = _log_and_check(
            due,
            self.flags,
            self.i1,
            self.f1,
            self.par,
            self.p2,
            self.tcp,
            self.qpos,
            self.qvel,
            self.q_ref,
            ast.active,
            self.warning,
            self.checked,
            self.logbuf,
            self.bad,
        )
        logbuf, log_n, bad, slots = self.logbuf, self.log_n, self.bad, self.slots
        for s in due.tolist():
            e = int(events[s])
            sl = slots[s]
            assert sl is not None
            if n_bad and bad[s]:
                self._unstable(s, sl, int(bad[s]))
                continue
            if e & 2:
                try:
                    logbuf[s, log_n[s] - 1, _L_ALPHA] = sl.group.weight(s)
                except Exception as err:
                    log_n[s] -= 1  # the row is not kept, the step not counted
                    self.steps[s] -= 1
                    self._end(s, err)
                    continue
            if e & 4:
                self._reached(s, sl)

    def _unstable(self, s: int, sl: _Slot, bad: int) -> None:
        """Slot ``s``'s stability check failed (``bad``: see :func:`_log_and_check`)."""
        n = int(self.steps[s])
        t = (n - 1) * self.dt
        sl.setup.checked_steps = n
        if bad == 1:
            err = TrialFault("unstable", f"non-finite simulation state at t = {t:.3f} s")
        else:
            name = mujoco.mjtWarning(bad - 2).name
            err = TrialFault("unstable", f"MuJoCo warning {name} at t = {t:.3f} s")
        self.steps[s] = n - 1  # a step counts once its checks passed
        self._end(s, err)

    def _reached(self, s: int, sl: _Slot) -> None:
        """Slot ``s``'s active target was reached this step: the movement recorded, the next
        target activated (or the trial's result, after its last)."""
        step = sl.step
        assert step is not None
        n = int(self.steps[s])
        t = (n - 1) * self.dt
        try:
            point = self.u2[s] if self.reach_on_command else self.tcp2[s]
            t_reach = self._on_reach(s, sl, t, n, point)
            if not step.advance(t_reach, point, self.u2[s]):
                self._ended.append((s, self._result(s, TrialStatus.OK, "")))
                self.slots[s] = None
                return
            self.goal[s] = step.goal_2d
            if sl.ref_mode == _PLAIN:
                self._reference_row(s)
            elif sl.ref_mode == _CONDITIONED:
                self.refs.activated(s, cast("ConditionedReference", step.reference))
            self._fresh.append(s)
        except Exception as err:
            self._end(s, err)

    def _on_reach(self, s: int, sl: _Slot, t: float, n: int, point: np.ndarray) -> float:
        """Record the movement just completed; its reach
        time [s]."""
        setup, step = sl.setup, sl.step
        assert step is not None
        t_reach = t if self.reach_on_command else n * self.dt
        effort = self.effort[s]
        setup.reaches.append(
            reach_record(setup.reach_prefix, step, t_reach, point, effort, setup.first_excluded)
        )
        self.arb_state.start_u[s] = self.u_world[s]
        effort[:] = 0.0
        return t_reach


def run_batched(
    env: TrialEnvironment,
    trials: Iterable[tuple[TrialSpec, np.random.Generator]],
    n_slots: int,
    on_error: ErrorResult,
) -> Iterator[TrialResult]:
    """Run ``trials`` in lock-step batches of ``n_slots`` (see :class:`BatchRunner`)."""
    yield from BatchRunner(env, n_slots).run(trials, on_error)
