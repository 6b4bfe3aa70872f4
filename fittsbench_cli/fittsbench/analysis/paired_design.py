"""The comparison's own model: every arbiter meets the same participants and the same noise,
so each participant's cells are paired across arbiters.

For each participant ``p`` and arbiter ``k`` the adapted Fitts' law is fitted by least squares
to that participant's cell means, ``MT_kpc = a + b1 ID_c + b2 gamma_c + b3 gamma_c ID_c``,
giving per-participant coefficients ``beta_kp`` (and the mean MT over the cells, ``m_kp``).
A difference from the reference is then the mean over participants of ``beta_kp - beta_0p``,
its standard error ``sd / sqrt(n)``, its interval and test Student's t with ``n - 1`` degrees of
freedom: a paired t-test on each participant's own difference (the two-stage "summary
statistics" analysis of a within-subject design; for a balanced design it equals the mixed
model with a random effect for every term and unstructured covariance). It rests only on the
participants being independent draws, whatever the correlation within a participant, which is
what makes it calibrated for common random numbers (``bench/verdict_calibration.py``).

The effect size beside every difference is ``d_z = mean / sd`` of the paired differences
(Cohen's d for paired data).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats


@dataclass(frozen=True)
class PairedData:
    """Cell means as an array: ``y[k, p, c]`` for arbiter, participant and cell.

    Attributes:
        names: Arbiters (reference first); participants: their labels; cells: ``(ring,
            gamma)`` pairs; ids, gammas: per cell; y: the means [s]; failed: failed cells.
    """

    names: list[str]
    participants: list[str]
    cells: list[tuple[str, float]]
    ids: np.ndarray
    gammas: np.ndarray
    y: np.ndarray
    failed: np.ndarray


def paired_array(data: pd.DataFrame, names: Sequence[str]) -> tuple[PairedData, list[str]]:
    """The cells every participant has under every arbiter, as :class:`PairedData`.

    Participants missing a cell under some arbiter are left out (named in the notes); with a
    penalty for failed trials (:mod:`.outcomes`) no cell is missing.
    """
    notes = []
    cells = sorted(
        {(r, float(g)) for r, g in zip(data["ring"], data["gamma"], strict=True)},
        key=lambda c: (float(data.loc[data["ring"] == c[0], "id_bits"].iloc[0]), c[0], c[1]),
    )
    participants = sorted(set(data["participant"]), key=_natural)
    k, n, m = len(names), len(participants), len(cells)
    y = np.full((k, n, m), np.nan)
    failed = np.zeros((k, n, m), dtype=bool)
    a_pos = {a: i for i, a in enumerate(names)}
    p_pos = {p: i for i, p in enumerate(participants)}
    c_pos = {c: i for i, c in enumerate(cells)}
    has_failed = "failed" in data.columns
    for row in data.itertuples(index=False):
        j = a_pos.get(row.arbiter)
        if j is None:
            continue
        idx = (j, p_pos[row.participant], c_pos[(row.ring, float(row.gamma))])
        y[idx] = row.mt_s
        if has_failed:
            failed[idx] = bool(row.failed)
    complete = np.isfinite(y).all(axis=(0, 2))
    if not complete.all():
        dropped = [p for p, ok in zip(participants, complete, strict=True) if not ok]
        notes.append(
            f"{len(dropped)} participant(s) lacking a cell under some arbiter left out of the "
            "paired analysis: " + ", ".join(dropped[:10])
        )
    keep = np.flatnonzero(complete)
    id_of = data.drop_duplicates("ring").set_index("ring")["id_bits"]
    return (
        PairedData(
            names=list(names),
            participants=[participants[i] for i in keep],
            cells=cells,
            ids=np.array([float(id_of[r]) for r, _ in cells]),
            gammas=np.array([g for _, g in cells]),
            y=y[:, keep, :],
            failed=failed[:, keep, :],
        ),
        notes,
    )


def _natural(label: str) -> tuple[int, str]:
    return (int(label), "") if label.isdigit() else (1 << 30, label)


def term_matrix(terms: Sequence[str], ids: np.ndarray, gammas: np.ndarray) -> np.ndarray:
    """Columns of the adapted model's terms (``a``, ``b1``, ``b2``, ``b3``) over the cells."""
    cols = {"a": np.ones_like(ids), "b1": ids, "b2": gammas, "b3": ids * gammas}
    return np.column_stack([cols[t] for t in terms])


def participant_coefficients(pd_: PairedData, terms: Sequence[str]) -> np.ndarray:
    """``beta[k, p, t]``: each participant's least-squares coefficients under each arbiter."""
    x = term_matrix(terms, pd_.ids, pd_.gammas)
    proj = np.linalg.pinv(x)  # (terms, cells)
    return np.einsum("tc,kpc->kpt", proj, pd_.y)


@dataclass(frozen=True)
class TStat:
    """A mean over participants with its t interval and test."""

    estimate: float
    se: float
    df: int
    ci_low: float
    ci_high: float
    p: float
    effect_size: float  # d_z = mean / sd (NaN when sd is 0)
    mdd: float  # smallest difference detectable at 80 % power, (t.975 + t.8) * SE


def t_summary(values: np.ndarray) -> TStat:
    """One-sample t statistics of ``values`` (the paired differences, one per participant)."""
    values = np.asarray(values, dtype=float)
    n = len(values)
    mean = float(values.mean())
    if n < 2:
        nan = float("nan")
        return TStat(mean, nan, 0, nan, nan, nan, nan, nan)
    sd = float(values.std(ddof=1))
    se = sd / math.sqrt(n)
    df = n - 1
    tq = float(stats.t.ppf(0.975, df))
    if se == 0.0:
        p = 1.0 if mean == 0.0 else 0.0
    else:
        p = float(2 * stats.t.sf(abs(mean) / se, df))
    d = mean / sd if sd > 0 else (0.0 if mean == 0.0 else float("nan"))
    mdd = (tq + float(stats.t.ppf(0.8, df))) * se
    return TStat(mean, se, df, mean - tq * se, mean + tq * se, p, d, mdd)


def holm(pvalues: Sequence[float] | np.ndarray) -> np.ndarray:
    """Holm-Bonferroni adjusted p-values (NaN entries stay NaN and do not count)."""
    p = np.asarray(pvalues, dtype=float)
    out = np.full_like(p, np.nan)
    valid = np.flatnonzero(np.isfinite(p))
    m = len(valid)
    if m == 0:
        return out
    order = valid[np.argsort(p[valid], kind="stable")]
    running = 0.0
    for rank, idx in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[idx]))
        out[idx] = running
    return out


def lexicographic_ranks(failures: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Rank (1 = best) of each arbiter in every row: fewer failed cells first, then lower mean
    MT; ties share the better rank. ``failures`` and ``times`` are ``(draws, arbiters)``."""
    fewer = failures[:, :, None] < failures[:, None, :]
    same = failures[:, :, None] == failures[:, None, :]
    faster = times[:, :, None] < times[:, None, :]
    beats = fewer | (same & faster)  # beats[b, j, k]: j ranks ahead of k
    return beats.sum(axis=1) + 1


def bootstrap_ranking(
    failures: np.ndarray,
    times: np.ndarray,
    names: Sequence[str],
    draws: int,
    rng: np.random.Generator,
) -> pd.DataFrame:
    """Ranking of the arbiters by failed cells, then mean MT, with a bootstrap of participants.

    Args:
        failures: ``(arbiters, participants)`` failed cells; times: ``(arbiters,
            participants)`` mean MT over the cells [s].
        draws: Bootstrap resamples of the participants.

    Returns:
        ``rank, arbiter, failed_cells, mean_mt_s, ci_low, ci_high, p_best, mean_rank,
        rank_low, rank_high``, best first.
    """
    k, n = times.shape
    idx = rng.integers(0, n, size=(draws, n))
    boot_t = times[:, idx].mean(axis=2).T  # (draws, k)
    boot_f = failures[:, idx].sum(axis=2).T
    ranks = lexicographic_ranks(boot_f, boot_t)
    point_f = failures.sum(axis=1)
    point_t = times.mean(axis=1)
    order = sorted(range(k), key=lambda j: (point_f[j], point_t[j], names[j]))
    table = pd.DataFrame(
        {
            "arbiter": [names[j] for j in order],
            "failed_cells": [int(point_f[j]) for j in order],
            "mean_mt_s": [float(point_t[j]) for j in order],
            "ci_low": [float(np.percentile(boot_t[:, j], 2.5)) for j in order],
            "ci_high": [float(np.percentile(boot_t[:, j], 97.5)) for j in order],
            "p_best": [float((ranks[:, j] == 1).mean()) for j in order],
            "mean_rank": [float(ranks[:, j].mean()) for j in order],
            "rank_low": [int(np.percentile(ranks[:, j], 2.5, method="lower")) for j in order],
            "rank_high": [int(np.percentile(ranks[:, j], 97.5, method="higher")) for j in order],
        }
    )
    table.insert(0, "rank", np.arange(1, k + 1))
    return table
