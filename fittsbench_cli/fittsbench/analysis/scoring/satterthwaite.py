"""Satterthwaite degrees of freedom for the fixed effects of a Gaussian mixed model.

statsmodels reports Wald (normal) tests for ``MixedLM``; the field reports t tests with
Satterthwaite's degrees of freedom (R's lmerTest). For a fixed effect ``j``,
``f(theta) = [(X' V(theta)^-1 X)^-1]_jj`` is the variance of its estimate as a function of the
variance parameters ``theta`` (the random-effects covariance entries and the residual
variance), and

    df_j = 2 f(theta_hat)^2 / (grad f' A grad f),

with ``A`` the asymptotic covariance of ``theta_hat``: the inverse of the negative Hessian of
the REML log-likelihood. The df do not depend on how ``theta`` is parameterized (the delta
method), so the covariance entries themselves are used; derivatives are central finite
differences. lmerTest computes the same quantity (on the relative Cholesky scale).

At a fit on the boundary of its variances (one random effect whose variance, set to zero,
does not lower the REML likelihood by :data:`BOUNDARY_LOGLIK`), the information is singular in
the limit, and whether its finite-difference estimate comes out positive definite depends on the
last bits of the arithmetic (the machine's BLAS kernels): no df are formed there, on any
machine.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: A REML log-likelihood that falls by less than this when one random effect's variance is set
#: to zero marks a fit on the boundary (no Satterthwaite df). At a boundary optimum the fall is
#: at or below zero (the optimizers stop short of zero); a variance the data support costs far
#: more (0.008 to 70 on the study's structures).
BOUNDARY_LOGLIK = 1e-6


def _pack(cov: np.ndarray, correlated: bool) -> np.ndarray:
    q = cov.shape[0]
    if correlated:
        return np.array([cov[i, j] for i in range(q) for j in range(i + 1)])
    return np.diag(cov).copy()


def _unpack(values: np.ndarray, q: int, correlated: bool) -> np.ndarray:
    cov = np.zeros((q, q))
    if correlated:
        k = 0
        for i in range(q):
            for j in range(i + 1):
                cov[i, j] = cov[j, i] = values[k]
                k += 1
    else:
        cov[np.diag_indices(q)] = values
    return cov


class _Model:
    """The pieces of ``y = X beta + Z b + e`` per group."""

    def __init__(
        self,
        y: np.ndarray,
        x: np.ndarray,
        z: np.ndarray,
        groups: Sequence,
    ) -> None:
        labels = np.asarray(groups)
        self.blocks = []
        for g in dict.fromkeys(labels.tolist()):
            rows = np.flatnonzero(labels == g)
            self.blocks.append((y[rows], x[rows], z[rows]))
        self.n, self.p = x.shape

    def _parts(self, cov: np.ndarray, sigma2: float):
        xtvx = np.zeros((self.p, self.p))
        xtvy = np.zeros(self.p)
        logdet = 0.0
        solved = []
        for y, x, z in self.blocks:
            v = z @ cov @ z.T + sigma2 * np.eye(len(y))
            chol = np.linalg.cholesky(v)  # raises LinAlgError where V is not positive definite
            logdet += 2.0 * float(np.sum(np.log(np.diag(chol))))
            vx = np.linalg.solve(v, x)
            vy = np.linalg.solve(v, y)
            xtvx += x.T @ vx
            xtvy += x.T @ vy
            solved.append((y, x, vy, vx))
        return xtvx, xtvy, logdet, solved

    def reml_loglik(self, cov: np.ndarray, sigma2: float) -> float:
        xtvx, xtvy, logdet, solved = self._parts(cov, sigma2)
        beta = np.linalg.solve(xtvx, xtvy)
        quad = sum(
            float(y @ vy - 2 * beta @ (x.T @ vy) + beta @ (x.T @ vx) @ beta)
            for y, x, vy, vx in solved
        )
        sign, logdet_x = np.linalg.slogdet(xtvx)
        if sign <= 0:
            raise np.linalg.LinAlgError("X' V^-1 X is singular")
        return -0.5 * (logdet + logdet_x + quad + (self.n - self.p) * np.log(2 * np.pi))

    def beta_cov(self, cov: np.ndarray, sigma2: float) -> np.ndarray:
        return np.linalg.inv(self._parts(cov, sigma2)[0])


def on_boundary(model: _Model, cov: np.ndarray, sigma2: float, loglik: float) -> bool:
    """Whether setting one random effect's variance (its row and column of ``cov``) to zero
    costs the REML log-likelihood ``loglik`` less than :data:`BOUNDARY_LOGLIK`: a variance at
    zero, however near the optimizer got to it."""
    for i in range(cov.shape[0]):
        smaller = cov.copy()
        smaller[i, :] = 0.0
        smaller[:, i] = 0.0
        if loglik - model.reml_loglik(smaller, sigma2) < BOUNDARY_LOGLIK:
            return True
    return False


def satterthwaite_df(
    y: np.ndarray,
    x: np.ndarray,
    z: np.ndarray,
    groups: Sequence,
    cov: np.ndarray,
    sigma2: float,
    correlated: bool,
) -> np.ndarray:
    """Satterthwaite df of every fixed effect (NaN where the derivatives cannot be formed).

    Args:
        y: Response.
        x: Fixed-effects design (``n x p``).
        z: Random-effects design (``n x q``).
        groups: Group label of every row.
        cov: Estimated random-effects covariance (``q x q``).
        sigma2: Estimated residual variance.
        correlated: ``cov`` is unstructured (else diagonal).
    """
    model = _Model(np.asarray(y, float), np.asarray(x, float), np.asarray(z, float), groups)
    q = cov.shape[0]
    theta = np.append(_pack(np.asarray(cov, float), correlated), sigma2)
    k = len(theta)
    scale = np.maximum(np.abs(theta), 1e-3 * sigma2)
    step = 1e-4 * scale

    def unpack(t: np.ndarray) -> tuple[np.ndarray, float]:
        return _unpack(t[:-1], q, correlated), float(t[-1])

    def loglik(t: np.ndarray) -> float:
        return model.reml_loglik(*unpack(t))

    def variances(t: np.ndarray) -> np.ndarray:
        return np.diag(model.beta_cov(*unpack(t)))

    nan = np.full(model.p, np.nan)
    try:
        f0 = loglik(theta)
        if on_boundary(model, np.asarray(cov, float), sigma2, f0):
            return nan
        hessian = np.zeros((k, k))
        for i in range(k):
            ei = np.zeros(k)
            ei[i] = step[i]
            hessian[i, i] = (loglik(theta + ei) - 2 * f0 + loglik(theta - ei)) / step[i] ** 2
            for j in range(i):
                ej = np.zeros(k)
                ej[j] = step[j]
                value = (
                    loglik(theta + ei + ej)
                    - loglik(theta + ei - ej)
                    - loglik(theta - ei + ej)
                    + loglik(theta - ei - ej)
                ) / (4 * step[i] * step[j])
                hessian[i, j] = hessian[j, i] = value
        info = -hessian
        eigen = np.linalg.eigvalsh(info)
        if not np.all(eigen > 0):
            return nan
        a = np.linalg.inv(info)
        grads = np.zeros((k, model.p))
        for i in range(k):
            ei = np.zeros(k)
            ei[i] = step[i]
            grads[i] = (variances(theta + ei) - variances(theta - ei)) / (2 * step[i])
        f = variances(theta)
    except np.linalg.LinAlgError:
        return nan
    denominator = np.einsum("ij,ik,kj->j", grads, a, grads)
    with np.errstate(divide="ignore", invalid="ignore"):
        df = 2.0 * f**2 / denominator
    df[~np.isfinite(df) | (df <= 0)] = np.nan
    return df
