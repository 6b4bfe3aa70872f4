"""Intermittent submovement operator: delayed vision, superposed minimum-jerk submovements.

A model of how people home in on a target through a stick and a display, built from three
well-documented mechanisms:

* **Submovements** (Woodworth 1899; Meyer et al. 1988): the hand moves in discrete
  minimum-jerk strokes (Flash & Hogan 1985); a stroke over a command distance ``d`` lasts
  ``primary_time_s * (d / 0.1 m) ** amp_exponent`` (at least ``min_duration_s``): a longer
  stroke is faster on average, as ballistic movements are (Gan & Hoffmann 1988's square-root
  law has exponent 0.5). Strokes overlap and add (Flash & Henis 1991): a correction starts
  before the previous stroke has ended, once it is ``overlap_from`` of the way through.
* **Signal-dependent noise** (Harris & Wolpert 1998; Schmidt et al. 1979): a stroke's end point
  scatters with an SD of ``endpoint_cv`` times its amplitude along the stroke and
  ``across_ratio`` times that across it, plus an amplitude-independent floor
  ``noise_floor_m`` (command space); the primary stroke aims short by ``undershoot`` (people
  undershoot rather than overshoot, Elliott et al. 2001), and its path bulges sideways by a
  random ``curvature`` fraction of its length.
* **Intermittent, delayed visual control** (Gawthrop et al. 2011; Miall et al. 1993): the
  operator sees the display ``visual_delay_s`` late; it predicts where its strokes will leave
  the displayed point from that delayed view plus an efference copy of what it has commanded
  since (a Smith predictor at the device's gain), and decides at intermittent moments, the
  open-loop intervals being log-normal (median ``interval_s``, log-SD ``interval_sigma``),
  whether to add a correction toward the target. A new target is answered after an
  ex-Gaussian reaction time (``reaction_s`` plus an exponential tail of mean
  ``reaction_tail_s``; Luce 1986), which gives movement times their right tail.
* **Learning the display's gain** (Kalman 1960 applied to a forward model, as in Wolpert et al.
  1995; visuomotor gain adaptation, Krakauer et al. 2000): the operator does not assume that
  the display follows its hand one to one. Between two correction decisions it compares how far
  the displayed point moved (delayed view) with how far it commanded its hand (efference copy),
  and updates its estimate of the gain with a scalar Kalman filter: prior mean 1 (the
  unassisted mapping), prior SD ``gain_prior_sd``, measurement noise its own motor noise over
  that distance (the same ``endpoint_cv`` and ``noise_floor_m`` that scatter its strokes). The
  estimate persists across the movements of a trial and scales the corrections and the
  Smith predictor; the primary stroke, aimed through the device's scale, and the interval it
  spans are left out of the estimate. ``gain_prior_sd`` 0 switches the learning off.
* **The stick's stop**: the hand moves a physical stick whose workspace is
  ``device.workspace_m`` each way. A stroke that would carry the hand past it leaves the hand
  at the stop, and the operator feels that: its efference copy (the intended hand) loses the
  motion the stop blocked, so the gain it learns is the display's, not the stop's. Without the
  stop, corrections at a low display gain ran the hand far outside the stick, the hand stayed
  "beyond" it for tens of seconds and trials timed out (``scenarios/benchmark.yaml``).

It never sees gamma, the robot's command or the arbiter: only the displayed point, the
targets and its own hand. Every stroke is aimed at the *predicted display error* (the delayed
view plus the efference copy): the primary stroke moves the hand by that error over the
device's scale, short by ``undershoot`` (so under assistance, where the robot has already moved
the displayed point when the primary is decided, the hand's primary is shorter than the
distance to the target's stick position); corrections move it by that error through the gain
it has learnt (see above), and last as long as their hand distance asks, whatever precision
the display needs (the gap the ``speed_accuracy`` operator closes; see docs/human_models.md).

Every constant was set on the study's gamma = 0 movements only (times of all 24 participants,
kinematics of the raw logs of participants 1-4), except ``gain_prior_sd``, set from the
protocol's design; the two parameters ``primary_time_s`` (speed, per participant) and
``noise_floor_m`` (accuracy) are calibrated on the gamma = 0 movement times by ``fittsbench
calibrate``. The gain learning was added after the held-out cells had shown its absence to
fail. See ``docs/human_models.md`` for which data set each value and when the held-out cells
were read.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
from numba import njit

from fittsbench.plugin import (
    BatchHumanModel,
    BatchObservation,
    HumanContext,
    HumanModel,
    Observation,
)

#: Reference command distance of ``primary_time_s`` [m].
REFERENCE_DISTANCE_M = 0.1

#: Prior SD of the learnt gain: the root mean square of (gain - 1) over the display gains
#: of the study's protocol (1, 0.6 and 0.2, each met in the training phase), i.e. how far
#: from the unassisted mapping a trained operator has known the display to be. Set from the
#: protocol's design, not from any outcome.
GAIN_PRIOR_SD = math.sqrt(((1.0 - 1.0) ** 2 + (1.0 - 0.6) ** 2 + (1.0 - 0.2) ** 2) / 3.0)

#: The learnt gain is kept within these bounds (a numerical guard: a display that moves
#: backwards or more than three times the hand is outside what the operator believes).
GAIN_BOUNDS = (0.05, 3.0)


class _StrokeConstants(NamedTuple):
    """A participant's constants of a new stroke (:func:`_stroke`)."""

    undershoot: float
    t_ref: float
    exponent: float
    min_d: float
    cv: float
    floor: float
    across: float
    curvature: float
    scale: float

    @classmethod
    def of(cls, p: Mapping[str, float], scale: float) -> _StrokeConstants:
        """From a participant's parameters (missing ones 0) and the device gain."""

        def get(name: str) -> float:
            return float(p.get(name, 0.0))

        return cls(
            undershoot=get("undershoot"),
            t_ref=get("primary_time_s"),
            exponent=get("amp_exponent"),
            min_d=get("min_duration_s"),
            cv=get("endpoint_cv"),
            floor=get("noise_floor_m"),
            across=get("across_ratio"),
            curvature=get("curvature"),
            scale=scale,
        )


def at_stop(x: float, w: float) -> float:
    """``x`` held within the stick's workspace [-w, w] (the hand meets the stick's stop)."""
    return w if x > w else -w if x < -w else x


def fold(
    base: float, ibase: float, d: float, di: float, w: float
) -> tuple[float, float, float, float]:
    """A finished stroke folded into the hand's base (its displacement ``d``) and the intended
    hand's (``di``): the hand is held at the stick's stop [-w, w], and the intended hand loses
    what the stop blocked (the operator feels the stop; its efference copy counts only the
    motion that happened). Returns the new bases and the displacements they took (``d`` and
    ``di`` themselves when the hand stays inside, so the sums are those of an unbounded
    hand; :func:`_fold` is the compiled form)."""
    new = base + d
    if new > w or new < -w:
        held = w if new > w else -w
        di_held = di - (new - held)
        return held, ibase + di_held, held - base, di_held
    return new, ibase + di, d, di


def _stroke(
    t: float,
    ex: float,
    ey: float,
    err: float,
    primary: bool,
    gain: float,
    c: _StrokeConstants,
    rng: np.random.Generator,
) -> list[float]:
    """A new stroke decided at ``t`` toward the predicted error (``ex``, ``ey``, its length
    ``err``): [t0, duration, intended dx, dy, actual dx, dy, bulge x, y] (three draws)."""
    ux, uy = ex / err, ey / err
    # Command-space distance [m]: the primary commands the predicted display error through
    # the device's scale, short by the undershoot; a correction commands it through the
    # learnt gain.
    dist = err * (1.0 - c.undershoot) if primary else err / gain
    duration = max(c.t_ref * (dist / REFERENCE_DISTANCE_M) ** c.exponent, c.min_d)
    return stroke_row(t, ux, uy, dist, duration, 1.0, primary, c, rng)


def stroke_row(
    t: float,
    ux: float,
    uy: float,
    dist: float,
    duration: float,
    noise_scale: float,
    primary: bool,
    c: _StrokeConstants,
    rng: np.random.Generator,
) -> list[float]:
    """A stroke decided at ``t`` along the unit direction (``ux``, ``uy``) over the command
    distance ``dist`` lasting ``duration``, its end-point SDs times ``noise_scale`` (three
    draws): [t0, duration, intended dx, dy, actual dx, dy, bulge x, y]."""
    n = rng.standard_normal(3)
    sd_along = noise_scale * math.hypot(c.cv * dist, c.floor)
    sd_across = noise_scale * math.hypot(c.across * c.cv * dist, c.floor)
    along = (dist + sd_along * n[0]) / c.scale
    across = sd_across * n[1] / c.scale
    bulge = c.curvature * dist * n[2] / c.scale if primary else 0.0
    d = dist / c.scale
    return [
        t,
        duration,
        ux * d,
        uy * d,
        ux * along - uy * across,
        uy * along + ux * across,
        -uy * bulge,
        ux * bulge,
    ]


def _gain_update(
    gain: float,
    gain_var: float,
    mx: float,
    my: float,
    cx: float,
    cy: float,
    cv: float,
    floor: float,
) -> tuple[float, float]:
    """The scalar Kalman update of the learnt gain and its variance from a commanded
    displacement (``cx``, ``cy``, command space) and the displayed point's (``mx``, ``my``):
    the measurement is the seen displacement along the commanded one, its noise the
    operator's own motor noise over that distance. Unchanged for a displacement below 1 nm."""
    d = math.hypot(cx, cy)
    if d <= 1e-9:
        return gain, gain_var
    m = (mx * cx + my * cy) / d
    noise_var = (cv * d) ** 2 + floor**2
    k = gain_var * d / (d * d * gain_var + noise_var)
    g = gain + k * (m - d * gain)
    return min(max(g, GAIN_BOUNDS[0]), GAIN_BOUNDS[1]), gain_var * (1.0 - k * d)


# The batched form's per-slot floats, integers and stroke columns.
# (A new stroke's constants are the slot's _StrokeConstants.)
(_REACTION, _REACTION_TAIL, _INTERVAL, _INTERVAL_SIGMA, _INTERVAL_TAIL, _OVERLAP, _BASE_X,
 _BASE_Y, _IBASE_X, _IBASE_Y, _DECIDE_AT, _GAIN, _GAIN_VAR) = range(13)  # fmt: skip
_N_BUF, _SLOT, _N_STROKES, _PRIMARY, _ANCHOR_VALID, _DUE = range(6)


@njit(cache=True, fastmath=False)
def _view(
    slots: np.ndarray,
    t_s: np.ndarray,
    seen: np.ndarray,
    activated: np.ndarray,
    f: np.ndarray,
    i: np.ndarray,
    seen_buf: np.ndarray,
    strokes: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """The start of :meth:`Intermittent.step` for ``slots``: the seen point into the delay
    buffer; the ``_DUE`` flag where the step has a decision to consider (an activation, or a
    decision time passed with the operator ready, :meth:`Intermittent._ready`); how many."""
    count = 0
    for k in range(slots.shape[0]):
        s = slots[k]
        b = i[s, _SLOT] + 1
        if b == i[s, _N_BUF]:
            b = 0
        i[s, _SLOT] = b
        seen_buf[s, b, 0] = seen[s, 0]
        seen_buf[s, b, 1] = seen[s, 1]
        t = t_s[s]
        due = activated[s]
        if not due and t >= f[s, _DECIDE_AT]:
            due = True
            if not i[s, _PRIMARY]:
                overlap = f[s, _OVERLAP]
                for j in range(i[s, _N_STROKES]):
                    if (t - strokes[s, j, 0]) < overlap * strokes[s, j, 1]:
                        due = False
                        break
        i[s, _DUE] = 1 if due else 0
        if due:
            count += 1
    return count


@njit(cache=True, fastmath=False)
def _strokes(
    slots: np.ndarray,
    t_s: np.ndarray,
    f: np.ndarray,
    i: np.ndarray,
    strokes: np.ndarray,
    int_buf: np.ndarray,
    hand: np.ndarray,
    workspace: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """The end of :meth:`Intermittent.step` for ``slots``: the live strokes superposed (the
    finished ones folded into the base, in order, held at the stick's stop), the hand and the
    intended hand held within the workspace, the intended hand into its buffer."""
    for k in range(slots.shape[0]):
        s = slots[k]
        t = t_s[s]
        w = workspace[s]
        hx, hy = f[s, _BASE_X], f[s, _BASE_Y]
        ix, iy = f[s, _IBASE_X], f[s, _IBASE_Y]
        n = i[s, _N_STROKES]
        live = 0
        for j in range(n):
            st = strokes[s, j]
            tau = (t - st[0]) / st[1]
            if tau >= 1.0:
                dx, dix = _fold(f, s, _BASE_X, _IBASE_X, st[4], st[2], w)
                dy, diy = _fold(f, s, _BASE_Y, _IBASE_Y, st[5], st[3], w)
                hx += dx
                hy += dy
                ix += dix
                iy += diy
                continue
            if live != j:
                for c in range(strokes.shape[2]):
                    strokes[s, live, c] = st[c]
            live += 1
            if tau > 0.0:
                tau2 = tau * tau
                m = tau2 * tau * (10.0 - 15.0 * tau + 6.0 * tau2)
                one = 1.0 - tau
                bell = 16.0 * tau2 * one * one
                hx += st[4] * m + st[6] * bell
                hy += st[5] * m + st[7] * bell
                ix += st[2] * m
                iy += st[3] * m
        i[s, _N_STROKES] = live
        b = i[s, _SLOT]
        hx_held = w if hx > w else -w if hx < -w else hx
        hy_held = w if hy > w else -w if hy < -w else hy
        if hx_held != hx:
            ix -= hx - hx_held
        if hy_held != hy:
            iy -= hy - hy_held
        int_buf[s, b, 0] = ix
        int_buf[s, b, 1] = iy
        hand[s, 0] = hx_held
        hand[s, 1] = hy_held


@njit(cache=True, fastmath=False, inline="always")
def _fold(
    f: np.ndarray, s: int, col: int, icol: int, d: float, di: float, w: float
) -> tuple[float, float]:  # pragma: no cover - compiled
    """:func:`fold` on slot ``s``'s bases ``f[s, col]`` (hand) and ``f[s, icol]`` (intended)."""
    old = f[s, col]
    new = old + d
    if new > w or new < -w:
        held = w if new > w else -w
        di = di - (new - held)
        d = held - old
        new = held
    f[s, col] = new
    f[s, icol] += di
    return d, di


class IntermittentBatch(BatchHumanModel):
    """:class:`Intermittent` for a lock-step batch: the delay buffers and the strokes'
    superposition of all its slots in two compiled calls (:func:`_view`, :func:`_strokes`),
    the decisions between them (a few per movement) in Python with each trial's generator, as
    :meth:`Intermittent._decide` makes them (the same arithmetic, Python's math)."""

    def __init__(self, prototype: HumanModel, obs: BatchObservation) -> None:
        super().__init__(prototype, obs)
        B = self.n_slots
        self.f = np.zeros((B, 13))
        self.i = np.zeros((B, 6), dtype=np.int64)
        self.seen_buf = np.zeros((B, 1, 2))
        self.int_buf = np.zeros((B, 1, 2))
        self.strokes = np.zeros((B, 4, 8))
        self.anchor = np.zeros((B, 4))  # seen x, y, intended x, y at the last decision
        self.rngs: list[np.random.Generator | None] = [None] * B
        self.constants: list[_StrokeConstants] = [_StrokeConstants.of({}, 1.0)] * B
        self.workspace = np.full(B, math.inf)  # the stick's half-width [m]

    def reset(self, slot: int, ctx: HumanContext) -> None:
        p = ctx.params
        f = self.f[slot]
        for col, name in (
            (_REACTION, "reaction_s"),
            (_REACTION_TAIL, "reaction_tail_s"),
            (_INTERVAL, "interval_s"),
            (_INTERVAL_SIGMA, "interval_sigma"),
            (_INTERVAL_TAIL, "interval_tail_s"),
            (_OVERLAP, "overlap_from"),
        ):
            f[col] = p[name]
        scale = ctx.device.scale
        n = max(int(round(p["visual_delay_s"] / ctx.dt_s)), 0) + 1
        if n > self.seen_buf.shape[1]:
            self.seen_buf = _wider(self.seen_buf, n)
            self.int_buf = _wider(self.int_buf, n)
        self.seen_buf[slot, :n] = ctx.hand_start_2d * scale
        self.int_buf[slot, :n] = ctx.hand_start_2d
        hand = ctx.hand_start_2d.copy()
        self.obs.hand_2d[slot] = hand
        f[_BASE_X] = f[_IBASE_X] = float(hand[0])
        f[_BASE_Y] = f[_IBASE_Y] = float(hand[1])
        f[_DECIDE_AT] = math.inf
        f[_GAIN] = 1.0
        f[_GAIN_VAR] = p["gain_prior_sd"] ** 2
        self.i[slot] = 0
        self.i[slot, _N_BUF] = n
        self.anchor[slot] = 0.0
        self.rngs[slot] = ctx.rng
        self.constants[slot] = _StrokeConstants.of(p, scale)
        self.workspace[slot] = ctx.device.workspace_m

    def step(self, slots: np.ndarray, out: np.ndarray) -> Mapping[int, Exception] | None:
        o, f, i = self.obs, self.f, self.i
        if _view(slots, o.t_s, o.seen_2d, o.activated, f, i, self.seen_buf, self.strokes):
            for s in slots[i[slots, _DUE] != 0].tolist():
                self._consider(s)
        _strokes(slots, o.t_s, f, i, self.strokes, self.int_buf, out, self.workspace)
        return None

    def _consider(self, s: int) -> None:
        """The middle of :meth:`Intermittent.step` for slot ``s``: an activation's reaction
        time, and a decision when one is due."""
        o, f, i = self.obs, self.f[s], self.i[s]
        rng = self.rngs[s]
        assert rng is not None
        t = float(o.t_s[s])
        if o.activated[s]:
            i[_PRIMARY] = 1
            f[_DECIDE_AT] = (
                t + float(f[_REACTION]) + float(f[_REACTION_TAIL]) * rng.standard_exponential()
            )
        if t >= f[_DECIDE_AT] and self._ready(s, t):
            self._decide(s, t, rng)
            dt = float(f[_INTERVAL]) * math.exp(float(f[_INTERVAL_SIGMA]) * rng.standard_normal())
            tail = float(f[_INTERVAL_TAIL])
            if tail > 0.0:
                dt += tail * rng.standard_exponential()
            f[_DECIDE_AT] = t + dt

    def _ready(self, s: int, t: float) -> bool:
        """:meth:`Intermittent._ready` for slot ``s``."""
        if self.i[s, _PRIMARY]:
            return True
        overlap = float(self.f[s, _OVERLAP])
        for j in range(int(self.i[s, _N_STROKES])):
            st = self.strokes[s, j]
            if (t - float(st[0])) < overlap * float(st[1]):
                return False
        return True

    def _decide(self, s: int, t: float, rng: np.random.Generator) -> None:
        """:meth:`Intermittent._decide` (with ``_learn_gain``) for slot ``s``."""
        f, i, a = self.f[s], self.i[s], self.anchor[s]
        oldest = (int(i[_SLOT]) + 1) % int(i[_N_BUF])
        sx, sy = (float(x) for x in self.seen_buf[s, oldest])
        ix, iy = (float(x) for x in self.int_buf[s, oldest])
        c = self.constants[s]
        scale = c.scale
        primary = bool(i[_PRIMARY])
        gain, gain_var = float(f[_GAIN]), float(f[_GAIN_VAR])
        # _learn_gain
        if i[_ANCHOR_VALID] and gain_var > 0.0:
            cx = scale * (ix - float(a[2]))
            cy = scale * (iy - float(a[3]))
            mx, my = sx - float(a[0]), sy - float(a[1])
            gain, gain_var = _gain_update(gain, gain_var, mx, my, cx, cy, c.cv, c.floor)
            f[_GAIN], f[_GAIN_VAR] = gain, gain_var
        a[0], a[1], a[2], a[3] = sx, sy, ix, iy
        i[_ANCHOR_VALID] = not primary
        # the stroke
        fx, fy = float(f[_IBASE_X]), float(f[_IBASE_Y])
        n = int(i[_N_STROKES])
        for j in range(n):
            fx += float(self.strokes[s, j, 2])
            fy += float(self.strokes[s, j, 3])
        g = self.obs.target_2d[s]
        kg = scale * gain
        ex = float(g[0]) - (sx + kg * (fx - ix))
        ey = float(g[1]) - (sy + kg * (fy - iy))
        err = math.hypot(ex, ey)
        if err < 1e-6:
            return
        stroke = _stroke(t, ex, ey, err, primary, gain, c, rng)
        if n == self.strokes.shape[1]:
            self.strokes = _wider(self.strokes, 2 * n)
        self.strokes[s, n] = stroke
        i[_N_STROKES] = n + 1
        i[_PRIMARY] = 0


def _wider(a: np.ndarray, n: int) -> np.ndarray:
    """``a`` (B, m, ...) with room for ``n`` >= m entries along its second axis (kept)."""
    out = np.zeros((a.shape[0], n, *a.shape[2:]), dtype=a.dtype)
    out[:, : a.shape[1]] = a
    return out


class Intermittent(HumanModel):
    """Intermittent control with superposed minimum-jerk submovements and delayed vision.

    Per-participant parameters (population mean, SD, lower, upper; the calibrated population
    ships in ``human_models/fittsbench_human_models/populations/intermittent.yaml``):
        primary_time_s: duration of a stroke over 0.1 m of command [s]. Calibrated.
        endpoint_cv: end-point SD along a stroke per unit of its amplitude [-].
        reaction_s: Gaussian part of the reaction to a new target [s].
        reaction_tail_s: mean of the exponential part of that reaction time [s].
        interval_s: median open-loop interval between two decisions [s].
        interval_sigma: log-SD of that interval [-].
        interval_tail_s: mean of an exponential part added to each interval [s] (0: none).
        overlap_from: a correction may start once the last stroke is this far through [-].
        undershoot: the primary stroke aims short by this fraction of the distance [-].
        across_ratio: end-point SD across a stroke over the SD along it [-].
        noise_floor_m: amplitude-independent end-point SD, command space [m]. Calibrated.
        amp_exponent: exponent of a stroke's duration in its distance [-].
        min_duration_s: shortest stroke [s].
        curvature: SD of the primary stroke's sideways bulge per unit of its length [-].
        visual_delay_s: delay of the operator's view of the display [s].
        gain_prior_sd: prior SD of the operator's estimate of the display's gain [-] (0: no
            learning, the gain is taken as 1).
    """

    population_defaults = {
        "primary_time_s": (0.69, 0.15, 0.2, 2.5),
        "endpoint_cv": (0.130, 0.0, 0.0, 0.6),
        "reaction_s": (0.182, 0.0, 0.0, 1.0),
        "reaction_tail_s": (0.101, 0.0, 0.0, 2.0),
        "interval_s": (0.236, 0.0, 0.02, 2.0),
        "interval_sigma": (0.026, 0.0, 0.0, 2.0),
        "interval_tail_s": (0.063, 0.0, 0.0, 2.0),
        "overlap_from": (0.899, 0.0, 0.0, 1.0),
        "undershoot": (0.350, 0.0, 0.0, 0.9),
        "across_ratio": (0.740, 0.0, 0.0, 5.0),
        "noise_floor_m": (0.008, 0.0, 0.0, 0.05),
        "amp_exponent": (0.673, 0.0, 0.0, 1.5),
        "min_duration_s": (0.202, 0.0, 0.02, 2.0),
        "curvature": (0.030, 0.0, 0.0, 1.0),
        "visual_delay_s": (0.10, 0.0, 0.0, 0.5),
        "gain_prior_sd": (GAIN_PRIOR_SD, 0.0, 0.0, 5.0),
    }
    #: The two parameters ``fittsbench calibrate`` fits: the strokes' speed (mostly the
    #: amplitude effect) and their accuracy floor (mostly the width effect).
    calibration_parameters = ("primary_time_s", "noise_floor_m")
    batched = IntermittentBatch

    def reset(self, ctx: HumanContext) -> None:
        super().reset(ctx)
        p = ctx.params
        self.reaction = p["reaction_s"]
        self.reaction_tail = p["reaction_tail_s"]
        self.interval = p["interval_s"]
        self.interval_sigma = p["interval_sigma"]
        self.interval_tail = p["interval_tail_s"]
        self.overlap = p["overlap_from"]
        self.scale = ctx.device.scale
        self.rng = ctx.rng
        self.workspace = ctx.device.workspace_m
        self.stroke_constants = _StrokeConstants.of(p, self.scale)
        # Delayed view: ring buffers of the seen point and of the intended hand, one slot per
        # control step of the delay (plus the current one).
        n = max(int(round(p["visual_delay_s"] / ctx.dt_s)), 0) + 1
        self.n_buf = n
        self.seen_buf = np.empty((n, 2))
        self.seen_buf[:] = ctx.hand_start_2d * self.scale
        self.int_buf = np.empty((n, 2))
        self.int_buf[:] = ctx.hand_start_2d
        self.slot = 0
        self.hand = ctx.hand_start_2d.copy()
        # Finished strokes folded into a base (actual and intended); live strokes as lists:
        # [t0, duration, intended dx, dy, actual dx, dy, bulge x, y].
        self.base_x, self.base_y = float(self.hand[0]), float(self.hand[1])
        self.ibase_x, self.ibase_y = self.base_x, self.base_y
        self.strokes: list[list[float]] = []
        self.decide_at = math.inf
        self.primary: bool = False
        # Learnt gain (scalar Kalman filter) and the view at the last correction decision.
        self.gain = 1.0
        self.gain_var = p["gain_prior_sd"] ** 2
        self.anchor_seen = np.zeros(2)
        self.anchor_int = np.zeros(2)
        self.anchor_valid = False

    def _learn_gain(self, seen: np.ndarray, intended: np.ndarray) -> None:
        """Update the learnt gain from the display's motion since the last correction decision.

        The measurement is the seen displacement along the commanded one; the model is
        ``seen = gain * commanded + noise`` with the operator's own motor noise over that
        distance as the noise SD.
        """
        if self.anchor_valid and self.gain_var > 0.0:
            cx = self.scale * (intended[0] - self.anchor_int[0])
            cy = self.scale * (intended[1] - self.anchor_int[1])
            mx, my = seen[0] - self.anchor_seen[0], seen[1] - self.anchor_seen[1]
            c = self.stroke_constants
            self.gain, self.gain_var = _gain_update(
                self.gain, self.gain_var, mx, my, cx, cy, c.cv, c.floor
            )
        self.anchor_seen[:] = seen
        self.anchor_int[:] = intended
        # The interval after a primary decision spans the primary stroke: not learnt from.
        self.anchor_valid = not self.primary

    def _decide(self, obs: Observation) -> None:
        """Add a stroke toward the target from the predicted end of the live strokes."""
        oldest = (self.slot + 1) % self.n_buf
        seen = self.seen_buf[oldest]
        intended = self.int_buf[oldest]
        self._learn_gain(seen, intended)
        fx, fy = self.ibase_x, self.ibase_y
        for s in self.strokes:
            fx += s[2]
            fy += s[3]
        g = obs.target_2d
        k = self.scale * self.gain
        ex = g[0] - (seen[0] + k * (fx - intended[0]))
        ey = g[1] - (seen[1] + k * (fy - intended[1]))
        err = math.hypot(ex, ey)
        if err < 1e-6:
            return
        self.strokes.append(
            _stroke(obs.t_s, ex, ey, err, self.primary, self.gain, self.stroke_constants, self.rng)
        )
        self.primary = False

    def _interval(self) -> float:
        """The next open-loop interval: log-normal, plus an exponential tail when set [s]."""
        dt = self.interval * math.exp(self.interval_sigma * self.rng.standard_normal())
        if self.interval_tail > 0.0:
            dt += self.interval_tail * self.rng.standard_exponential()
        return dt

    def _ready(self, t: float) -> bool:
        """A decision may add a stroke once every live stroke is far enough through."""
        if self.primary:
            return True
        for s in self.strokes:
            if (t - s[0]) < self.overlap * s[1]:
                return False
        return True

    def step(self, obs: Observation) -> np.ndarray:
        t = obs.t_s
        slot = self.slot + 1
        if slot == self.n_buf:
            slot = 0
        self.slot = slot
        seen = obs.seen_2d
        buf = self.seen_buf[slot]
        buf[0] = seen[0]
        buf[1] = seen[1]
        if obs.activated:
            self.primary = True
            self.decide_at = (
                t + self.reaction + self.reaction_tail * self.rng.standard_exponential()
            )
        if t >= self.decide_at and self._ready(t):
            self._decide(obs)
            self.decide_at = t + self._interval()
        hx, hy = self.base_x, self.base_y
        ix, iy = self.ibase_x, self.ibase_y
        if self.strokes:
            live = []
            for s in self.strokes:
                tau = (t - s[0]) / s[1]
                if tau >= 1.0:
                    w = self.workspace
                    self.base_x, self.ibase_x, dx, dix = fold(
                        self.base_x, self.ibase_x, s[4], s[2], w
                    )
                    self.base_y, self.ibase_y, dy, diy = fold(
                        self.base_y, self.ibase_y, s[5], s[3], w
                    )
                    hx += dx
                    hy += dy
                    ix += dix
                    iy += diy
                    continue
                live.append(s)
                if tau > 0.0:
                    tau2 = tau * tau
                    m = tau2 * tau * (10.0 - 15.0 * tau + 6.0 * tau2)  # minimum jerk
                    one = 1.0 - tau
                    bell = 16.0 * tau2 * one * one
                    hx += s[4] * m + s[6] * bell
                    hy += s[5] * m + s[7] * bell
                    ix += s[2] * m
                    iy += s[3] * m
            if len(live) != len(self.strokes):
                self.strokes = live
        # The hand is held at the stick's stop, the intended hand loses what the stop blocks.
        w = self.workspace
        hx_held, hy_held = at_stop(hx, w), at_stop(hy, w)
        if hx_held != hx:
            ix -= hx - hx_held
        if hy_held != hy:
            iy -= hy - hy_held
        ib = self.int_buf[slot]
        ib[0] = ix
        ib[1] = iy
        hand = self.hand
        hand[0] = hx_held
        hand[1] = hy_held
        return hand


#: This module's operator (registered as the module's name: fittsbench_human_models).
HUMAN_MODEL = Intermittent
