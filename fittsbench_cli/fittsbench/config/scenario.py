"""Scenario schema: the YAML file, parsed once at the boundary into typed, validated models.

Every key is documented here (the scenario reference in ``docs/scenario.md`` is generated from
these models). Lengths are in metres, times in seconds, rates in hertz, angles in degrees.
"""

from __future__ import annotations

import hashlib
import json
import math
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from fittsbench.core.errors import ScenarioError, shorten
from fittsbench.core.fitts import GAMMA_DECIMALS
from fittsbench.core.names import (
    MAX_NAME_LENGTH,
    label_problem,
    quoted,
    scenario_name_problem,
    slug,
)
from fittsbench.core.yamlsafe import MAX_BYTES, load_yaml
from fittsbench.plugin.kinematics import IKSettings

#: The shipped scenarios: YAML files in the package's ``scenarios`` folder (in the source tree a
#: link to the repository's top-level ``scenarios/``, in a wheel a copy of its files).
SHIPPED_DIR = Path(str(resources.files("fittsbench"))) / "scenarios"


class _Strict(BaseModel):
    # Infinity and NaN have no meaning in any scenario number (and a manifest could not store
    # them): refused everywhere.
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class RobotSpec(_Strict):
    """The simulated arm."""

    model: str = Field(
        "fr3",
        description="`fr3` for the Franka Research 3 shipped by the `franky-sim` wheel, or a path "
        "to another MJCF file (relative paths are resolved against the scenario file).",
    )
    tcp_site: str = Field("tcp", description="Name of the MJCF site used as the controlled point.")
    tcp_offset_m: float = Field(
        0.1034,
        ge=0.0,
        le=0.5,
        description="For `fr3`: distance of the TCP from the hand flange along its z axis [m].",
    )
    timestep_s: float = Field(0.002, ge=1e-5, le=0.01, description="MuJoCo integration step [s].")
    gravity_compensation: bool = Field(True, description="Compensate gravity on the arm links.")


class RingPlacement(_Strict):
    """Where the ring of targets lies, in the robot base frame."""

    origin_m: tuple[float, float, float] = Field(
        (0.5059, 0.0, 0.4346), description="Ring centre in the robot base frame [m]."
    )
    plane: Literal["yz", "xz", "xy"] = Field(
        "yz",
        description="Base-frame plane of the ring; the first axis is the ring's horizontal axis, "
        "the second its vertical axis (target 0 lies on the vertical axis).",
    )


class Ring(_Strict):
    """One ring of targets: by (radius, width), or by width and index of difficulty."""

    radius_m: float | None = Field(None, ge=1e-4, le=10.0, description="Ring radius R [m].")
    width_m: float = Field(..., ge=1e-4, le=10.0, description="Target diameter W [m].")
    id_bits: float | None = Field(
        None,
        gt=0.0,
        le=20.0,
        description="Index of difficulty; with `width_m`, sets the radius.",
    )
    reference_duration_s: float | None = Field(
        None,
        gt=0.0,
        le=600.0,
        description="Duration of the robot's autonomous reference for this ring [s]; "
        "defaults to `autonomy.duration_s`.",
    )

    @model_validator(mode="after")
    def _radius_or_id(self) -> Ring:
        if (self.radius_m is None) == (self.id_bits is None):
            raise ValueError("give exactly one of `radius_m` or `id_bits` with `width_m`")
        return self


class TaskSpec(_Strict):
    """The ring task: targets, visiting order, reach rule, time-out."""

    n_targets: int = Field(9, ge=3, le=99, description="Targets on the ring.")
    step: int = Field(
        5,
        ge=1,
        description="Index step between consecutive targets (5 of 9 gives 0, 5, 1, 6, ... as the "
        "study's software ran; must be coprime with `n_targets`).",
    )
    order: list[int] | None = Field(
        None, description="Explicit visiting order (overrides `step`); must start at 0."
    )
    rings: list[Ring] = Field(..., min_length=1, description="Rings to run.")
    reach_rule: Literal["command", "end_effector"] = Field(
        "command",
        description="`command`: the blended command point must enter the target (the study); "
        "`end_effector`: the simulated TCP must.",
    )
    trial_timeout_s: float = Field(
        60.0, gt=0.0, le=3600.0, description="A trial longer than this fails [s]."
    )
    first_movement: Literal["exclude", "include"] = Field(
        "exclude",
        description="Whether scoring drops the first movement of each trial (the study's text) or "
        "keeps all movements (the study's published `average_mt`).",
    )

    @field_validator("order")
    @classmethod
    def _order_starts_at_zero(cls, v: list[int] | None) -> list[int] | None:
        if v is not None and (len(v) < 2 or v[0] != 0 or len(set(v)) != len(v)):
            raise ValueError("must list distinct target indices starting with 0")
        if v is not None and min(v) < 0:
            raise ValueError(f"order holds a negative index ({min(v)}); valid: 0 .. n_targets - 1")
        return v

    @model_validator(mode="after")
    def _check_order(self) -> TaskSpec:
        if self.order is None and math.gcd(self.step, self.n_targets) != 1:
            raise ValueError(
                f"step {self.step} is not coprime with n_targets {self.n_targets}: "
                "the sequence would not visit every target"
            )
        if self.order is not None and max(self.order) >= self.n_targets:
            raise ValueError(f"order holds an index >= n_targets ({self.n_targets})")
        return self

    def visiting_order(self) -> list[int]:
        """Target indices in the order they are visited."""
        if self.order is not None:
            return list(self.order)
        return [(k * self.step) % self.n_targets for k in range(self.n_targets)]


class AutonomyErrors(_Strict):
    """Imperfect autonomy: the robot's autonomous command goes astray (drawn per trial from the
    seed, participant and condition, so every arbiter meets the same errors)."""

    wrong_goal_probability: float = Field(
        0.0,
        ge=0.0,
        le=1.0,
        description="Probability, per movement, that the robot first heads for a wrong target "
        "(a random one other than the active and the previous target).",
    )
    wrong_goal_duration_s: float = Field(
        0.4,
        gt=0.0,
        le=10.0,
        description="How long it heads for the wrong target before it turns to its goal, its "
        "reference starting afresh from where it is [s].",
    )
    bias_m: tuple[float, float] = Field(
        (0.0, 0.0),
        description="Constant offset of the robot's command in the ring plane (horizontal, "
        "vertical) [m].",
    )
    noise_m: float = Field(
        0.0,
        ge=0.0,
        le=0.1,
        description="Standard deviation of a smooth random offset of the robot's command, per "
        "ring-plane axis [m] (first-order low-pass noise).",
    )
    noise_time_constant_s: float = Field(
        0.2,
        gt=0.0,
        le=10.0,
        description="Time constant of that noise [s].",
    )

    @property
    def active(self) -> bool:
        """Whether any error is switched on."""
        return (
            self.wrong_goal_probability > 0.0
            or self.noise_m > 0.0
            or self.bias_m[0] != 0.0
            or self.bias_m[1] != 0.0
        )


class AutonomySpec(_Strict):
    """The robot's autonomous reference toward the active target."""

    profile: Literal["cosine", "linear"] = Field(
        "cosine",
        description="`cosine`: s = (1 - cos(pi mu)) / 2 from the blended point at activation, as "
        "the study's software ran; `linear`: constant velocity from the previous target's centre, "
        "as the paper's text describes.",
    )
    duration_s: float = Field(1.0, gt=0.0, le=600.0, description="Default reference duration [s].")
    levels: list[float] = Field(
        [0.0, 0.4, 0.8], min_length=1, description="Autonomy levels gamma, each in [0, 1]."
    )
    goal: Literal["oracle", "inferred"] = Field(
        "oracle",
        description="What the robot knows of the goal: `oracle`, the active target (the "
        "study); `inferred`, the target it infers from the operator's command (the inference "
        "of `policy_blend`, fittsbench.plugin.goal_inference), the same for every arbiter.",
    )
    rationality: float = Field(
        12.0,
        ge=0.0,
        le=1e6,
        description="For `goal: inferred`: the inference's rationality per movement amplitude "
        "(as `policy_blend`'s parameter).",
    )
    errors: AutonomyErrors = Field(default_factory=AutonomyErrors)

    @field_validator("levels")
    @classmethod
    def _levels_in_unit(cls, v: list[float]) -> list[float]:
        for g in v:
            if not 0.0 <= g <= 1.0:
                raise ValueError(f"gamma {g} is outside [0, 1]")
        if len(set(v)) != len(v):
            raise ValueError("levels repeat a value")
        cells = [round(g, GAMMA_DECIMALS) for g in v]
        for i, g in enumerate(v):
            twin = next((h for j, h in enumerate(v) if j < i and cells[j] == cells[i]), None)
            if twin is not None:
                raise ValueError(
                    f"levels {twin!r} and {g!r} are closer than the scoring's resolution "
                    f"({GAMMA_DECIMALS} decimals) and would be scored as one cell; valid: "
                    f"levels that differ at the {GAMMA_DECIMALS}th decimal"
                )
        return v


class PluginSpec(_Strict):
    """A pluggable part: a registered name or `package.module:Class`, with parameters."""

    name: str = Field(..., min_length=1, description="Registered name or `package.module:Class`.")
    label: str | None = Field(None, description="Label in results (defaults to `name`).")
    params: dict[str, Any] = Field(default_factory=dict, description="Constructor parameters.")

    @field_validator("name", "label")
    @classmethod
    def _storable(cls, v: str | None) -> str | None:
        problem = None if v is None else label_problem(v)
        if problem and v is not None:
            raise ValueError(
                f"{quoted(v)} {problem}; valid: a name that a CSV file keeps as it is "
                "(not NA, None, null, nan or empty; no control characters or edge spaces)"
            )
        return v

    @property
    def display(self) -> str:
        return self.label or self.name


class ArbiterSpec(PluginSpec):
    """An arbiter of the comparison, and the noise it meets."""

    noise_stream: int = Field(
        0,
        ge=0,
        le=2**31 - 1,
        exclude_if=lambda v: v == 0,
        description="Which draw of the trial noise the arbiter meets: 0 (the default) is the "
        "common random numbers every arbiter shares, so differences between arbiters are "
        "theirs alone; another number gives an independent replicate of the operator's noise "
        "for the same participants (e.g. an arbiter against itself, to measure the run-to-run "
        "noise or to calibrate a comparison).",
    )


class HumanSpec(PluginSpec):
    """The synthetic operator and the population it is drawn from."""

    name: str = Field("min_jerk", min_length=1, description="Registered human model name.")
    participants: int = Field(24, ge=1, le=100000, description="Synthetic participants.")
    population: str | None = Field(
        None,
        description="Calibrated population parameters: the name of a shipped population "
        "(`speed_accuracy`, `intermittent`, `min_jerk`, `visual_feedback`, from `fittsbench calibrate`) or a YAML file (relative to "
        "the scenario).",
    )
    sampling: Literal["random", "stratified"] = Field(
        "random",
        description="How the participants are drawn from the population: `random` (independent "
        "draws) or `stratified` (each parameter's quantiles spread evenly over the participants, "
        "in a random order: the cohort's means and spreads match the population's more closely "
        "at every seed).",
    )
    input_scale: float = Field(3.0, gt=0.0, description="Stick position to command scaling.")
    workspace_m: float = Field(
        0.05, gt=0.0, description="Half-width of the stick's usable workspace in each axis [m]."
    )
    observes: Literal["command", "end_effector"] | None = Field(
        None,
        description="What the operator sees as the arm's point: the blended command or the TCP "
        "(defaults to the task's reach rule).",
    )


class TeleoperationSpec(_Strict):
    """Teleoperation delays, in whole control steps (rounded)."""

    view_delay_s: float = Field(
        0.0,
        ge=0.0,
        le=2.0,
        description="The operator sees the arm's point this late [s].",
    )
    command_delay_s: float = Field(
        0.0,
        ge=0.0,
        le=2.0,
        description="The operator's command reaches the robot (the arbiter and the goal "
        "inference) this late [s].",
    )


class LimitsSpec(_Strict):
    """Joint limits that bind near the ring, enforced on every arbiter's joint targets when set
    (off by default): each step's change clipped to the speed limit and the position to the
    range, the command point the TCP of the clipped targets; arbiters read the same limits
    (`qp_arbitration` plans within them)."""

    joint_speed_scale: float = Field(
        1.0,
        gt=0.0,
        le=1.0,
        description="Fraction of the arm's joint speed limits allowed.",
    )
    joint_margin_rad: float = Field(
        0.0,
        ge=0.0,
        le=1.5,
        description="Each joint's position range shrunk by this margin at both ends [rad].",
    )

    @property
    def active(self) -> bool:
        """Whether the limits are enforced."""
        return self.joint_speed_scale < 1.0 or self.joint_margin_rad > 0.0


class RatesSpec(_Strict):
    """Control and logging rates."""

    control_hz: float = Field(500.0, ge=50.0, le=10000.0, description="Control and IK rate [Hz].")
    log_hz: float = Field(40.0, gt=0.0, description="Trajectory logging rate [Hz].")

    @model_validator(mode="after")
    def _log_below_control(self) -> RatesSpec:
        if self.log_hz > self.control_hz:
            raise ValueError(
                f"log_hz {self.log_hz} is above control_hz {self.control_hz}; "
                "valid: 0 < log_hz <= control_hz"
            )
        return self


class IKSpec(_Strict):
    """Inverse kinematics of the TCP reference."""

    damping: float = Field(1e-3, gt=0.0, le=1.0, description="Damped least-squares lambda.")
    max_iterations: int = Field(
        1,
        ge=1,
        le=100,
        description="Updates per control step; warm-started on a smooth reference, one update "
        "leaves a residual below a micrometre (reported per trial as `max_ik_error_m`).",
    )
    tolerance_m: float = Field(1e-6, gt=0.0, description="Stop iterating below this error [m].")
    orientation_weight: float = Field(
        0.5, ge=0.0, description="Weight of keeping the start orientation of the hand."
    )
    posture_gain: float = Field(0.05, ge=0.0, le=1.0, description="Null-space posture gain.")
    fail_error_m: float = Field(
        0.01, gt=0.0, description="A TCP reference this far from the IK solution is a fault [m]."
    )

    def settings(self) -> IKSettings:
        """The plug-in API's view of these settings (what an arbiter solving IK must match)."""
        return IKSettings(
            damping=self.damping,
            orientation_weight=self.orientation_weight,
            posture_gain=self.posture_gain,
            tolerance_m=self.tolerance_m,
        )


class LiveSpec(_Strict):
    """What a live session (`fittsbench live`) shows and repeats; no effect on a simulated
    run."""

    repeat_failed: int = Field(
        1,
        ge=0,
        le=5,
        description="Times a failed measured trial (a time-out, a fault) is run again; the "
        "failed attempts are kept in attempts/.",
    )
    consent: str = Field(
        "",
        max_length=20000,
        description="Consent text shown before the first trial; the participant agrees with "
        "a button (empty: no consent screen).",
    )
    instructions: str = Field(
        "",
        max_length=20000,
        description="Instructions on the first pause screen (empty: the built-in ones).",
    )


class Scenario(_Strict):
    """A whole benchmark scenario."""

    name: str = Field(..., min_length=1, description="Scenario name (used in results).")
    description: str = Field("", description="Free text.")
    seed: int = Field(0, ge=0, description="Master seed; every trial's randomness derives from it.")
    robot: RobotSpec = Field(default_factory=RobotSpec)
    ring: RingPlacement = Field(default_factory=RingPlacement)
    task: TaskSpec
    autonomy: AutonomySpec = Field(default_factory=AutonomySpec)
    arbiters: list[ArbiterSpec] = Field(
        default_factory=lambda: [ArbiterSpec(name="linear_blend")], min_length=1
    )
    human: HumanSpec = Field(default_factory=HumanSpec)
    rates: RatesSpec = Field(default_factory=RatesSpec)
    ik: IKSpec = Field(default_factory=IKSpec)
    teleoperation: TeleoperationSpec = Field(default_factory=TeleoperationSpec)
    limits: LimitsSpec = Field(default_factory=LimitsSpec)
    live: LiveSpec = Field(default_factory=LiveSpec)
    conditions: dict[str, dict[str, Any] | None] = Field(
        default_factory=dict,
        exclude_if=lambda v: not v,
        description="Trial conditions that change what the operator sees or sends, under "
        "every arbiter: name -> parameters (a mapping; empty or null for the defaults), the "
        "shipped ones and your own in [conditions.md](conditions.md). They run in the order "
        "of their names. Empty (the default): none, and the key is left out of the scenario's "
        "data and hash.",
    )
    counterbalance: Literal["latin_square", "none"] = Field(
        "latin_square",
        description="Order of the conditions per participant: a balanced Latin square "
        "(Williams design) or the same order for everyone.",
    )
    base_dir: str = Field(
        ".", description="Folder relative paths resolve against (set by the loader).", exclude=True
    )

    @field_validator("name")
    @classmethod
    def _name_not_a_path(cls, v: str) -> str:
        problem = scenario_name_problem(v)
        if problem:
            raise ValueError(
                f"{quoted(v)} {problem}; valid: a name without / \\ or control characters, "
                f"not . or .., at most {MAX_NAME_LENGTH} characters (it names the default "
                "output folder runs/NAME-TIME)"
            )
        return v

    @field_validator("conditions")
    @classmethod
    def _known_conditions(
        cls, v: dict[str, dict[str, Any] | None]
    ) -> dict[str, dict[str, Any] | None]:
        return dict(_check_conditions(v)) if v else v

    @model_validator(mode="after")
    def _unique_labels(self) -> Scenario:
        labels = [a.display for a in self.arbiters]
        if len(set(labels)) != len(labels):
            raise ValueError(f"arbiter labels repeat: {labels}; give each a distinct `label`")
        files: dict[str, str] = {}
        for label in labels:
            other = files.setdefault(slug(label), label)
            if other != label:
                raise ValueError(
                    f"arbiter labels {quoted(other)} and {quoted(label)} map to one file name "
                    f"({slug(label)!r}) and would share their plots; give each a `label` that "
                    "differs in letters, digits, '.', '_' or '-'"
                )
        return self

    @model_validator(mode="after")
    def _control_step_is_whole_physics_steps(self) -> Scenario:
        ratio = 1.0 / (self.rates.control_hz * self.robot.timestep_s)
        whole = round(ratio)
        if whole < 1 or abs(ratio - whole) > 1e-6 * ratio:
            rates = ", ".join(f"{1.0 / (n * self.robot.timestep_s):.6g}" for n in (1, 2, 4, 5))
            raise ValueError(
                f"rates.control_hz {self.rates.control_hz:g} with robot.timestep_s "
                f"{self.robot.timestep_s:g}: a control step of {1.0 / self.rates.control_hz:.6g} "
                f"s is {ratio:.6g} physics steps, which the simulation cannot serve; valid: "
                f"control_hz = 1 / (n x timestep_s) for a whole n >= 1 (here {rates}, ... Hz), "
                "or a smaller timestep_s"
            )
        return self

    def resolve(self, relative: str) -> Path:
        """A path from the scenario, resolved against the scenario's folder."""
        p = Path(relative)
        return p if p.is_absolute() else Path(self.base_dir) / p

    def canonical(self) -> dict[str, Any]:
        """The scenario as plain data, without loader-only fields. The conditions where
        arbiters can differ (goal knowledge, autonomy errors, delays, limits) appear only when
        set off their defaults, and ``conditions`` only when it names one (its field's
        ``exclude_if``), so the scenarios of earlier versions keep their hash."""
        data = self.model_dump(mode="json")
        autonomy = data["autonomy"]
        for key, default in _CONDITION_DEFAULTS["autonomy"].items():
            if autonomy.get(key) == default:
                autonomy.pop(key)
        for key in ("teleoperation", "limits", "live"):
            if data.get(key) == _CONDITION_DEFAULTS[key]:
                data.pop(key)
        return data

    def active_conditions(self) -> dict[str, Any]:
        """The built-in conditions off their default, by key, with their values
        (``autonomy.goal``, ``autonomy.errors``, ``teleoperation.view_delay_s``,
        ``teleoperation.command_delay_s``, ``limits``)."""
        tele = self.teleoperation
        values = {
            "autonomy.goal": (self.autonomy.goal, self.autonomy.goal != "oracle"),
            "autonomy.errors": (self.autonomy.errors, self.autonomy.errors.active),
            "teleoperation.view_delay_s": (tele.view_delay_s, tele.view_delay_s > 0.0),
            "teleoperation.command_delay_s": (tele.command_delay_s, tele.command_delay_s > 0.0),
            "limits": (self.limits, self.limits.active),
        }
        return {key: value for key, (value, active) in values.items() if active}

    @property
    def conditions_active(self) -> bool:
        """Whether any condition is off its default (the trial loop's extra work)."""
        return bool(self.active_conditions())

    def sha256(self) -> str:
        """Hash of the canonical scenario (seed included)."""
        blob = json.dumps(self.canonical(), sort_keys=True).encode()
        return hashlib.sha256(blob).hexdigest()


#: Defaults of the condition keys, as canonical() dumps them (dropped when unchanged).
_CONDITION_DEFAULTS: dict[str, dict[str, Any]] = {
    "autonomy": {
        "goal": "oracle",
        "rationality": 12.0,
        "errors": AutonomyErrors().model_dump(mode="json"),
    },
    "teleoperation": TeleoperationSpec().model_dump(mode="json"),
    "limits": LimitsSpec().model_dump(mode="json"),
    "live": LiveSpec().model_dump(mode="json"),
}


class ConditionProblems(ValueError):
    """The problems of a scenario's ``conditions:``, each with its path under it, the bad value
    and what is valid (:func:`format_validation_error` lists them one a line)."""

    def __init__(self, problems: list[tuple[tuple[Any, ...], str, Any]]) -> None:
        super().__init__("; ".join(f"{_format_loc(loc)}: {msg}" for loc, msg, _ in problems))
        self.problems = problems


def _check_conditions(conditions: dict[str, dict[str, Any] | None]) -> dict[str, dict[str, Any]]:
    """Each condition's name resolved (:data:`fittsbench.conditions.CONDITIONS`) and its
    parameters validated by its ``Params``; returns them with their defaults filled in, in the
    order of their names (the order the trial loop runs them in).

    Raises:
        ConditionProblems: an unknown name (with the valid ones), a bad parameter (its path,
            value and range), an unknown parameter (with the valid ones).
    """
    from fittsbench.conditions import CONDITIONS
    from fittsbench.core.errors import PluginError

    out: dict[str, dict[str, Any]] = {}
    problems: list[tuple[tuple[Any, ...], str, Any]] = []
    for name in sorted(conditions):
        params = conditions[name] or {}
        try:
            cls = CONDITIONS.get(name)
        except PluginError as err:
            problems.append(((name,), str(err), name))
            continue
        fields = ", ".join(cls.Params.model_fields) or "none (it takes no parameters)"
        try:
            out[name] = cls.Params.model_validate(params).model_dump(mode="json")
        except ValidationError as err:
            for e in err.errors():
                unknown = e["type"] == "extra_forbidden"
                msg = f"unknown parameter; valid: {fields}" if unknown else e["msg"]
                problems.append(((name, *e["loc"]), msg, e.get("input")))
        except Exception as err:  # noqa: BLE001 - a plug-in's own validator may raise anything
            problems.append(((name,), f"its parameters raised {type(err).__name__}: {err}", None))
    if problems:
        raise ConditionProblems(problems)
    return out


def _format_loc(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _expanded(errors: list[Any]) -> list[Any]:
    """Pydantic's errors, a :class:`ConditionProblems` one replaced by each of its problems
    (its path under the condition's: ``conditions.NAME.PARAM``)."""
    out: list[Any] = []
    for e in errors:
        problem = (e.get("ctx") or {}).get("error")
        if not isinstance(problem, ConditionProblems):
            out.append(e)
            continue
        for loc, msg, value in problem.problems:
            out.append({"loc": (*e["loc"], *loc), "msg": msg, "type": "condition", "input": value})
    return out


def format_validation_error(err: ValidationError, source: str) -> str:
    """One readable message per problem: field path, bad value, what is valid."""
    lines = [f"{shorten(source, 300)}: invalid scenario"]
    errors = _expanded(err.errors())
    for e in errors[:20]:
        loc = shorten(_format_loc(tuple(e["loc"])), 200)
        msg = shorten(e["msg"], 300)
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        value = e.get("input")
        shown = "" if isinstance(value, dict) else f" (got {shorten(repr(value))})"
        lines.append(f"  {loc or '<root>'}: {msg}{shown}")
    if len(errors) > 20:
        lines.append(f"  ... and {len(errors) - 20} more")
    return "\n".join(lines)


def parse_scenario(data: Any, source: str = "<scenario>", base_dir: str | Path = ".") -> Scenario:
    """Validate already-loaded YAML data into a Scenario.

    Raises:
        ScenarioError: naming each bad field, its value and what would be valid.
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: a scenario is a YAML mapping, got {type(data).__name__}")
    try:
        return Scenario.model_validate({**data, "base_dir": str(base_dir)})
    except ValidationError as err:
        raise ScenarioError(format_validation_error(err, source)) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; a bare name finds a shipped scenario, and so does
    ``scenarios/NAME.yaml`` (the repository's folder of them, as the docs write it) where the
    current folder has no such file.

    Raises:
        ScenarioError: for a missing file, malformed YAML (with line and column) or bad values.
    """
    p = Path(path)
    if not p.exists() and (SHIPPED_DIR / f"{p.name}.yaml").exists() and p.suffix == "":
        p = SHIPPED_DIR / f"{p.name}.yaml"
    elif not p.exists() and p.parent == Path("scenarios") and (SHIPPED_DIR / p.name).is_file():
        p = SHIPPED_DIR / p.name
    if not p.is_file():
        shipped = ", ".join(sorted(s.stem for s in SHIPPED_DIR.glob("*.yaml")))
        raise ScenarioError(f"scenario file not found: {path} (shipped scenarios: {shipped})")
    try:
        if p.stat().st_size > MAX_BYTES:
            raise ScenarioError(
                f"{p}: {p.stat().st_size:,} bytes; valid: a scenario file of at most {MAX_BYTES:,}"
            )
        data = load_yaml(p.read_text(encoding="utf-8"), str(p))
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err)
        raise ScenarioError(f"{p}: malformed YAML{where}: {problem}") from None
    except UnicodeDecodeError as err:
        raise ScenarioError(f"{p}: not a UTF-8 text file ({err.reason})") from None
    return parse_scenario(data, source=str(p), base_dir=p.resolve().parent)


def shipped_scenarios() -> list[Path]:
    """The YAML scenarios shipped with fittsbench."""
    return sorted(SHIPPED_DIR.glob("*.yaml"))
