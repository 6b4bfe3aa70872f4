"""Speed-accuracy operator: intermittent submovements whose speed is chosen for the precision
the operator believes it needs in its own hand space.

It keeps the submovement machinery of :mod:`fittsbench_human_models.intermittent` (superposed
minimum-jerk strokes, signal-dependent end-point noise with a floor, an ex-Gaussian reaction,
log-normal open-loop intervals, a delayed view with an efference copy, a scalar Kalman
estimate ``g`` of the display's gain learnt between correction decisions, and a hand held at
the stick's stop, which the operator feels) and its constants,
which were set on the study's gamma = 0 movements only. What it adds is how a stroke's speed
responds to what the operator has learnt about the display:

* **The trade of time against end-point error in hand space** (Meyer et al. 1988's optimised
  submovements; Harris & Wolpert 1998's signal-dependent noise). A target of width W on the
  display is a target of width W / (scale * g) in the hand's space: where the display moves
  less than the hand (a blend that gives the hand a share ``1 - gamma``, learnt as ``g``), the
  hand's own error matters less, so a stroke may be faster and noisier. A stroke over the
  command distance ``d`` lasts ``max(T(d) * g ** precision_exponent, min_duration_s)`` with
  ``T(d) = primary_time_s * (d / 0.1 m) ** amp_exponent`` the unassisted duration, and its
  end-point SD (along, across and the floor) is multiplied by the speed-up
  ``max(T(d), min_duration_s) / duration`` (the end-point SD of a stroke over a given
  distance grows as its duration shrinks: Meyer et al.'s SD proportional to D / T). At
  ``g = 1`` (no assistance, or nothing learnt yet) it is the intermittent operator's stroke.
  The width itself is not in the duration: at gamma = 0 the width effect comes from the
  number of corrections, as in the intermittent operator (an explicit width term was tried
  there and failed the gamma = 0 skewness bar, see ``docs/human_models.md``).
* **The primary stroke aims in the hand's space**: the hand goes toward the active target's
  stick position under the unassisted mapping (its display position over the device's scale,
  the mapping a participant learns in training) from where its in-flight strokes will leave
  it (its felt position plus the rest of what it has commanded), short by ``undershoot``. The
  display does not enter the primary stroke, so the robot's progress at the moment of the
  decision does not shorten it.
* **Corrections** aim at the predicted display error (delayed view plus efference copy, as the
  intermittent operator) through the learnt gain; when a new target appears and the operator
  launches its primary stroke toward it, the corrections still in flight toward the old target
  are cancelled: each stops within ``cancel_s`` where it is (its remaining amplitude dropped,
  its position kept).
* **Drift-aware corrections**: the predicted display error of a correction includes the
  display's velocity that the operator's own commands do not explain (the two oldest views of
  its delay line, minus the learnt gain times its intended hand velocity), over
  ``drift_horizon_s``: a point seen still moving toward the target is not corrected for.
* The primary stroke's undershoot shrinks with the learnt gain, ``undershoot * g **
  undershoot_exponent`` (a hedge against overshooting that a display moving less than the
  hand makes cheaper).
* The gain's prior SD ``gain_prior_sd`` (how far from the unassisted mapping the operator is
  prepared to find the display) is a parameter, fitted on training data like the others; no
  constant here is computed from the protocol's gamma levels.

It observes only what a participant observes: the displayed point (``Observation.seen_2d``,
seen ``visual_delay_s`` late), the targets and its own hand. It never sees gamma, the robot's
command or the arbiter. Which data set every value, and the cross-validation that tests it, are
in ``docs/human_models.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from fittsbench.plugin import HumanContext, HumanModel, Observation
from fittsbench_human_models.intermittent import (
    REFERENCE_DISTANCE_M,
    Intermittent,
    IntermittentBatch,
    _gain_update,
    _StrokeConstants,
    _wider,
    stroke_row,
)

#: The primary stroke never aims shorter than this fraction of the distance short (a learnt
#: gain above 1 raises the undershoot).
MAX_UNDERSHOOT = 0.9

#: Stroke columns: [t0, duration, intended dx, dy, actual dx, dy, bulge x, y, primary flag].
N_STROKE_COLUMNS = 9


class _Precision(NamedTuple):
    """A participant's constants of the speed-accuracy trade."""

    exponent: float
    cancel_s: float
    undershoot_exponent: float
    drift_s: float

    @classmethod
    def of(cls, p: Mapping[str, float]) -> _Precision:
        return cls(
            float(p.get("precision_exponent", 0.0)),
            float(p.get("cancel_s", 0.1)),
            float(p.get("undershoot_exponent", 0.0)),
            float(p.get("drift_horizon_s", 0.0)),
        )


def _stroke(
    t: float,
    ex: float,
    ey: float,
    dist: float,
    primary: bool,
    gain: float,
    c: _StrokeConstants,
    exponent: float,
    rng: np.random.Generator,
) -> list[float]:
    """A new stroke decided at ``t`` along (``ex``, ``ey``) over the command distance ``dist``
    (three draws): its duration and end-point scatter from the speed-accuracy trade at the
    learnt gain."""
    err = math.hypot(ex, ey)
    ux, uy = ex / err, ey / err
    nominal = max(c.t_ref * (dist / REFERENCE_DISTANCE_M) ** c.exponent, c.min_d)
    duration = max(nominal * gain**exponent, c.min_d)
    return [
        *stroke_row(t, ux, uy, dist, duration, nominal / duration, primary, c, rng),
        float(primary),
    ]


def _min_jerk(tau: float) -> float:
    """The minimum-jerk position profile at phase ``tau`` in [0, 1]."""
    tau2 = tau * tau
    return tau2 * tau * (10.0 - 15.0 * tau + 6.0 * tau2)


def _cancel(stroke: np.ndarray | list[float], t: float, cancel_s: float) -> None:
    """Stop a correction stroke in flight at ``t`` within ``cancel_s``: same start, a duration
    ending at most ``cancel_s`` from now, its amplitude scaled so that its position now is
    kept (a stroke not yet started is emptied)."""
    t0, duration = float(stroke[0]), float(stroke[1])
    elapsed = t - t0
    if elapsed >= duration or duration - elapsed <= cancel_s:
        return
    if elapsed <= 0.0:
        for c in range(2, 8):
            stroke[c] = 0.0
        return
    new = elapsed + cancel_s
    ratio = _min_jerk(elapsed / duration) / _min_jerk(elapsed / new)
    stroke[1] = new
    for c in range(2, 8):
        stroke[c] = float(stroke[c]) * ratio


def _drift(
    seen_then: np.ndarray,
    seen_next: np.ndarray,
    int_then: np.ndarray,
    int_next: np.ndarray,
    kg: float,
    dt: float,
) -> tuple[float, float]:
    """The display's velocity that the operator's own commands do not explain, from the two
    oldest views of its delay line: the seen point's velocity minus the learnt gain times
    the intended hand's velocity [m/s]."""
    return (
        (
            (float(seen_next[0]) - float(seen_then[0]))
            - kg * (float(int_next[0]) - float(int_then[0]))
        )
        / dt,
        (
            (float(seen_next[1]) - float(seen_then[1]))
            - kg * (float(int_next[1]) - float(int_then[1]))
        )
        / dt,
    )


def _plan(
    t: float,
    primary: bool,
    seen: tuple[float, float],
    intended_then: tuple[float, float],
    end: tuple[float, float],
    felt: tuple[float, float],
    intended_now: tuple[float, float],
    target: tuple[float, float],
    gain: float,
    c: _StrokeConstants,
    pr: _Precision,
    rng: np.random.Generator,
    drift: tuple[float, float] = (0.0, 0.0),
) -> list[float] | None:
    """The decision of both forms: a primary stroke toward the target's stick position from the
    hand's predicted end (``felt`` plus what remains of the intended motion, ``end`` minus
    ``intended_now``), or a correction toward the predicted display error (``seen`` plus the
    efference copy since ``intended_then``, through the learnt gain). None when there is
    nothing to correct."""
    scale = c.scale
    if primary:
        ex = target[0] - scale * (felt[0] + end[0] - intended_now[0])
        ey = target[1] - scale * (felt[1] + end[1] - intended_now[1])
        err = math.hypot(ex, ey)
        if err < 1e-6:
            return None
        short = min(c.undershoot * gain**pr.undershoot_exponent, MAX_UNDERSHOOT)
        return _stroke(t, ex, ey, err * (1.0 - short), True, gain, c, pr.exponent, rng)
    kg = scale * gain
    h = pr.drift_s
    ex = target[0] - (seen[0] + kg * (end[0] - intended_then[0]) + h * drift[0])
    ey = target[1] - (seen[1] + kg * (end[1] - intended_then[1]) + h * drift[1])
    err = math.hypot(ex, ey)
    if err < 1e-6:
        return None
    return _stroke(t, ex, ey, err / gain, False, gain, c, pr.exponent, rng)


class SpeedAccuracyBatch(IntermittentBatch):
    """:class:`SpeedAccuracy` for a lock-step batch: the intermittent operator's compiled view
    and superposition, the decisions (a few per movement) in Python through :func:`_plan`, as
    the per-trial form makes them."""

    def __init__(self, prototype: HumanModel, obs: object) -> None:
        super().__init__(prototype, obs)  # type: ignore[arg-type]
        self.strokes = np.zeros((self.n_slots, 4, N_STROKE_COLUMNS))
        self.precision: list[_Precision] = [_Precision(0.0, 0.1, 0.0, 0.0)] * self.n_slots
        self.dt = np.ones(self.n_slots)

    def reset(self, slot: int, ctx: HumanContext) -> None:
        super().reset(slot, ctx)
        self.precision[slot] = _Precision.of(ctx.params)
        self.dt[slot] = ctx.dt_s

    def _decide(self, s: int, t: float, rng: np.random.Generator) -> None:
        from fittsbench_human_models.intermittent import (
            _ANCHOR_VALID,
            _GAIN,
            _GAIN_VAR,
            _IBASE_X,
            _IBASE_Y,
            _N_BUF,
            _N_STROKES,
            _PRIMARY,
            _SLOT,
        )

        f, i, a = self.f[s], self.i[s], self.anchor[s]
        n_buf, slot = int(i[_N_BUF]), int(i[_SLOT])
        oldest = (slot + 1) % n_buf
        sx, sy = (float(x) for x in self.seen_buf[s, oldest])
        ix, iy = (float(x) for x in self.int_buf[s, oldest])
        nx, ny = (float(x) for x in self.int_buf[s, (slot - 1) % n_buf])
        c = self.constants[s]
        pr = self.precision[s]
        primary = bool(i[_PRIMARY])
        gain, gain_var = float(f[_GAIN]), float(f[_GAIN_VAR])
        if i[_ANCHOR_VALID] and gain_var > 0.0:
            cx = c.scale * (ix - float(a[2]))
            cy = c.scale * (iy - float(a[3]))
            mx, my = sx - float(a[0]), sy - float(a[1])
            gain, gain_var = _gain_update(gain, gain_var, mx, my, cx, cy, c.cv, c.floor)
            f[_GAIN], f[_GAIN_VAR] = gain, gain_var
        a[0], a[1], a[2], a[3] = sx, sy, ix, iy
        i[_ANCHOR_VALID] = not primary
        n = int(i[_N_STROKES])
        strokes = self.strokes[s]
        if primary:
            for j in range(n):
                if strokes[j, 8] == 0.0:
                    _cancel(strokes[j], t, pr.cancel_s)
        fx, fy = float(f[_IBASE_X]), float(f[_IBASE_Y])
        for j in range(n):
            fx += float(strokes[j, 2])
            fy += float(strokes[j, 3])
        hand = self.obs.hand_2d[s]
        g = self.obs.target_2d[s]
        drift = (0.0, 0.0)
        if pr.drift_s > 0.0 and n_buf > 1:
            nxt = (oldest + 1) % n_buf
            drift = _drift(
                self.seen_buf[s, oldest],
                self.seen_buf[s, nxt],
                self.int_buf[s, oldest],
                self.int_buf[s, nxt],
                c.scale * gain,
                self.dt[s],
            )
        stroke = _plan(
            t,
            primary,
            (sx, sy),
            (ix, iy),
            (fx, fy),
            (float(hand[0]), float(hand[1])),
            (nx, ny),
            (float(g[0]), float(g[1])),
            gain,
            c,
            pr,
            rng,
            drift,
        )
        if stroke is None:
            return
        if n == self.strokes.shape[1]:
            self.strokes = _wider(self.strokes, 2 * n)
        self.strokes[s, n] = stroke
        i[_N_STROKES] = n + 1
        i[_PRIMARY] = 0


class SpeedAccuracy(Intermittent):
    """Intermittent submovements sped up for the precision the operator believes it needs.

    The intermittent operator's parameters (see :class:`Intermittent`), with these changes:
        precision_exponent: exponent of the learnt gain in a stroke's duration [-] (0: the
            intermittent operator's durations). Fitted on training data.
        gain_prior_sd: prior SD of the operator's estimate of the display's gain [-]. Fitted
            on training data (no default computed from a protocol).
        cancel_s: a correction in flight when the next primary stroke starts stops within
            this time [s].
        undershoot_exponent: the primary stroke aims short by ``undershoot * g **
            undershoot_exponent`` [-]. Fitted on training data.
        drift_horizon_s: a correction's predicted display error includes the display's motion
            not explained by the operator's own commands over this horizon [s]. Fitted on
            training data.

    Population defaults are the intermittent operator's gamma = 0 constants and neutral values
    of the new ones; the calibrated population ships in
    ``human_models/fittsbench_human_models/populations/speed_accuracy.yaml``.
    """

    population_defaults = {
        **Intermittent.population_defaults,
        "gain_prior_sd": (0.5, 0.0, 0.0, 5.0),
        "precision_exponent": (0.3, 0.1, 0.0, 2.0),
        "cancel_s": (0.1, 0.0, 0.02, 1.0),
        "undershoot_exponent": (1.0, 0.0, 0.0, 8.0),
        "drift_horizon_s": (0.15, 0.0, 0.0, 0.4),
    }
    calibration_parameters = ("primary_time_s", "noise_floor_m")
    #: The parameters that set the response to assistance, fitted on assisted training data
    #: (``fittsbench.analysis.protocol``).
    assistance_parameters = (
        "precision_exponent",
        "gain_prior_sd",
        "undershoot_exponent",
        "drift_horizon_s",
    )
    #: Assistance parameters that vary between participants (their population SD is fitted
    #: too, on the spread of the participants' assisted movement times).
    assistance_spread = ("precision_exponent",)
    batched = SpeedAccuracyBatch

    def reset(self, ctx: HumanContext) -> None:
        super().reset(ctx)
        self.precision = _Precision.of(ctx.params)
        self.dt = ctx.dt_s

    def _decide(self, obs: Observation) -> None:
        """Add a stroke (:func:`_plan`); a primary one first cancels the corrections in flight."""
        oldest = (self.slot + 1) % self.n_buf
        seen = self.seen_buf[oldest]
        intended = self.int_buf[oldest]
        now = self.int_buf[(self.slot - 1) % self.n_buf]
        sx, sy = float(seen[0]), float(seen[1])
        ix, iy = float(intended[0]), float(intended[1])
        nx, ny = float(now[0]), float(now[1])
        self._learn_gain(seen, intended)
        if self.primary:
            for s in self.strokes:
                if s[8] == 0.0:
                    _cancel(s, obs.t_s, self.precision.cancel_s)
        fx, fy = self.ibase_x, self.ibase_y
        for s in self.strokes:
            fx += s[2]
            fy += s[3]
        g = obs.target_2d
        drift = (0.0, 0.0)
        if self.precision.drift_s > 0.0 and self.n_buf > 1:
            nxt = (oldest + 1) % self.n_buf
            drift = _drift(
                self.seen_buf[oldest],
                self.seen_buf[nxt],
                self.int_buf[oldest],
                self.int_buf[nxt],
                self.scale * self.gain,
                self.dt,
            )
        stroke = _plan(
            obs.t_s,
            self.primary,
            (sx, sy),
            (ix, iy),
            (fx, fy),
            (float(self.hand[0]), float(self.hand[1])),
            (nx, ny),
            (float(g[0]), float(g[1])),
            self.gain,
            self.stroke_constants,
            self.precision,
            self.rng,
            drift,
        )
        if stroke is None:
            return
        self.strokes.append(stroke)
        self.primary = False


#: This module's operator (registered as the module's name: fittsbench_human_models).
HUMAN_MODEL = SpeedAccuracy
