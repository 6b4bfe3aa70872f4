"""The schema of a population file (``human.population``, written by ``fittsbench
calibrate``): checked like a scenario, each problem naming the key, the value and what is
valid. Every number finite, SDs >= 0, ``lower <= mean <= upper``, correlations in [-1, 1]
between two distinct parameters; :func:`fittsbench.plugin.human.HumanModel.sample_population`
then checks the parameter names against the model and the merged correlation matrix is
positive definite."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from fittsbench.core.errors import ScenarioError


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class ParameterSpec(_Strict):
    """One parameter's distribution; a key left out keeps the model's default."""

    mean: float | None = None
    sd: float | None = Field(None, ge=0.0)
    lower: float | None = None
    upper: float | None = None

    @model_validator(mode="after")
    def _ordered(self) -> ParameterSpec:
        if self.lower is not None and self.upper is not None and self.lower > self.upper:
            raise ValueError(
                f"lower {self.lower} is above upper {self.upper}; valid: lower <= upper"
            )
        if self.mean is not None:
            if self.lower is not None and self.mean < self.lower:
                raise ValueError(f"mean {self.mean} is below lower {self.lower}")
            if self.upper is not None and self.mean > self.upper:
                raise ValueError(f"mean {self.mean} is above upper {self.upper}")
        return self


class PopulationFile(BaseModel):
    """A population file: ``parameters`` and ``correlations`` are read; ``model`` and
    ``calibration`` (how it was fitted) are kept for the reader."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    model: str | None = None
    calibration: dict[str, Any] | None = None
    description: str | None = None
    parameters: dict[str, ParameterSpec | float] = Field(default_factory=dict)
    correlations: dict[str, float] = Field(default_factory=dict)

    @field_validator("correlations")
    @classmethod
    def _pairs(cls, v: dict[str, float]) -> dict[str, float]:
        for pair, rho in v.items():
            names = [s.strip() for s in str(pair).split(",")]
            if len(names) != 2 or not all(names) or names[0] == names[1]:
                raise ValueError(
                    f"{pair!r} is not a pair; valid: 'a,b' naming two different parameters"
                )
            if not -1.0 <= rho <= 1.0:
                raise ValueError(f"{pair}: {rho} is outside [-1, 1]")
        return v

    def overrides(self) -> dict[str, Any]:
        """What ``sample_population`` takes: parameter -> number or mapping, correlations."""
        out: dict[str, Any] = {
            name: value.model_dump(exclude_none=True) if isinstance(value, ParameterSpec) else value
            for name, value in self.parameters.items()
        }
        if self.correlations:
            out["correlations"] = dict(self.correlations)
        return out


def parse_population(data: Any, source: str) -> PopulationFile:
    """Validate a loaded population YAML.

    Raises:
        ScenarioError: naming the file, each bad key, its value and what is valid.
    """
    from fittsbench.config.scenario import format_validation_error

    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ScenarioError(
            f"human.population: {source} is a {type(data).__name__}; valid: a YAML mapping "
            "with 'parameters' (and 'correlations')"
        )
    try:
        return PopulationFile.model_validate(data)
    except ValidationError as err:
        text = format_validation_error(err, source).replace(
            "invalid scenario", "invalid population"
        )
        raise ScenarioError(f"human.population: {text}") from None
