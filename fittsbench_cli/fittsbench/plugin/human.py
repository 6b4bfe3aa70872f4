"""The synthetic-operator interface and the input device it works through."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np


@dataclass
class InputDevice:
    """The haptic stick: the hand moves in the stick's plane, its position scaled to a command.

    Attributes:
        scale: command metres per stick metre (the study: 3).
        workspace_m: half-width of the usable stick workspace in each axis [m].
    """

    scale: float = 3.0
    workspace_m: float = 0.05

    def command(self, hand_2d: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Ring-plane command offset [m] for a stick position [m] (clipped to the workspace)."""
        w, k = self.workspace_m, self.scale
        x, y = float(hand_2d[0]), float(hand_2d[1])
        out[0] = k * (w if x > w else -w if x < -w else x)
        out[1] = k * (w if y > w else -w if y < -w else y)
        return out


@dataclass
class HumanContext:
    """What an operator knows at the start of a trial.

    Attributes:
        params: this participant's parameters (drawn from the population).
        targets_2d: (n, 2) target centres, ring-plane offsets [m]; order: visiting sequence.
        width_m: target diameter [m].
        device: the input device.
        dt_s: control period [s].
        rng: the trial's random generator.
        hand_start_2d: stick position at the start [m].
    """

    params: dict[str, float]
    targets_2d: np.ndarray
    order: tuple[int, ...]
    width_m: float
    device: InputDevice
    dt_s: float
    rng: np.random.Generator
    hand_start_2d: np.ndarray


@dataclass(slots=True)
class Observation:
    """What the operator perceives each control step (ring-plane offsets [m]).

    Attributes:
        t_s: trial time [s].
        seen_2d: the arm's point on the display (blended command or TCP, per scenario).
        target_2d: the active target's centre.
        active: index of the active target; activated: it became active this step.
        hand_2d: the operator's own stick position (proprioception) [m].
    """

    t_s: float = 0.0
    seen_2d: np.ndarray = field(default_factory=lambda: np.zeros(2))
    target_2d: np.ndarray = field(default_factory=lambda: np.zeros(2))
    active: int = 0
    activated: bool = False
    hand_2d: np.ndarray = field(default_factory=lambda: np.zeros(2))


class HumanModel(ABC):
    """Base of every synthetic operator.

    A subclass declares ``population_defaults`` (per-parameter mean and SD of the population,
    in the parameter's unit) and implements ``step``, which returns the stick position [m]. The
    operator is never told gamma: it only sees ``Observation.seen_2d`` move.
    """

    #: name -> (mean, sd, lower bound, upper bound) of the population distribution.
    population_defaults: ClassVar[dict[str, tuple[float, float, float, float]]] = {}
    #: Correlations between parameters: (name_a, name_b) -> rho.
    population_correlations: ClassVar[dict[tuple[str, str], float]] = {}
    #: The batched form, a :class:`fittsbench.plugin.batch.BatchHumanModel` subclass that steps
    #: all the trials of a lock-step batch in one call; None (the default): called per trial.
    batched: ClassVar[type[Any] | None] = None

    #: Set on a class that declares ``batched``: the per-trial methods its form stands for.
    _batched_methods: ClassVar[dict[str, Any]]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        # A class that declares a batched form keeps the per-trial methods it stands for: a
        # subclass overriding them, or a method replaced later, is then called per trial.
        if "batched" in cls.__dict__:
            cls._batched_methods = {n: getattr(cls, n) for n in ("reset", "step")}

    def __init__(self, **options: Any) -> None:
        if options:
            raise ValueError(f"unknown option(s) {', '.join(sorted(options))}; valid: none")
        self.ctx: HumanContext | None = None

    @classmethod
    def sample_population(
        cls,
        n: int,
        rng: np.random.Generator,
        overrides: dict[str, Any] | None = None,
        method: str = "random",
    ) -> list[dict[str, float]]:
        """Draw ``n`` participants' parameters: a multivariate normal (means, SDs, correlations)
        truncated to each parameter's bounds by clipping.

        ``overrides`` maps a parameter to a number (fixes its mean, SD 0) or to a mapping with
        ``mean``/``sd``/``lower``/``upper``; ``correlations`` maps ``"a,b"`` to rho.
        ``method`` ``random`` draws independently; ``stratified`` gives each participant one
        of ``n`` equal-probability strata of every standard-normal score (a Latin hypercube,
        in random order) before the correlations are applied, so the cohort's means and SDs
        vary far less from seed to seed.
        """
        spec = {k: list(v) for k, v in cls.population_defaults.items()}
        corr_over: dict[tuple[str, str], float] = dict(cls.population_correlations)
        for key, val in (overrides or {}).items():
            if key == "correlations":
                for pair, rho in dict(val).items():
                    a, b = _pair(str(pair), spec)
                    corr_over[(a, b)] = float(rho)
                continue
            if key not in spec:
                raise ValueError(
                    f"unknown population parameter {key!r}; valid: {', '.join(sorted(spec))}"
                )
            if isinstance(val, dict):
                for j, field_name in enumerate(("mean", "sd", "lower", "upper")):
                    if field_name in val:
                        spec[key][j] = float(val[field_name])
            else:
                spec[key][0], spec[key][1] = float(val), 0.0
        names = list(spec)
        mean = np.array([spec[k][0] for k in names])
        sd = np.array([spec[k][1] for k in names])
        corr = np.eye(len(names))
        for (a, b), rho in corr_over.items():
            if a in spec and b in spec:
                i, j = names.index(a), names.index(b)
                corr[i, j] = corr[j, i] = rho
        _check_distribution(spec, names, corr)
        cov = corr * np.outer(sd, sd)
        if method == "random":
            draws = rng.multivariate_normal(mean, cov, size=n, method="eigh")
        elif method == "stratified":
            draws = mean + _latin_normal(n, len(names), rng) @ _root(corr).T * sd
        else:
            raise ValueError(f"sampling {method!r} is not valid; valid: random, stratified")
        lo = np.array([spec[k][2] for k in names])
        hi = np.array([spec[k][3] for k in names])
        draws = np.clip(draws, lo, hi)
        return [{k: float(row[i]) for i, k in enumerate(names)} for row in draws]

    def reset(self, ctx: HumanContext) -> None:
        """Start a trial. Subclasses extend this (and call ``super``)."""
        self.ctx = ctx

    @abstractmethod
    def step(self, obs: Observation) -> np.ndarray:
        """The stick position [m] for this control step (may be a reused buffer)."""


def _pair(pair: str, spec: dict[str, list[float]]) -> tuple[str, str]:
    """A ``"a,b"`` correlation key as two known, distinct parameter names."""
    names = [s.strip() for s in pair.split(",")]
    if len(names) != 2 or names[0] == names[1]:
        raise ValueError(f"correlation {pair!r} is not a pair; valid: 'a,b', two parameters")
    unknown = [n for n in names if n not in spec]
    if unknown:
        raise ValueError(
            f"correlation {pair!r} names unknown parameter(s) {', '.join(unknown)}; "
            f"valid: {', '.join(sorted(spec))}"
        )
    return names[0], names[1]


def _check_distribution(spec: dict[str, list[float]], names: list[str], corr: np.ndarray) -> None:
    """Refuse a merged population no draw can honour: a non-finite number, a negative SD,
    bounds out of order, a correlation outside [-1, 1] or a matrix that is not positive
    definite (a matrix of impossible correlations would be sampled silently otherwise)."""
    for name in names:
        mean, sd, lower, upper = spec[name]
        if not all(np.isfinite([mean, sd])) or sd < 0:
            raise ValueError(f"{name}: mean {mean}, sd {sd}; valid: finite, sd >= 0")
        if not lower <= upper:
            raise ValueError(f"{name}: lower {lower} is above upper {upper}; valid: lower <= upper")
    outside = np.abs(corr) > 1.0
    if outside.any():
        i, j = (int(k) for k in np.argwhere(outside)[0])
        raise ValueError(
            f"correlation {names[i]},{names[j]}: {corr[i, j]} is outside [-1, 1]; valid: [-1, 1]"
        )
    try:
        np.linalg.cholesky(corr)
    except np.linalg.LinAlgError:
        low = float(np.linalg.eigvalsh(corr).min())
        raise ValueError(
            f"the correlations are not positive definite (smallest eigenvalue {low:.3g}); "
            "valid: correlations a population can have (e.g. a,b and b,c strongly positive "
            "with a,c strongly negative is impossible)"
        ) from None


def _latin_normal(n: int, dims: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` x ``dims`` standard-normal scores, one per equal-probability stratum in each
    column, strata in random order and a uniform position within each."""
    from scipy.special import ndtri

    u = (np.argsort(rng.random((dims, n)), axis=1).T + rng.random((n, dims))) / n
    return ndtri(u)


def _root(corr: np.ndarray) -> np.ndarray:
    """A matrix root ``L`` with ``L @ L.T == corr`` (eigen-decomposition: semi-definite ok)."""
    w, v = np.linalg.eigh(corr)
    return v * np.sqrt(np.clip(w, 0.0, None))
