"""Closed-loop visual-feedback operator: delayed vision, a forward model, a second-order limb.

The operator acts continuously on what it sees of the arm (``Observation.seen_2d``: the
blended command or the TCP, per scenario), never on gamma:

1. **Vision with a delay** ``visual_delay_s`` (about 0.1-0.2 s; Miall et al. 1993, Keele &
   Posner 1968): the operator sees the arm's point as it was ``visual_delay_s`` ago. A newly
   activated target is acted on after ``reaction_s``.
2. **A forward model of its own device** (an efference copy, the Smith predictor of Miall et
   al. 1993): the delayed view is advanced by the operator's own stick motion over the delay,
   times the **apparent gain** it has learned (below), and fused (weight ``visual_weight``)
   with where its hand alone would put the point through the device's mapping
   (proprioception times ``InputDevice.scale``). It knows nothing of the robot: when autonomy
   moves the arm, the error it perceives shrinks faster than its own hand explains.
3. **A speed-accuracy policy** (the differential form of Fitts' law; Crossman & Goodeve 1963):
   the intended stick speed is ``(|e| + margin_w * W / g) / (tau_s * scale)`` toward the
   predicted error ``e``, ``g`` the apparent gain. At ``g = 1`` the time from amplitude ``A``
   down to ``W / 2`` is ``tau_s * ln((A / W + margin_w) / (0.5 + margin_w))``: a logarithmic
   speed-accuracy trade-off whose slope is set by ``tau_s`` and curvature (intercept) by
   ``margin_w``.
4. **A second-order limb**: the intended stick velocity passes through two first-order lags
   (muscle excitation and activation, ``limb_tau_s`` each, about 40 ms; Winters & Stark 1985,
   Todorov 2005) and the hand integrates the result.
5. **Signal-dependent motor noise** (Harris & Wolpert 1998; Todorov 2005): the intended
   velocity is perturbed by a coloured (Ornstein-Uhlenbeck, correlation time
   ``noise_corr_s``) noise whose SD is ``motor_noise`` times the intended speed.

**The learned apparent gain** (as in :mod:`human_models.min_jerk`; visuomotor gain adaptation,
Krakauer et al. 2000: people adapt to a changed display gain within a few movements). The
operator is never told gamma. When a target is reached it regresses the seen point's
displacement over the last ``GAIN_WINDOW_S`` (0.2 s) of that reach on its own hand's
(proprioception times the device gain) and moves its estimate ``g`` toward the ratio (a delta
rule, rate ``gain_learning_rate``; one ratio is clipped to ``GAIN_RANGE``). The end of a reach
is its visually controlled homing phase (Woodworth 1899, Elliott et al. 2001), and 0.2 s is
about one visual correction loop (Keele & Posner 1968: 0.19-0.26 s); there the autonomous
reference has mostly stopped (a cosine ease-out), so under the linear blend the ratio is near
``1 - gamma``, larger while the reference still moves. ``g`` starts at 1 (the device gain) in
every trial (assumption: no memory across trials; the study dropped each trial's first
movement and trained every condition first, so most learning falls in unscored movements).

``g`` enters twice, and both are identities at gamma = 0, where the seen point is the hand
through the device and every ratio is exactly 1:

* **The forward model** advances the delayed view by ``g * scale`` times the hand's motion
  since then: the prediction the operator can make from what it has seen its hand do.
* **The speed policy** is Fitts' law in the space the hand works in (Meyer et al. 1988's
  optimisation of submovement durations against the tolerance the movement must meet): the
  hand's tolerance is ``W / (g * scale)``, so the speed margin, in hand metres, is
  ``margin_w * W / (g * scale)``. The error itself is still nulled through the device's
  mapping (the hand goes where it must be: in a blend of positions, hand at the target's stick
  position and robot arrived put the point on the target, whatever gamma). Under assistance
  the hand homes in faster on the display's smaller share of its error, as people do; an
  operator that kept the device gain would null only ``(1 - gamma)`` of its hand error per
  unit of effort and home in on small targets slowly.

Assumed, not fitted: the gain rule's form, window, clipping and rate (0.5, min_jerk's), the
fusion weight (0.5, equal reliance on vision and proprioception; it has no effect at
gamma = 0, where the forward model is exact), the delay, reaction and limb constants, the
noise level and the top speed (literature values above). Calibration fits ``tau_s`` and
``margin_w`` per participant on gamma = 0 movements only; assisted trials never enter it.
"""

from __future__ import annotations

import math

import numpy as np

from fittsbench.plugin import HumanContext, HumanModel, Observation


class VisualFeedback(HumanModel):
    """Delayed visual feedback through a forward model, a Fitts speed policy and a 2nd-order limb.

    Per-participant parameters (population mean, SD, lower, upper):
        tau_s: time constant of the speed-accuracy policy [s]; the Fitts slope is about
            ``tau_s * ln 2`` per bit. Calibrated.
        margin_w: speed margin in target widths [-] (how fast the point still moves when the
            error is small); sets the intercept and curvature of the MT-ID line. Calibrated.
        visual_delay_s: visual feedback delay [s] (Miall et al. 1993: 0.1-0.2 s).
        reaction_s: time from a target's activation to acting on it [s] (a sequential,
            predictable task: shorter than a choice reaction time).
        limb_tau_s: each of the two limb time constants [s] (Todorov 2005: 0.04 s).
        motor_noise: SD of the velocity noise per unit intended speed [-] (Harris & Wolpert
            1998; van Beers et al. 2004 report 0.1-0.3).
        noise_corr_s: correlation time of the motor noise [s].
        max_speed_mps: the hand's top speed on the stick [m/s].
        visual_weight: weight of the (delayed, forward-modelled) view against the hand's
            proprioceptive prediction in the perceived position [-] (cue combination, van
            Beers et al. 1999; 0.5 assumed). No effect at gamma = 0.
        gain_learning_rate: rate of the apparent-gain estimate's delta rule [-] (0: never
            learns, 1: the last reach's ratio alone; Krakauer et al. 2000). No effect at
            gamma = 0.
    """

    population_defaults = {
        "tau_s": (0.72, 0.2, 0.15, 3.0),
        "margin_w": (1.5, 0.5, 0.0, 10.0),
        "visual_delay_s": (0.12, 0.0, 0.0, 0.4),
        "reaction_s": (0.15, 0.0, 0.0, 0.6),
        "limb_tau_s": (0.04, 0.0, 0.005, 0.2),
        "motor_noise": (0.2, 0.0, 0.0, 1.0),
        "noise_corr_s": (0.1, 0.0, 0.01, 1.0),
        "max_speed_mps": (0.5, 0.0, 0.05, 5.0),
        "visual_weight": (0.5, 0.0, 0.0, 1.0),
        "gain_learning_rate": (0.5, 0.0, 0.0, 1.0),
    }
    population_correlations = {("tau_s", "margin_w"): 0.0}
    #: The two parameters ``fittsbench calibrate`` fits per participant (slope, intercept).
    calibration_parameters = ("tau_s", "margin_w")
    #: Grid ranges of the calibration [unit of each parameter].
    calibration_ranges = {"tau_s": (0.25, 1.6), "margin_w": (0.0, 5.0)}
    #: Bounds of one observed gain ratio [-] (as min_jerk: an operator does not believe its
    #: hand has no effect or reverses, nor that it moves the display more than twice as far).
    GAIN_RANGE = (0.1, 2.0)
    #: Length of the end of a reach over which the gain is observed [s] (about one visual
    #: correction loop, Keele & Posner 1968).
    GAIN_WINDOW_S = 0.2

    def reset(self, ctx: HumanContext) -> None:
        super().reset(ctx)
        p = ctx.params
        dt = ctx.dt_s
        self.dt = dt
        self.tau = max(p["tau_s"], 1e-3)
        self.margin = p["margin_w"] * ctx.width_m
        self.reaction = p["reaction_s"]
        self.a_lag = dt / max(p["limb_tau_s"], dt)
        self.k_noise = p["motor_noise"]
        self.noise_decay = math.exp(-dt / max(p["noise_corr_s"], dt))
        self.noise_gain = math.sqrt(1.0 - self.noise_decay**2)
        self.v_max = p["max_speed_mps"]
        self.w_vis = p["visual_weight"]
        self.scale = ctx.device.scale
        self.rng = ctx.rng
        n_delay = max(0, int(round(p["visual_delay_s"] / dt)))
        n_win = max(1, int(round(self.GAIN_WINDOW_S / dt)))
        # Ring buffers of what was seen and where the hand was, up to ``n_buf - 1`` steps back.
        self.n_delay = n_delay
        self.n_win = n_win
        self.n_buf = max(n_delay, n_win) + 1
        self.seen_buf = np.zeros((self.n_buf, 2))
        self.hand_buf = np.zeros((self.n_buf, 2))
        self.seen_buf[:] = ctx.hand_start_2d * self.scale
        self.hand_buf[:] = ctx.hand_start_2d
        self.i = 0
        self.hand = ctx.hand_start_2d.astype(float).copy()
        self.vel = np.zeros(2)  # hand velocity [m/s]
        self.act = np.zeros(2)  # first lag state [m/s]
        self.noise = np.zeros(2)
        self.goal: np.ndarray | None = None  # the target acted on (ring-plane offset [m])
        self.goal_at = math.inf
        self.pending = np.zeros(2)
        self.eta = p["gain_learning_rate"]
        self.gain = 1.0  # learned apparent hand-to-display gain, relative to the device's [-]
        self.half_w = 0.5 * ctx.width_m

    @property
    def apparent_gain(self) -> float:
        """The learned hand-to-display gain, relative to the device gain [-]."""
        return self.gain

    def _learn(self) -> None:
        """Move the gain estimate toward the seen point's displacement over the hand's (times
        the device gain) over the last ``GAIN_WINDOW_S`` of the reach just completed."""
        if self.eta <= 0.0:
            return
        now = (self.i - 1) % self.n_buf
        then = (self.i - 1 - self.n_win) % self.n_buf
        sb, hb, sc = self.seen_buf, self.hand_buf, self.scale
        dhx = sc * (hb[now, 0] - hb[then, 0])
        dhy = sc * (hb[now, 1] - hb[then, 1])
        d2 = dhx * dhx + dhy * dhy
        if d2 < (0.25 * self.half_w) ** 2:
            return  # too small a hand motion to judge the gain from
        ratio = ((sb[now, 0] - sb[then, 0]) * dhx + (sb[now, 1] - sb[then, 1]) * dhy) / d2
        lo, hi = self.GAIN_RANGE
        ratio = lo if ratio < lo else hi if ratio > hi else ratio
        self.gain += self.eta * (ratio - self.gain)

    def step(self, obs: Observation) -> np.ndarray:
        dt = self.dt
        # Store this step's view and hand; read the ones ``delay`` ago.
        j = self.i % self.n_buf
        self.seen_buf[j] = obs.seen_2d
        self.hand_buf[j] = self.hand
        self.i += 1
        old = (self.i - 1 - self.n_delay) % self.n_buf
        seen_d = self.seen_buf[old]
        hand_d = self.hand_buf[old]
        if obs.activated:
            if self.goal is not None:
                self._learn()
            self.pending[:] = obs.target_2d
            self.goal_at = obs.t_s + self.reaction
        if obs.t_s >= self.goal_at:
            self.goal = self.pending.copy()
            self.goal_at = math.inf
        vx = vy = 0.0
        if self.goal is not None:
            # Forward model: delayed view advanced by the own stick motion since then through
            # the learned gain, fused with where the own hand alone would put the point
            # through the device's mapping (proprioception x device gain).
            w = self.w_vis
            sc = self.scale
            gs = self.gain * sc
            px = w * (seen_d[0] + gs * (self.hand[0] - hand_d[0])) + (1.0 - w) * sc * self.hand[0]
            py = w * (seen_d[1] + gs * (self.hand[1] - hand_d[1])) + (1.0 - w) * sc * self.hand[1]
            ex = self.goal[0] - px
            ey = self.goal[1] - py
            dist = math.hypot(ex, ey)
            if dist > 1e-9:
                # Fitts in hand space: the hand tolerance is W / (gain * scale).
                speed = (dist + self.margin / self.gain) / (self.tau * sc)  # stick [m/s]
                if speed > self.v_max:
                    speed = self.v_max
                vx = speed * ex / dist
                vy = speed * ey / dist
                # Signal-dependent, temporally correlated motor noise.
                n = self.noise
                n *= self.noise_decay
                n += self.noise_gain * self.rng.standard_normal(2)
                vx += self.k_noise * speed * n[0]
                vy += self.k_noise * speed * n[1]
        a = self.a_lag
        self.act[0] += a * (vx - self.act[0])
        self.act[1] += a * (vy - self.act[1])
        self.vel[0] += a * (self.act[0] - self.vel[0])
        self.vel[1] += a * (self.act[1] - self.vel[1])
        self.hand[0] += self.vel[0] * dt
        self.hand[1] += self.vel[1] * dt
        return self.hand


#: This module's operator (registered as the module's name: fittsbench_human_models).
HUMAN_MODEL = VisualFeedback
