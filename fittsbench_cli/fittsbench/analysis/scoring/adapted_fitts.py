"""The adapted Fitts' law as a linear mixed model: MT = a + b1*ID + b2*gamma + b3*gamma*ID.

Fitted per arbiter on the participant x condition means with statsmodels' ``MixedLM`` (REML),
with the random-effects structure the study used: a random intercept and random slopes for
gamma and ID per participant. When that fit does not converge, has a non-positive-definite
Hessian (unusable standard errors) or is singular (a random-effect variance at zero relative to
the residual, lme4's "boundary (singular) fit"), simpler structures are tried in this order:

1. ``intercept+gamma+id``: correlated intercept and slopes (unstructured 3 x 3 covariance);
2. ``intercept+gamma+id (uncorrelated)``: the same terms as independent variance components;
3. ``intercept+id``;  4. ``intercept+gamma``;  5. ``intercept``;
6. ``none``: ordinary least squares (one participant, or nothing else converged).

The structure used and why each richer one was rejected are reported. Standard errors and 95 %
intervals of the fixed effects are Wald (normal) ones, as statsmodels reports them; beside them,
a t test per term with Satterthwaite's degrees of freedom (:mod:`.satterthwaite`, lmerTest's
method; Kenward-Roger's is not computed), and the fit's REML log-likelihood, AIC and BIC (and
those of a maximum-likelihood refit).

R^2 is named precisely: ``r2_ols`` is the OLS R^2 of the same fixed-effects formula;
``r2_marginal`` and ``r2_conditional`` are Nakagawa & Schielzeth's (2013) R^2 for the mixed
model, with Johnson's (2014) random-slope variance ``mean_i(z_i' Sigma z_i)``.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import statsmodels.formula.api as smf
from scipy import stats
from statsmodels.regression.mixed_linear_model import MixedLM

from fittsbench.analysis.scoring.satterthwaite import satterthwaite_df

#: Relative Cholesky-factor threshold below which a random-effects fit counts as singular
#: (lme4's ``isSingular`` default tolerance).
SINGULAR_TOL = 1e-4

#: Optimizers tried for every structure (statsmodels ``MixedLM.fit`` methods).
OPTIMIZERS = ("lbfgs", "powell")

COEFFICIENT_TERMS = {"a": "Intercept", "b1": "id_bits", "b2": "gamma", "b3": "id_bits:gamma"}


@dataclass(frozen=True)
class Coefficient:
    """A fixed-effect estimate with its standard error, 95 % interval and p-value.

    ``ci_low``, ``ci_high`` and ``p`` are the Wald (normal) ones statsmodels reports; ``t``,
    ``df`` and ``p_t`` the t test with Satterthwaite's degrees of freedom (lmerTest's; for an
    OLS fit, the residual df), NaN where the df cannot be formed.
    """

    estimate: float
    se: float
    ci_low: float
    ci_high: float
    p: float
    t: float = float("nan")
    df: float = float("nan")
    p_t: float = float("nan")

    def as_dict(self) -> dict[str, float]:
        """JSON form."""
        return {
            "estimate": self.estimate,
            "se": self.se,
            "ci_low": self.ci_low,
            "ci_high": self.ci_high,
            "p": self.p,
            "t": self.t,
            "df": self.df,
            "p_t": self.p_t,
        }


@dataclass(frozen=True)
class Attempt:
    """One random-effects structure tried and what, if anything, was wrong with it."""

    structure: str
    problem: str  # "" when the fit was accepted


@dataclass(frozen=True)
class AdaptedFitts:
    """Result of the adapted-Fitts fit for one arbiter.

    Attributes:
        model: ``"adapted"`` (all four terms), or the reduced form fitted when the design has a
            single gamma level (``"fitts_line"``) or a single ID level (``"gamma_line"``) or
            both (``"mean"``).
        note: Why a reduced form was fitted ("" otherwise).
        coefficients: ``a``, ``b1``, ``b2``, ``b3``; terms not identifiable are ``None``.
        random_effects: The structure used (see the module docstring).
        converged: Whether the structure used converged (always true for ``none``/OLS).
        attempts: Every structure tried, in order.
        r2_ols: OLS R^2 of the same fixed-effects formula.
        r2_marginal: Nakagawa-Schielzeth marginal R^2 (fixed effects).
        r2_conditional: Nakagawa-Schielzeth conditional R^2 (fixed + random effects).
        n_participants: Participants in the fit.
        n_observations: Rows (participant x condition means) in the fit.
        random_effects_cov: Random-effects covariance by term name.
        residual_variance: Residual variance [s^2].
        df_method: How the t tests' degrees of freedom were formed.
        loglik: REML log-likelihood of the fit (the log-likelihood for OLS).
        aic, bic: ``-2 loglik + 2 k`` and ``-2 loglik + k ln(n)``, ``k`` = fixed effects +
            covariance parameters + residual variance (lme4's convention for a REML fit).
        loglik_ml, aic_ml, bic_ml: The same for a maximum-likelihood refit of the structure
            used (what models with other fixed effects are compared on); NaN if it fails.
        random_effects_asked: The ``random_effects`` choice the fit was asked for (``auto``
            or a structure; "" when given ``structures``).
    """

    model: str
    note: str
    coefficients: dict[str, Coefficient | None]
    random_effects: str
    converged: bool
    attempts: tuple[Attempt, ...]
    r2_ols: float
    r2_marginal: float
    r2_conditional: float
    n_participants: int
    n_observations: int
    random_effects_cov: dict[str, dict[str, float]] = field(default_factory=dict)
    residual_variance: float = float("nan")
    df_method: str = ""
    loglik: float = float("nan")
    aic: float = float("nan")
    bic: float = float("nan")
    loglik_ml: float = float("nan")
    aic_ml: float = float("nan")
    bic_ml: float = float("nan")
    random_effects_asked: str = ""

    @property
    def random_effects_sd(self) -> dict[str, float]:
        """Standard deviation of each random effect."""
        return {k: float(np.sqrt(max(v[k], 0.0))) for k, v in self.random_effects_cov.items()}

    @property
    def random_effects_corr(self) -> dict[str, dict[str, float]]:
        """Correlations between the random effects (0 for an uncorrelated structure)."""
        sd = self.random_effects_sd
        return {
            a: {
                b: (cov / (sd[a] * sd[b]) if sd[a] * sd[b] > 0 else float("nan"))
                for b, cov in row.items()
            }
            for a, row in self.random_effects_cov.items()
        }


@dataclass(frozen=True)
class _Structure:
    name: str
    re_terms: tuple[str, ...]  # among "1", "gamma", "id_bits"
    correlated: bool


_STRUCTURES = (
    _Structure("intercept+gamma+id", ("1", "gamma", "id_bits"), True),
    _Structure("intercept+gamma+id (uncorrelated)", ("1", "gamma", "id_bits"), False),
    _Structure("intercept+id", ("1", "id_bits"), True),
    _Structure("intercept+gamma", ("1", "gamma"), True),
    _Structure("intercept", ("1",), True),
)


def _fixed_formula(vary_id: bool, vary_gamma: bool) -> tuple[str, str, str]:
    """Fixed-effects formula, model name and note for the levels present."""
    if vary_id and vary_gamma:
        return "y ~ id_bits * gamma", "adapted", ""
    if vary_id:
        return (
            "y ~ id_bits",
            "fitts_line",
            (
                "a single gamma level: the adapted model is not identifiable, so the plain Fitts "
                "line MT = a + b1*ID was fitted (b2, b3 undefined)"
            ),
        )
    if vary_gamma:
        return (
            "y ~ gamma",
            "gamma_line",
            (
                "a single ID level: the adapted model is not identifiable, so MT = a + b2*gamma "
                "was fitted (b1, b3 undefined)"
            ),
        )
    return (
        "y ~ 1",
        "mean",
        "a single condition: only the mean movement time (a) is estimable",
    )


def _coefficients(
    params: pd.Series,
    bse: pd.Series,
    ci: pd.DataFrame,
    pvalues: pd.Series,
    df: Mapping[str, float] | None = None,
) -> dict:
    out: dict[str, Coefficient | None] = {}
    for key, term in COEFFICIENT_TERMS.items():
        if term in params.index:
            estimate, se = float(params[term]), float(bse[term])
            dof = float((df or {}).get(term, float("nan")))
            t = estimate / se if se > 0 else float("nan")
            p_t = (
                float(2 * stats.t.sf(abs(t), dof))
                if np.isfinite(dof) and np.isfinite(t)
                else float("nan")
            )
            out[key] = Coefficient(
                estimate=estimate,
                se=se,
                ci_low=float(ci.loc[term].iloc[0]),
                ci_high=float(ci.loc[term].iloc[1]),
                p=float(pvalues[term]),
                t=t,
                df=dof,
                p_t=p_t,
            )
        else:
            out[key] = None
    return out


def _information(loglik: float, k: int, n: int) -> tuple[float, float]:
    """``(AIC, BIC)`` of a log-likelihood with ``k`` parameters and ``n`` observations."""
    if not np.isfinite(loglik):
        return float("nan"), float("nan")
    return -2.0 * loglik + 2.0 * k, -2.0 * loglik + k * float(np.log(n))


def best_reml_fit(model: MixedLM) -> tuple[Any, list[str]]:
    """REML fit with each of :data:`OPTIMIZERS`, keeping the converged fit of highest finite
    likelihood (quasi-Newton methods stop early on the flat likelihoods of small random
    slopes), and the warnings that fit raised; ``(None, [])`` when every optimizer fails."""
    result, messages = None, []
    for method in OPTIMIZERS:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                candidate = model.fit(reml=True, method=method)
            except (np.linalg.LinAlgError, ValueError):
                continue
        if not np.isfinite(candidate.llf):
            continue  # an optimiser can report +inf: never the best fit
        if result is None or (candidate.converged, candidate.llf) > (result.converged, result.llf):
            result, messages = candidate, [str(w.message) for w in caught]
    return result, messages


def _ml_refit(result) -> float:
    """Log-likelihood of a maximum-likelihood refit of a REML result's model, started from the
    REML estimates; the highest of the optimizers that converge (NaN if none does)."""
    best = float("nan")
    for method in OPTIMIZERS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                fit = result.model.fit(reml=False, method=method, start_params=result.params)
            except (np.linalg.LinAlgError, ValueError):
                continue
        if fit.converged and not float(fit.llf) <= best:
            best = float(fit.llf)
    return best


def _is_singular(cov_rel: np.ndarray) -> bool:
    """lme4-style check on the covariance relative to the residual variance."""
    if cov_rel.size == 0:
        return False
    try:
        chol = np.linalg.cholesky(cov_rel)
    except np.linalg.LinAlgError:
        return True
    return bool(np.min(np.abs(np.diag(chol))) < SINGULAR_TOL)


def _random_design(data: pd.DataFrame, terms: tuple[str, ...]) -> np.ndarray:
    cols = [np.ones(len(data)) if t == "1" else data[t].to_numpy(float) for t in terms]
    return np.column_stack(cols)


def nakagawa_r2(
    fixed_fitted: np.ndarray, z: np.ndarray, cov_re: np.ndarray, residual_variance: float
) -> tuple[float, float]:
    """Nakagawa-Schielzeth marginal and conditional R^2 of a Gaussian mixed model.

    Args:
        fixed_fitted: ``X beta`` for every observation.
        z: Random-effects design, one row per observation.
        cov_re: Covariance of the random effects (same column order as ``z``).
        residual_variance: Residual variance.

    Returns:
        ``(r2_marginal, r2_conditional)``. The fixed-effect variance uses ``ddof = 1`` (R's
        ``var``), the random-effect variance is ``mean_i(z_i' Sigma z_i)`` (Johnson 2014).
    """
    var_f = float(np.var(fixed_fitted, ddof=1)) if len(fixed_fitted) > 1 else 0.0
    var_r = float(np.mean(np.einsum("ij,jk,ik->i", z, cov_re, z))) if z.size else 0.0
    total = var_f + var_r + residual_variance
    if total <= 0:
        return float("nan"), float("nan")
    return var_f / total, (var_f + var_r) / total


def _fit_structure(data: pd.DataFrame, formula: str, structure: _Structure, terms_ok: set[str]):
    """Fit one structure; return (result, cov matrix, design, problem)."""
    terms = tuple(t for t in structure.re_terms if t in terms_ok)
    if terms != structure.re_terms:
        return None, None, None, "terms not identifiable with this design"
    if structure.correlated:
        re_formula = "~" + " + ".join(t for t in terms if t != "1") if len(terms) > 1 else "~1"
        model = MixedLM.from_formula(
            formula, data, groups=data["participant"], re_formula=re_formula
        )
    else:
        vc = {t: f"0 + {t}" for t in terms if t != "1"}
        model = MixedLM.from_formula(
            formula, data, groups=data["participant"], re_formula="~1", vc_formula=vc
        )
    result, messages = best_reml_fit(model)
    if result is None:
        return None, None, None, "fit failed with every optimizer"
    scale = float(result.scale)
    if structure.correlated:
        cov = np.asarray(result.cov_re, dtype=float)
    else:
        vcomp = np.asarray(result.vcomp, dtype=float)
        cov = np.diag([float(np.asarray(result.cov_re)[0, 0]), *vcomp])
    design = _random_design(data, terms)
    if not result.converged:
        return result, cov, design, "did not converge"
    if any("not positive definite" in m for m in messages) or not np.all(
        np.isfinite(np.asarray(result.bse_fe, dtype=float))
    ):
        return result, cov, design, "Hessian not positive definite (standard errors unusable)"
    if scale <= 0 or _is_singular(cov / scale):
        return result, cov, design, "singular fit (a random-effect variance is zero)"
    return result, cov, design, ""


STRUCTURE_NAMES = tuple(s.name for s in _STRUCTURES)
#: What ``random_effects`` may ask for: ``auto`` or a structure (then it and the simpler ones).
RANDOM_EFFECTS_CHOICES = ("auto", *STRUCTURE_NAMES)
#: Why ``auto`` passes over a structure whose fit is fine but whose t tests cannot be formed.
NO_DF_PROBLEM = (
    "Satterthwaite df not formed (a variance is at zero, or the variance parameters' "
    "information is not positive definite: the data cannot support this structure's t tests)"
)


def structures_for(random_effects: str) -> tuple[tuple[str, ...], bool]:
    """``(structures to try, whether each must give t tests)`` for a ``random_effects`` choice.

    ``auto`` tries every structure, richest first, and passes over one without Satterthwaite
    df (so a small lab gets df and p from a simpler model, down to the study's random
    intercept); a named structure is tried first, then the simpler ones if its fit fails.

    Raises:
        DataError: an unknown choice (with the valid ones).
    """
    from fittsbench.analysis.scoring.wording import random_effects_option
    from fittsbench.core.errors import DataError

    if random_effects == "auto":
        return STRUCTURE_NAMES, True
    if random_effects not in STRUCTURE_NAMES:
        raise DataError(
            f"{random_effects_option()}: {random_effects!r} is not valid; valid: "
            f"{', '.join(RANDOM_EFFECTS_CHOICES)}"
        )
    return STRUCTURE_NAMES[STRUCTURE_NAMES.index(random_effects) :], False


def _mixed_fit(
    data: pd.DataFrame,
    result: Any,
    structure: _Structure,
    fitted: tuple[Any, Any, Any],
    header: dict[str, Any],
) -> AdaptedFitts:
    """The :class:`AdaptedFitts` of an accepted mixed-model fit."""
    cov, design, dfs = fitted
    terms_ok = header.pop("terms_ok")
    fixed = np.asarray(result.model.exog @ np.asarray(result.fe_params), dtype=float)
    r2_m, r2_c = nakagawa_r2(fixed, design, cov, float(result.scale))
    names = [
        {"1": "intercept", "id_bits": "id", "gamma": "gamma"}[t]
        for t in structure.re_terms
        if t in terms_ok
    ]
    cov_dict = {
        row: {col: float(cov[i, j]) for j, col in enumerate(names)} for i, row in enumerate(names)
    }
    exog_names = list(result.model.exog_names)
    k = (
        len(exog_names)
        + (len(names) * (len(names) + 1) // 2 if structure.correlated else len(names))
        + 1
    )
    aic, bic = _information(float(result.llf), k, len(data))
    llf_ml = _ml_refit(result)
    aic_ml, bic_ml = _information(llf_ml, k, len(data))
    return AdaptedFitts(
        **header,
        coefficients=_coefficients(
            result.fe_params,
            result.bse_fe,
            result.conf_int().loc[result.fe_params.index],
            result.pvalues.loc[result.fe_params.index],
            dict(zip(exog_names, dfs, strict=True)),
        ),
        random_effects=structure.name,
        converged=True,
        r2_marginal=r2_m,
        r2_conditional=r2_c,
        random_effects_cov=cov_dict,
        residual_variance=float(result.scale),
        df_method=(
            "Satterthwaite"
            if np.isfinite(dfs).all()
            else f"Satterthwaite (not formed for every term: no t test where missing; {NO_DF_PROBLEM})"
        ),
        loglik=float(result.llf),
        aic=aic,
        bic=bic,
        loglik_ml=llf_ml,
        aic_ml=aic_ml,
        bic_ml=bic_ml,
    )


def _structure_df(data: pd.DataFrame, result: Any, cov: np.ndarray, design, correlated: bool):
    """Satterthwaite df of every fixed effect of a fit (NaN where not formed)."""
    return satterthwaite_df(
        np.asarray(result.model.endog, dtype=float),
        np.asarray(result.model.exog, dtype=float),
        design,
        data["participant"].to_numpy(),
        cov,
        float(result.scale),
        correlated,
    )


def fit_adapted_fitts(
    means: pd.DataFrame,
    measure: str = "mt_s",
    structures: tuple[str, ...] | None = None,
    *,
    random_effects: str | None = None,
) -> AdaptedFitts:
    """Fit the adapted Fitts' law to one arbiter's participant x condition means.

    Args:
        means: Rows of one group with ``participant``, ``gamma``, ``id_bits`` and ``measure``.
        measure: The movement-time column [s].
        structures: Random-effects structures to try, in order (default: all of
            :data:`STRUCTURE_NAMES`, richest first).
        random_effects: Instead of ``structures``, a choice of :func:`structures_for`
            (``auto``: a structure without t tests is passed over for a simpler one).

    Returns:
        An :class:`AdaptedFitts`.
    """
    need_df = False
    if random_effects is not None:
        structures, need_df = structures_for(random_effects)
    data = means[["participant", "gamma", "id_bits", measure]].rename(columns={measure: "y"})
    data = data.dropna().reset_index(drop=True)
    data["participant"] = data["participant"].astype(str)
    vary_id = data["id_bits"].nunique() > 1
    vary_gamma = data["gamma"].nunique() > 1
    formula, model_name, note = _fixed_formula(vary_id, vary_gamma)
    n_participants = int(data["participant"].nunique())

    ols = smf.ols(formula, data).fit()
    r2_ols = float(ols.rsquared) if len(data) > 1 and (vary_id or vary_gamma) else float("nan")

    terms_ok = {"1"} | ({"id_bits"} if vary_id else set()) | ({"gamma"} if vary_gamma else set())
    attempts: list[Attempt] = []
    mixed_possible = n_participants >= 2 and len(data) > n_participants
    if structures is not None:
        unknown = [name for name in structures if name not in STRUCTURE_NAMES]
        if unknown:
            raise ValueError(
                f"unknown random-effects structure(s) {unknown}; valid: {STRUCTURE_NAMES}"
            )
    chosen = [s for s in _STRUCTURES if structures is None or s.name in structures]
    header = {
        "model": model_name,
        "note": note,
        "attempts": (),
        "r2_ols": r2_ols,
        "n_participants": n_participants,
        "n_observations": len(data),
        "random_effects_asked": random_effects or "",
    }
    if mixed_possible:
        for structure in chosen:
            result, cov, design, problem = _fit_structure(data, formula, structure, terms_ok)
            if problem == "terms not identifiable with this design":
                continue
            dfs = None
            if not problem:
                dfs = _structure_df(data, result, cov, design, structure.correlated)
                if need_df and not np.isfinite(dfs).all() and structure is not chosen[-1]:
                    problem = NO_DF_PROBLEM
            attempts.append(Attempt(structure.name, problem))
            if problem:
                continue
            header.update(attempts=tuple(attempts), terms_ok=terms_ok)
            return _mixed_fit(data, result, structure, (cov, design, dfs), header)
    else:
        attempts.append(Attempt("intercept", "fewer than 2 participants with repeated rows"))
    attempts.append(Attempt("none", ""))
    header.update(attempts=tuple(attempts))
    return _ols_fit(ols, data, header, converged=not mixed_possible)


def _ols_fit(ols: Any, data: pd.DataFrame, header: dict[str, Any], converged: bool):
    """The :class:`AdaptedFitts` of the OLS fallback (no random effects)."""
    with np.errstate(all="ignore"):
        ci = ols.conf_int()
    resid_df = float(ols.df_resid)
    ols_df = {term: resid_df for term in ols.params.index} if resid_df > 0 else {}
    k = len(ols.params) + 1
    aic, bic = _information(float(ols.llf), k, len(data))
    return AdaptedFitts(
        **header,
        coefficients=_coefficients(ols.params, ols.bse, ci, ols.pvalues, ols_df),
        random_effects="none",
        converged=converged,
        r2_marginal=header["r2_ols"],
        r2_conditional=header["r2_ols"],
        residual_variance=float(ols.scale) if len(data) > len(ols.params) else float("nan"),
        df_method="OLS residual df",
        loglik=float(ols.llf),
        aic=aic,
        bic=bic,
        loglik_ml=float(ols.llf),
        aic_ml=aic,
        bic_ml=bic,
    )
