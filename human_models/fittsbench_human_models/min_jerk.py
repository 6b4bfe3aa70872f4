"""Open-loop planner: minimum-jerk submovements with stochastic corrections.

After Flash & Hogan (1985) for the shape of each submovement and Meyer et al. (1988) for the
stochastic optimized-submovement account of Fitts' law: when a target activates, the operator
waits a reaction time, then plans one minimum-jerk stick movement toward where the target
appears relative to the arm's point on the display. Its duration follows the participant's
own Fitts line, ``D = a + b * log2(d / W + 1)`` for the seen distance ``d``, and its end point
scatters with a standard deviation proportional to the submovement's mean speed, ``d / D``
(Meyer et al. 1988's ``S = K * D / T``: signal-dependent noise, so a faster submovement is a
less accurate one). If the arm's point is not inside the target when the submovement ends, the
operator waits a correction delay and plans a corrective submovement the same way, until inside.

The planner is never told gamma. It learns the **apparent gain** from its hand to the
displayed point (visuomotor gain adaptation; Krakauer et al. 2000 show that people adapt to a
changed display gain within a few movements): over the late half of each submovement (the
visually controlled homing phase; Woodworth 1899, Elliott et al. 2001), until it ends, is cut
short by the next one or the target is reached, it regresses the seen point's displacement on
its own hand's (proprioception times the device gain) and moves its estimate toward that ratio
(a delta rule with rate ``gain_learning_rate``). Under the linear blend, once the autonomous
reference has arrived, a hand motion moves the seen point by only ``(1 - gamma)`` of what the
device gain promises; while the reference still moves, the ratio comes out larger.

The learned gain ``g`` enters in two places:

* **Corrections** aim the seen error through it (hand step ``e / (g * scale)``): an operator
  that kept the device gain (x3) would undershoot every correction by the fraction gamma and
  home in on small targets slowly, while people speed up there.
* **Timing** is Fitts' law in the space the hand works in: the hand's amplitude over the hand
  tolerance ``W / (g * scale)`` that the gain implies, ``ID = log2(g * scale * |dh| / W + 1)``.
  For a correction that is ``log2(d / W + 1)`` whatever ``g``; for the primary submovement,
  whose hand amplitude is ``d / scale``, it is ``log2(g * d / W + 1)``: under assistance the
  hand's share of the error is smaller, so the primary can be faster for the same accuracy on
  the display (Meyer et al. 1988's optimisation of submovement durations against the
  tolerance the movement must meet). End-point noise is in hand space (SD ``endpoint_sd_s``
  times the hand's mean speed, times the device gain), so the display sees it through the
  true gain.

The primary submovement is aimed through the device gain, not the learned one: the hand moves
by the seen error (target minus the displayed point at the moment of planning) over the
device's scale. Under assistance the robot has already moved the displayed point part of the
way when the primary is planned, so the hand's primary stroke is shorter than the distance to
the target's stick position (known gap: people's hands move faster under assistance, this
operator's barely do; see docs/human_models.md). The estimate starts at 1 (the
device gain) in every trial and is learned from the trial's first movements on; the study
dropped the first movement of each trial and ran a training phase per condition, so most of the
learning happens in movements that are not scored (assumption: no memory across trials).

Calibration fits ``fitts_a_s`` and ``fitts_b_s`` on gamma = 0 movements only. At gamma = 0 the
gain stays 1 and none of the above changes anything. ``endpoint_sd_s`` (0.09 s) was chosen on
gamma = 0 data alone: it makes the simulated within-participant coefficient of variation of the
seven scored movement times per cell (0.20-0.24 over the four rings) match the study's (0.19-0.30,
mean 0.24); 0.05 s gave 0.07-0.19 and 0.1 s 0.29-0.33. The gain rule itself (learning rate,
watched half, motor-space timing, primary aimed through the device gain) is a structural choice
from the literature above, not fitted to the assisted (held-out) trials.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numba import njit

from fittsbench.plugin import (
    BatchHumanModel,
    BatchObservation,
    HumanContext,
    HumanModel,
    Observation,
)

# Columns of the batched form's per-slot floats, its flags and its (4, B, 2) points.
(_A, _B, _REACTION, _CORR_DELAY, _K_NOISE, _MIN_D, _ETA, _T0, _DURATION, _PLAN_AT, _SCALE,
 _HALF_W, _GAIN, _SMALL2) = range(14)  # fmt: skip
_MOVING, _PRIMARY, _WATCHING, _WATCHED, _PLAN = range(5)
_H0, _H1, _SEEN0, _HAND_W0 = range(4)
#: MinJerk.GAIN_RANGE (module constants: the compiled code reads them).
_GAIN_LO, _GAIN_HI = 0.1, 2.0


@njit(cache=True, fastmath=False)
def _learn_row(
    s: int, f: np.ndarray, i: np.ndarray, v: np.ndarray, seen: np.ndarray, hand: np.ndarray
) -> None:  # pragma: no cover - compiled
    """:meth:`MinJerk._learn` for slot ``s``."""
    if not i[s, _WATCHING] or f[s, _ETA] <= 0.0:
        return
    i[s, _WATCHING] = 0
    scale = f[s, _SCALE]
    dhx = scale * (hand[s, 0] - v[_HAND_W0, s, 0])
    dhy = scale * (hand[s, 1] - v[_HAND_W0, s, 1])
    d2 = dhx * dhx + dhy * dhy
    if d2 < f[s, _SMALL2]:
        return
    ratio = ((seen[s, 0] - v[_SEEN0, s, 0]) * dhx + (seen[s, 1] - v[_SEEN0, s, 1]) * dhy) / d2
    ratio = _GAIN_LO if ratio < _GAIN_LO else _GAIN_HI if ratio > _GAIN_HI else ratio
    f[s, _GAIN] += f[s, _ETA] * (ratio - f[s, _GAIN])


@njit(cache=True, fastmath=False)
def _before_plan(
    slots: np.ndarray,
    t_s: np.ndarray,
    activated: np.ndarray,
    seen: np.ndarray,
    hand: np.ndarray,
    f: np.ndarray,
    i: np.ndarray,
    v: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """The first half of :meth:`MinJerk.step` for ``slots``, up to a planning decision: the
    ``_PLAN`` flag where one is due (:meth:`MinJerkBatch._plan` makes it); how many."""
    count = 0
    for k in range(slots.shape[0]):
        s = slots[k]
        t = t_s[s]
        if activated[s]:
            _learn_row(s, f, i, v, seen, hand)
            i[s, _WATCHED] = 1
            f[s, _PLAN_AT] = t + f[s, _REACTION]
            i[s, _PRIMARY] = 1
        if t >= f[s, _PLAN_AT]:
            _learn_row(s, f, i, v, seen, hand)
            i[s, _PLAN] = 1
            count += 1
        else:
            i[s, _PLAN] = 0
    return count


@njit(cache=True, fastmath=False)
def _after_plan(
    slots: np.ndarray,
    t_s: np.ndarray,
    activated: np.ndarray,
    seen: np.ndarray,
    target: np.ndarray,
    hand: np.ndarray,
    f: np.ndarray,
    i: np.ndarray,
    v: np.ndarray,
    watch_from: float,
) -> None:  # pragma: no cover - compiled
    """The rest of :meth:`MinJerk.step` for ``slots``: the submovement's progress."""
    for k in range(slots.shape[0]):
        s = slots[k]
        t = t_s[s]
        half_w = f[s, _HALF_W]
        if i[s, _MOVING]:
            tau = (t - f[s, _T0]) / f[s, _DURATION]
            if tau >= watch_from and not i[s, _WATCHED] and tau < 1.0:
                i[s, _WATCHING] = i[s, _WATCHED] = 1
                v[_SEEN0, s, 0], v[_SEEN0, s, 1] = seen[s, 0], seen[s, 1]
                v[_HAND_W0, s, 0], v[_HAND_W0, s, 1] = hand[s, 0], hand[s, 1]
            if tau >= 1.0:
                hand[s, 0], hand[s, 1] = v[_H1, s, 0], v[_H1, s, 1]
                i[s, _MOVING] = 0
                _learn_row(s, f, i, v, seen, hand)
                ex = target[s, 0] - seen[s, 0]
                ey = target[s, 1] - seen[s, 1]
                if ex * ex + ey * ey >= half_w * half_w:
                    f[s, _PLAN_AT] = t + f[s, _CORR_DELAY]
            else:
                sm = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau)
                h0x, h0y = v[_H0, s, 0], v[_H0, s, 1]
                hand[s, 0] = (v[_H1, s, 0] - h0x) * sm + h0x
                hand[s, 1] = (v[_H1, s, 1] - h0y) * sm + h0y
        elif f[s, _PLAN_AT] == math.inf and not activated[s]:
            ex = target[s, 0] - seen[s, 0]
            ey = target[s, 1] - seen[s, 1]
            if ex * ex + ey * ey >= half_w * half_w:
                f[s, _PLAN_AT] = t + f[s, _CORR_DELAY]


class MinJerkBatch(BatchHumanModel):
    """:class:`MinJerk` for a lock-step batch: the per-step arithmetic of all its slots in two
    compiled calls (:func:`_before_plan`, :func:`_after_plan`), the planning decisions between
    them (a few per movement) in Python with the trial's generator, as :meth:`MinJerk._plan`."""

    def __init__(self, prototype: HumanModel, obs: BatchObservation) -> None:
        super().__init__(prototype, obs)
        B = self.n_slots
        self.f = np.zeros((B, 14))
        self.i = np.zeros((B, 5), dtype=np.int8)
        self.v = np.zeros((4, B, 2))
        self.rngs: list[np.random.Generator | None] = [None] * B

    def reset(self, slot: int, ctx: HumanContext) -> None:
        p = ctx.params
        f = self.f[slot]
        f[_A], f[_B] = p["fitts_a_s"], p["fitts_b_s"]
        f[_REACTION], f[_CORR_DELAY] = p["reaction_s"], p["correction_delay_s"]
        f[_K_NOISE], f[_MIN_D], f[_ETA] = (
            p["endpoint_sd_s"],
            p["min_duration_s"],
            p["gain_learning_rate"],
        )
        f[_T0], f[_DURATION], f[_PLAN_AT] = 0.0, 1.0, math.inf
        f[_SCALE] = ctx.device.scale
        f[_HALF_W] = half_w = 0.5 * ctx.width_m
        f[_GAIN] = 1.0
        f[_SMALL2] = (0.25 * half_w) ** 2  # MinJerk._learn's threshold, its arithmetic
        self.i[slot] = 0
        self.i[slot, _PRIMARY] = 1
        self.v[:, slot] = 0.0
        self.v[_H0, slot] = self.v[_H1, slot] = ctx.hand_start_2d
        self.obs.hand_2d[slot] = ctx.hand_start_2d
        self.rngs[slot] = ctx.rng

    def step(self, slots: np.ndarray, out: np.ndarray) -> Mapping[int, Exception] | None:
        o, f, i, v = self.obs, self.f, self.i, self.v
        if _before_plan(slots, o.t_s, o.activated, o.seen_2d, out, f, i, v):
            for s in slots[i[slots, _PLAN] != 0].tolist():
                self._plan(s, out)
        _after_plan(
            slots, o.t_s, o.activated, o.seen_2d, o.target_2d, out, f, i, v, MinJerk.WATCH_FROM
        )
        return None

    def _plan(self, s: int, hand: np.ndarray) -> None:
        """:meth:`MinJerk._plan` for slot ``s`` (the same arithmetic, Python's math)."""
        o, f, i, v = self.obs, self.f[s], self.i[s], self.v
        err = o.target_2d[s] - o.seen_2d[s]
        corrective = not i[_PRIMARY]
        i[_PRIMARY] = 0
        gain = float(f[_GAIN])
        g = gain if corrective else 1.0
        scale, half_w = float(f[_SCALE]), float(f[_HALF_W])
        hx, hy = float(hand[s, 0]), float(hand[s, 1])
        v[_H0, s, 0], v[_H0, s, 1] = hx, hy
        step_x = float(err[0]) / (scale * g)
        step_y = float(err[1]) / (scale * g)
        hand_dist = math.hypot(step_x, step_y)
        motor_id = math.log2(gain * scale * hand_dist / (2.0 * half_w) + 1.0)
        duration = max(float(f[_A]) + float(f[_B]) * motor_id, float(f[_MIN_D]))
        f[_DURATION] = duration
        sd = float(f[_K_NOISE]) * hand_dist / duration
        rng = self.rngs[s]
        assert rng is not None
        noise = rng.standard_normal(2)
        v[_H1, s, 0] = hx + step_x + sd * noise[0]
        v[_H1, s, 1] = hy + step_y + sd * noise[1]
        f[_T0] = o.t_s[s]
        i[_MOVING] = 1
        i[_WATCHING] = i[_WATCHED] = 0
        f[_PLAN_AT] = math.inf


class MinJerk(HumanModel):
    """Minimum-jerk submovements with Fitts-timed durations and corrective submovements.

    Per-participant parameters (population mean, SD, lower, upper; the calibrated population
    ships in ``human_models/fittsbench_human_models/populations/min_jerk.yaml``):
        fitts_a_s: intercept of the participant's submovement-duration line [s]. Calibrated.
        fitts_b_s: slope of that line [s/bit]; a submovement over a seen distance ``d`` lasts
            ``fitts_a_s + fitts_b_s * log2(d / W + 1)`` (MacKenzie 1992's Shannon form).
            Calibrated.
        reaction_s: delay from a target's activation to the first submovement [s] (a
            predictable sequence: shorter than a choice reaction time).
        correction_delay_s: delay from a submovement's end to a correction [s] (the visual
            processing time of a correction, Keele & Posner 1968: 0.19-0.26 s; Meyer et al.
            1988 fit about 0.1 s of dwell between submovements).
        endpoint_sd_s: end-point SD per unit mean speed of the submovement [s]: the hand's
            SD [m] is ``endpoint_sd_s * |dh| / D`` in each axis, ``|dh|`` the hand amplitude
            (Meyer et al. 1988; Schmidt et al. 1979's impulse variability: end-point spread
            grows with mean speed). Set on gamma = 0 data (see the module docstring).
        min_duration_s: shortest submovement [s].
        gain_learning_rate: rate of the apparent-gain estimate's delta rule [-] (0: never
            learns, 1: the last submovement's ratio alone; visuomotor gain adaptation is fast,
            most of it within a few movements, Krakauer et al. 2000).
    """

    population_defaults = {
        "fitts_a_s": (-0.12, 0.12, -1.0, 2.0),
        "fitts_b_s": (0.34, 0.07, 0.05, 1.5),
        "reaction_s": (0.12, 0.02, 0.0, 0.5),
        "correction_delay_s": (0.12, 0.02, 0.02, 0.5),
        "endpoint_sd_s": (0.09, 0.014, 0.0, 0.5),
        "min_duration_s": (0.15, 0.0, 0.05, 1.0),
        "gain_learning_rate": (0.5, 0.0, 0.0, 1.0),
    }
    population_correlations = {("fitts_a_s", "fitts_b_s"): -0.6}
    batched = MinJerkBatch
    #: The two parameters ``fittsbench calibrate`` fits per participant (intercept, slope).
    calibration_parameters = ("fitts_a_s", "fitts_b_s")
    #: Grid ranges of the calibration [s, s/bit].
    calibration_ranges = {"fitts_a_s": (-0.6, 1.4), "fitts_b_s": (0.05, 0.7)}
    #: Bounds of one observed gain ratio [-] (a clipped hand or a drifting display gives
    #: outliers; an operator does not believe its hand has no effect or reverses).
    GAIN_RANGE = (_GAIN_LO, _GAIN_HI)
    #: Fraction of a submovement's duration after which its effect on the display is watched
    #: (the late, visually controlled homing phase; Woodworth 1899, Elliott et al. 2001).
    WATCH_FROM = 0.5

    def reset(self, ctx: HumanContext) -> None:
        super().reset(ctx)
        p = ctx.params
        self.a = p["fitts_a_s"]
        self.b = p["fitts_b_s"]
        self.reaction = p["reaction_s"]
        self.corr_delay = p["correction_delay_s"]
        self.k_noise = p["endpoint_sd_s"]
        self.min_d = p["min_duration_s"]
        self.eta = p["gain_learning_rate"]
        self.h0 = ctx.hand_start_2d.copy()
        self.h1 = ctx.hand_start_2d.copy()
        self.hand = ctx.hand_start_2d.copy()
        self.t0 = 0.0
        self.duration = 1.0
        self.moving = False
        self.plan_at = math.inf  # time of the next planning decision [s]
        self.scale = ctx.device.scale
        self.half_w = 0.5 * ctx.width_m
        self.gain = 1.0  # learned apparent gain of corrections, relative to the device's [-]
        self.primary = True  # the next submovement is the primary one of a reach
        self.watching = False  # inside the watched (late) part of a submovement
        self.watched = False  # this submovement's window has started (once per submovement)
        self.seen0 = np.zeros(2)  # seen point at the start of the watched window [m]
        self.hand_w0 = np.zeros(2)  # hand at the start of the watched window [m]

    @property
    def apparent_gain(self) -> float:
        """The learned hand-to-display gain, relative to the device gain [-]."""
        return self.gain

    def _plan(self, obs: Observation) -> None:
        err = obs.target_2d - obs.seen_2d
        assert self.ctx is not None
        corrective = not self.primary
        self.primary = False
        # Primary: the seen error through the device's gain (the hand moves by what the
        # display still shows, the robot's progress so far included). Correction: the seen
        # error through the learned gain.
        gain = self.gain if corrective else 1.0
        self.h0[:] = self.hand
        step_x = err[0] / (self.scale * gain)
        step_y = err[1] / (self.scale * gain)
        hand_dist = math.hypot(step_x, step_y)
        # Fitts timing in the space the hand works in: hand amplitude over the hand tolerance
        # W / (gain * scale) that the learned gain implies (at gamma = 0: log2(d / W + 1)).
        motor_id = math.log2(self.gain * self.scale * hand_dist / (2.0 * self.half_w) + 1.0)
        duration = max(self.a + self.b * motor_id, self.min_d)
        self.duration = duration
        # Signal-dependent noise of the hand, per axis SD proportional to its mean speed.
        sd = self.k_noise * hand_dist / duration
        noise = self.ctx.rng.standard_normal(2)
        self.h1[0] = self.hand[0] + step_x + sd * noise[0]
        self.h1[1] = self.hand[1] + step_y + sd * noise[1]
        self.t0 = obs.t_s
        self.moving = True
        self.watching = self.watched = False
        self.plan_at = math.inf

    def _watch(self, obs: Observation) -> None:
        """Start the window of the submovement over which the gain is observed."""
        self.watching = self.watched = True
        self.seen0[:] = obs.seen_2d
        self.hand_w0[:] = self.hand

    def _learn(self, obs: Observation) -> None:
        """Move the gain estimate toward the seen point's displacement over the hand's,
        over the watched window (device gain 1)."""
        if not self.watching or self.eta <= 0.0:
            return
        self.watching = False
        dhx = self.scale * (self.hand[0] - self.hand_w0[0])
        dhy = self.scale * (self.hand[1] - self.hand_w0[1])
        d2 = dhx * dhx + dhy * dhy
        if d2 < (0.25 * self.half_w) ** 2:
            return  # too small a hand motion to judge the gain from
        ratio = (
            (obs.seen_2d[0] - self.seen0[0]) * dhx + (obs.seen_2d[1] - self.seen0[1]) * dhy
        ) / d2
        lo, hi = self.GAIN_RANGE
        ratio = lo if ratio < lo else hi if ratio > hi else ratio
        self.gain += self.eta * (ratio - self.gain)

    def step(self, obs: Observation) -> np.ndarray:
        if obs.activated:
            # The reach ends the watched window: from now on the display also moves toward
            # the next target by itself.
            self._learn(obs)
            self.watched = True
            self.plan_at = obs.t_s + self.reaction
            self.primary = True
        if obs.t_s >= self.plan_at:
            self._learn(obs)  # a submovement cut short by the next one
            self._plan(obs)
        if self.moving:
            tau = (obs.t_s - self.t0) / self.duration
            if tau >= self.WATCH_FROM and not self.watched and tau < 1.0:
                self._watch(obs)
            if tau >= 1.0:
                self.hand[:] = self.h1
                self.moving = False
                self._learn(obs)
                ex = obs.target_2d[0] - obs.seen_2d[0]
                ey = obs.target_2d[1] - obs.seen_2d[1]
                if ex * ex + ey * ey >= self.half_w * self.half_w:
                    self.plan_at = obs.t_s + self.corr_delay
            else:
                s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau)
                h0, h1, hand = self.h0, self.h1, self.hand
                # Scalar arithmetic on the two components: cheaper than NumPy calls here.
                hand[0] = (h1[0] - h0[0]) * s + h0[0]
                hand[1] = (h1[1] - h0[1]) * s + h0[1]
        elif self.plan_at == math.inf and not obs.activated:
            # Resting outside the target (e.g. the display drifted): correct again.
            ex = obs.target_2d[0] - obs.seen_2d[0]
            ey = obs.target_2d[1] - obs.seen_2d[1]
            if ex * ex + ey * ey >= self.half_w * self.half_w:
                self.plan_at = obs.t_s + self.corr_delay
        return self.hand


#: This module's operator (registered as the module's name: fittsbench_human_models).
HUMAN_MODEL = MinJerk
