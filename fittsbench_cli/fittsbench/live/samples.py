"""A trial's input samples and the stick reconstructed between them.

A browser delivers a device's readings at its own pace (a mouse's pointer events at 30 to 1000
Hz, a gamepad polled once per display frame), each with the time the device was read (the
event's ``timeStamp`` on the page's clock). The control loop runs at 500 Hz. Holding the latest
reading until the next arrives turns every sample into a step (a 30 Hz mouse moved the stick
in 33 ms jumps); instead the loop reconstructs the stick **between** samples, by linear
interpolation at the page time ``tau = now - lag``.

``lag`` (server clock minus page clock of the reconstructed instant) must be long enough that
the sample after ``tau`` has already arrived: for sample *i* that means at least its arrival
time minus the page time of sample *i - 1*. The track keeps the largest such need over the last
:data:`WINDOW_S` plus :data:`MARGIN_S` as its target, and the trial thread moves ``lag``
toward it by at most :data:`SLEW` of each control period, so the reconstruction clock runs
between 0.98 and 1.02 of real time and speeds are never scaled by more than 2 %; while the
stick rests (the samples up to the new instant all hold one position) a longer lag drops to
its target at once, as nothing that moved is skipped. The first
trial starts with :data:`INITIAL_DELAY_S` on top of the transport time; later trials start with
the delay the previous one ended with. A sample that arrives after the reconstruction passed
the sample before it (the stick held there, waiting for it) is counted (``late_samples``);
the position then catches up.

A mouse at rest sends nothing: a gap longer than :data:`IDLE_S` is rest, so the last position
is held until one sample interval before the next sample (the interval measured last).

Every sample, as received, is kept (:meth:`SampleTrack.table`) and stored beside the trial
(``timing/trial-N.samples.parquet``).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

#: How far back the lag target looks [s].
WINDOW_S = 2.0
#: Added to the largest need [s] (the page's clock is read to 0.1 ms, timers jitter).
MARGIN_S = 0.004
#: Largest change of the lag per control period, as a fraction of the period.
SLEW = 0.02
#: Interpolation delay of a session's first trial, on top of the transport time [s].
INITIAL_DELAY_S = 0.05
#: Upper bound of the lag target above the transport time [s].
MAX_DELAY_S = 0.25
#: A gap between samples longer than this [s] is rest.
IDLE_S = 0.1


class SampleTrack:
    """One trial's samples (written by the server's thread) and their reconstruction (read by
    the trial's thread).

    Each sample is one tuple appended to a list (``t_page_s, x, y, t_recv, seq, virtual,
    late``), an atomic hand-over between the two threads without a lock.

    Args:
        initial_delay_s: the interpolation delay to start with, on top of the transport time.
    """

    def __init__(self, initial_delay_s: float = INITIAL_DELAY_S) -> None:
        self.samples: list[tuple[float, float, float, float, int, bool, bool]] = []
        self.initial_delay_s = initial_delay_s
        self.offset_min = math.inf  # smallest (receive - page) time seen: the transport [s]
        self.target = math.nan  # lag target [s] (from the second sample on)
        self.late = 0  # samples that arrived after their instant was reconstructed
        self.lag = math.nan  # the lag in force (the trial thread's) [s]
        self._interval = 1.0 / 60.0
        self._window: deque[tuple[float, float]] = deque()  # (t_recv, need), needs decreasing
        self._k = 0  # the reconstruction's cursor: samples[k] is at or before tau

    # --- the server's thread -----------------------------------------------------------------

    def put(self, seq: int, t_page_ms: float, x: float, y: float, t_recv: float) -> None:
        """One sample as it arrives (page time [ms], stick position [m], receive time [s])."""
        t = t_page_ms * 1e-3
        samples = self.samples
        if samples and t <= samples[-1][0]:  # same instant (or the clock went back)
            last = samples[-1]
            samples[-1] = (last[0], x, y, t_recv, seq, False, last[6])
            return
        self.offset_min = min(self.offset_min, t_recv - t)
        if not samples:  # no interval yet to learn from
            samples.append((t, x, y, t_recv, seq, False, False))
            return
        prev = samples[-1]
        gap = t - prev[0]
        if gap > IDLE_S:  # rest: the device stood still until one interval before
            samples.append((t - self._interval, prev[1], prev[2], t_recv, -1, True, False))
        else:
            self._interval = gap
        need = t_recv - samples[-1][0]
        late = math.isfinite(self.lag) and need > self.lag  # the stick had to hold for it
        self.late += late
        samples.append((t, x, y, t_recv, seq, False, late))
        window = self._window
        while window and window[-1][1] <= need:
            window.pop()
        window.append((t_recv, need))
        while window[0][0] < t_recv - WINDOW_S:
            window.popleft()
        need_max = min(window[0][1], self.offset_min + MAX_DELAY_S)
        self.target = need_max + MARGIN_S

    # --- the trial's thread ------------------------------------------------------------------

    def at(self, now: float, dt_s: float) -> tuple[float, float, int, float, float] | None:
        """The stick at server time ``now`` (the control step's own instant):
        ``(x, y, seq, t_recv, tau_page_s)`` of the reconstruction (``seq`` and ``t_recv`` of
        the newest sample it used), or None before the first sample. Moves the lag toward its
        target first (call once per step)."""
        samples = self.samples
        n = len(samples)
        if n == 0:
            return None
        lag = self.lag
        if not math.isfinite(lag):
            lag = self.offset_min + self.initial_delay_s
        target = self.target
        if math.isfinite(target):
            step = SLEW * dt_s
            if lag - target > step:  # over a rest the lag may drop at once: no motion skipped
                lag = min(now - self._rest_until(now - lag, now - target, n), lag - step)
            else:
                lag += min(step, target - lag)
        self.lag = lag
        tau = now - lag
        k = self._k
        while k + 1 < n and samples[k + 1][0] <= tau:
            k += 1
        self._k = k
        a = samples[k]
        if k + 1 >= n or tau <= a[0]:
            return a[1], a[2], a[4], a[3], tau
        b = samples[k + 1]
        w = (tau - a[0]) / (b[0] - a[0])
        return a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2]), b[4], b[3], tau

    def _rest_until(self, tau_old: float, tau_new: float, n: int) -> float:
        """The latest page time up to ``tau_new`` the reconstruction can move to from
        ``tau_old`` without skipping motion: the stick stands still in between."""
        samples, k = self.samples, self._k
        p = samples[k][1:3]
        j = k + 1
        while j < n and samples[j][0] <= tau_new and samples[j][1:3] == p:
            j += 1
        if j < n and samples[j][1:3] != p:  # the stick moves from samples[j - 1] on
            return max(tau_old, min(tau_new, samples[j - 1][0]))
        return tau_new

    @property
    def delay_s(self) -> float:
        """The interpolation delay in force: the lag beyond the transport time [s]."""
        return self.lag - self.offset_min if math.isfinite(self.lag) else math.nan

    def table(self, t0: float) -> dict[str, np.ndarray]:
        """The samples as received (without the inserted rest points): number, page time [ms],
        receive time [s after ``t0``], stick position [m], late (the stick held for it)."""
        rows = [s for s in self.samples if not s[5]]
        return {
            "seq": np.array([s[4] for s in rows], dtype=np.int64),
            "t_page_ms": np.array([s[0] * 1e3 for s in rows]),
            "t_recv_s": np.array([s[3] - t0 for s in rows]),
            "x_m": np.array([s[1] for s in rows]),
            "y_m": np.array([s[2] for s in rows]),
            "late": np.array([s[6] for s in rows], dtype=bool),
        }
