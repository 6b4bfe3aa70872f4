"""The verdict's mixed-model alternatives, each fit checked before it is used.

``MT ~ (ID * gamma) * arbiter`` with participant random effects (REML, statsmodels
``MixedLM``), treatment-coded against the reference. A fit is **refused** when its
log-likelihood is not finite, it did not converge, the fixed effects' covariance is not
positive definite, a random-effect variance sits on the boundary (relative to the residual,
lme4's singular-fit tolerance), a correlation of random effects is +-1, or a standard error is
more than 100 times the spread of the cell means. Each optimiser of :data:`OPTIMIZERS` is tried;
of the accepted fits the highest likelihood is kept. When none is accepted, the next simpler
structure of :data:`FALLBACK` is tried, and finally the paired analysis
(:mod:`.paired_design`), which has no variance parameters to fail. Every attempt is recorded.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from statsmodels.regression.mixed_linear_model import MixedLM, VCSpec

from fittsbench.analysis.scoring.adapted_fitts import SINGULAR_TOL

#: Optimisers tried for every structure, in order.
OPTIMIZERS = ("lbfgs", "bfgs", "powell", "nm", "cg")

#: The structure tried when a structure's every fit is refused ("paired": the paired analysis).
FALLBACK = {
    "intercept+gamma+id": "intercept+gamma",
    "intercept+gamma": "intercept+id",
    "intercept+id": "intercept",
    "intercept+arbiter": "intercept",
    "intercept+cell": "intercept",
    "intercept": "paired",
}

#: A standard error this many times the SD of the cell means marks a broken fit.
SE_SPREAD_LIMIT = 100.0


@dataclass(frozen=True)
class MixedFit:
    """An accepted fit: fixed effects, their covariance, the residual variance, what was used."""

    beta: np.ndarray
    cov: np.ndarray
    scale: float
    structure: str
    optimizer: str


def fit_problem(result, k_fe: int, spread: float) -> str:
    """Why a ``MixedLM`` result is refused ("" when accepted)."""
    llf = float(result.llf)
    if not np.isfinite(llf):
        return f"log-likelihood {llf}"
    if not result.converged:
        return "did not converge"
    cov = np.asarray(result.cov_params(), dtype=float)[:k_fe, :k_fe]
    if not np.all(np.isfinite(cov)):
        return "non-finite covariance of the fixed effects"
    sym = 0.5 * (cov + cov.T)
    se = np.sqrt(np.clip(np.diag(sym), 0.0, None))
    if spread > 0 and se.max() > SE_SPREAD_LIMIT * spread:
        return f"a standard error of {se.max():.3g} s, over {SE_SPREAD_LIMIT:g}x the cell means' SD"
    eig = np.linalg.eigvalsh(sym)
    if eig.min() <= 1e-12 * max(eig.max(), 1e-300):
        return "covariance of the fixed effects not positive definite"
    scale = float(result.scale)
    cov_re = np.asarray(result.cov_re, dtype=float)
    if cov_re.size:
        rel = cov_re / scale
        if np.min(np.diag(rel)) < SINGULAR_TOL**2:
            return "a random-effect variance on the boundary (zero)"
        sd = np.sqrt(np.diag(cov_re))
        if len(sd) > 1:
            corr = cov_re / np.outer(sd, sd)
            off = np.abs(corr[~np.eye(len(sd), dtype=bool)])
            if off.size and off.max() > 0.999:
                return "a correlation of random effects at +-1"
        try:
            chol = np.linalg.cholesky(rel)
        except np.linalg.LinAlgError:
            return "random-effects covariance not positive definite"
        if np.min(np.abs(np.diag(chol))) < SINGULAR_TOL:
            return "random effects on the boundary (singular fit)"
    vcomp = np.asarray(getattr(result, "vcomp", []), dtype=float)
    if vcomp.size and np.min(vcomp) / scale < SINGULAR_TOL**2:
        return "a variance component on the boundary (singular fit)"
    return ""


def _model(
    y: np.ndarray,
    x: np.ndarray,
    groups: np.ndarray,
    ids: np.ndarray,
    gammas: np.ndarray,
    arbiter_idx: np.ndarray,
    structure: str,
    cells: np.ndarray,
) -> MixedLM:
    ones = np.ones_like(y)
    vc = None
    if structure == "intercept":
        z = ones[:, None]
    elif structure == "intercept+id":
        z = np.column_stack([ones, ids])
    elif structure == "intercept+gamma":
        z = np.column_stack([ones, gammas])
    elif structure == "intercept+gamma+id":
        z = np.column_stack([ones, gammas, ids])
    else:  # participant x arbiter, or participant x cell, intercepts as a variance component
        z = ones[:, None]
        level = arbiter_idx if structure == "intercept+arbiter" else cells
        names = np.unique(level)
        mats, colnames = [], []
        for g in np.unique(groups):  # MixedLM's group order: sorted labels
            rows = groups == g
            mats.append(np.column_stack([(level[rows] == v).astype(float) for v in names]))
            colnames.append([f"v{i}" for i in range(len(names))])
        vc = VCSpec([structure.split("+")[1]], [colnames], [mats])
    return MixedLM(y, x, groups, exog_re=z, exog_vc=vc)


def fit_checked(
    y: np.ndarray,
    x: np.ndarray,
    groups: np.ndarray,
    ids: np.ndarray,
    gammas: np.ndarray,
    arbiter_idx: np.ndarray,
    structure: str,
    cells: np.ndarray,
    spread: float,
) -> tuple[MixedFit | None, list[str]]:
    """The first structure, from ``structure`` down :data:`FALLBACK`, with an accepted fit.

    Returns:
        The fit (``None``: none accepted, use the paired analysis) and one line per attempt
        (``"intercept+gamma (lbfgs): did not converge"``).
    """
    attempts: list[str] = []
    k_fe = x.shape[1]
    current = structure
    while current != "paired":
        best = None
        with warnings.catch_warnings():  # statsmodels warns while building some designs
            warnings.simplefilter("ignore")
            try:
                model = _model(y, x, groups, ids, gammas, arbiter_idx, current, cells)
            except (np.linalg.LinAlgError, ValueError, FloatingPointError) as err:
                attempts.append(f"{current}: cannot be built ({type(err).__name__})")
                current = FALLBACK[current]
                continue
        for method in OPTIMIZERS:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    result = model.fit(reml=True, method=method)
                    problem = fit_problem(result, k_fe, spread)
                except (np.linalg.LinAlgError, ValueError, FloatingPointError) as err:
                    attempts.append(f"{current} ({method}): failed ({type(err).__name__})")
                    continue
            if problem:
                attempts.append(f"{current} ({method}): refused, {problem}")
                continue
            if best is None or float(result.llf) > float(best[0].llf):
                best = (result, method)
        if best is not None:
            result, method = best
            attempts.append(f"{current} ({method}): accepted")
            return (
                MixedFit(
                    beta=np.asarray(result.fe_params, dtype=float),
                    cov=np.asarray(result.cov_params(), dtype=float)[:k_fe, :k_fe],
                    scale=float(result.scale),
                    structure=current,
                    optimizer=method,
                ),
                attempts,
            )
        current = FALLBACK[current]
    return None, attempts
