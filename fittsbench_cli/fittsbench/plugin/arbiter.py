"""The arbiter interface: how the human's and the robot's commands become the robot's command."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from fittsbench.plugin.geometry import RingGeometry
from fittsbench.plugin.kinematics import IKSettings, Kinematics, hand_down_rotation


@dataclass
class ArbiterContext:
    """What an arbiter learns once per trial.

    Attributes:
        gamma: autonomy level of the condition, in [0, 1].
        ring: the ring's geometry (targets, plane, width).
        targets_world: (n_targets, 3) target centres in the robot base frame [m].
        kinematics: kinematics of the TCP (Jacobians, forward kinematics; see :class:`Kinematics`).
        dt_s: control period [s].
        q_lower, q_upper: joint position limits [rad]; v_max: joint speed limits [rad/s].
        rng: the trial's random generator (for stochastic arbiters; deterministic per seed).
        q_start: joint posture at the start of the trial [rad].
        autonomy_profile: profile of the robot's autonomous reference (``"cosine"`` or
            ``"linear"``, see :class:`fittsbench.plugin.AutonomousReference`), for arbiters that
            plan their own reference toward a goal they infer; its duration is
            ``ring.reference_duration_s``.
        ik: the scenario's IK settings (damping, orientation weight, posture gain, tolerance),
            for arbiters that solve IK themselves and must agree with fittsbench's IK.
        R_des: hand orientation the IK holds (base frame rotation matrix).
    """

    gamma: float
    ring: RingGeometry
    targets_world: np.ndarray
    kinematics: Kinematics
    dt_s: float
    q_lower: np.ndarray
    q_upper: np.ndarray
    v_max: np.ndarray
    rng: np.random.Generator
    q_start: np.ndarray
    autonomy_profile: str = "cosine"
    ik: IKSettings = field(default_factory=IKSettings)
    R_des: np.ndarray = field(default_factory=hand_down_rotation)


@dataclass(slots=True)
class StepState:
    """What an arbiter sees every control step. Filled in place by the trial loop: read it,
    never keep references to its arrays across steps.

    Attributes:
        t_s: trial time [s].
        u_h: human command, base frame [m] (ring origin + scaled stick offset).
        u_r: robot's autonomous command toward the active target, base frame [m].
        q, dq: measured joint positions [rad] and velocities [rad/s].
        q_ref: last joint reference sent to the servos [rad].
        tcp: measured TCP position, base frame [m].
        active: index (into ``targets_world``) of the active target. Arbiters that infer the
            goal must not read it (``policy_blend`` does not, unless told ``goal_known``).
        previous: index of the target reached last.
        start_u: the blended command when the active target activated, base frame [m].
        activated: True in the first step after a target activated (the operator sees the new
            target light up; which one it is, is ``active``).
    """

    t_s: float = 0.0
    u_h: np.ndarray = field(default_factory=lambda: np.zeros(3))
    u_r: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q: np.ndarray = field(default_factory=lambda: np.zeros(7))
    dq: np.ndarray = field(default_factory=lambda: np.zeros(7))
    q_ref: np.ndarray = field(default_factory=lambda: np.zeros(7))
    tcp: np.ndarray = field(default_factory=lambda: np.zeros(3))
    active: int = 0
    previous: int = 0
    start_u: np.ndarray = field(default_factory=lambda: np.zeros(3))
    activated: bool = False


class Arbiter(ABC):
    """Base of every arbitration scheme.

    A subclass sets ``output`` to ``"tcp"`` (``command`` returns a TCP reference in the base
    frame [m], which fittsbench turns into joint targets with its IK) or ``"joints"``
    (``command`` returns joint position targets [rad]; the arbiter solves IK itself), validates
    its parameters in ``__init__`` and implements ``command``. It may also give a batched form
    (``batched``, see :mod:`fittsbench.plugin.batch`).
    """

    output: ClassVar[Literal["tcp", "joints"]] = "tcp"
    #: Parameters a scenario may set, with their defaults (documented by each subclass).
    defaults: ClassVar[dict[str, Any]] = {}
    #: The batched form, a :class:`fittsbench.plugin.batch.BatchArbiter` subclass that runs all
    #: the trials of a lock-step batch in one call; None (the default): the batch wraps this
    #: per-trial form (:class:`fittsbench.plugin.batch.PerTrialArbiters`).
    batched: ClassVar[type[Any] | None] = None

    #: Set on a class that declares ``batched``: the per-trial methods its form stands for.
    _batched_methods: ClassVar[dict[str, Any]]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        # A class that declares a batched form keeps the per-trial methods it stands for: a
        # subclass overriding them, or a method replaced later, is then called per trial.
        if "batched" in cls.__dict__:
            cls._batched_methods = {n: getattr(cls, n) for n in ("reset", "command", "weight")}

    def __init__(self, **params: Any) -> None:
        unknown = sorted(set(params) - set(self.defaults))
        if unknown:
            valid = ", ".join(sorted(self.defaults)) or "none"
            raise ValueError(f"unknown parameter(s) {', '.join(unknown)}; valid: {valid}")
        self.params = {**self.defaults, **params}
        self.ctx: ArbiterContext | None = None

    def reset(self, ctx: ArbiterContext) -> None:
        """Start a trial. Subclasses that keep state extend this (and call ``super``)."""
        self.ctx = ctx

    @abstractmethod
    def command(self, state: StepState) -> np.ndarray:
        """The robot's command for this step (see ``output``)."""

    def weight(self) -> float:
        """The robot's share of the command in the last step (logged; gamma for a blend)."""
        return self.ctx.gamma if self.ctx is not None else 0.0

    @staticmethod
    def blend(alpha: float, u_r: np.ndarray, u_h: np.ndarray, out: np.ndarray) -> np.ndarray:
        """``out = alpha * u_r + (1 - alpha) * u_h``: alpha 0 gives ``u_h`` exactly, 1 ``u_r``."""
        beta = 1.0 - alpha
        # Scalar arithmetic on the three components: cheaper than NumPy calls at this size.
        out[0] = alpha * u_r[0] + beta * u_h[0]
        out[1] = alpha * u_r[1] + beta * u_h[1]
        out[2] = alpha * u_r[2] + beta * u_h[2]
        return out

    @staticmethod
    def check_range(name: str, value: float, lo: float, hi: float) -> float:
        """Validate a numeric parameter, naming it, its value and the valid range."""
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"`{name}` must be a number in [{lo}, {hi}], got {value!r}") from None
        if not lo <= v <= hi:
            raise ValueError(f"`{name}` must be in the range [{lo}, {hi}], got {v}")
        return v
