"""Measures taken once per condition (a live study's questionnaires) score from their own
table: an answer counts whatever that condition's trials did. Joined onto the reaches, the
answers of a condition whose trial failed went with the trial's movements, and the ANOVA then
left the participant out (listwise deletion)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from tests.scoring.synthetic import make_reaches

from fittsbench.analysis.scoring.conditions import merge_condition_columns
from fittsbench.pipelines import ScoreOptions, score_tables

RINGS = ((0.06, 0.02), (0.12, 0.01))


def _study() -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Five participants' reaches and trials, one failed trial each for participants 1 and 2,
    and an answered questionnaire for every condition of every participant."""
    reaches = make_reaches(n_participants=5, gammas=(0.0, 0.8), rings=RINGS, seed=3)
    trials = reaches.groupby("trial").first().reset_index()[["trial", "participant"]]
    trials["status"] = "ok"
    failed = trials.groupby("participant")["trial"].first().loc[[1, 2]].tolist()
    trials.loc[trials["trial"].isin(failed), "status"] = "timeout"
    conditions = reaches.groupby("trial").first().reset_index()
    rng = np.random.default_rng(0)
    answers = conditions[["participant", "arbiter", "ring", "gamma", "trial"]].assign(
        tlx_ave=lambda t: 30 + 20 * t["gamma"] + rng.normal(0, 3, len(t))
    )
    return reaches, trials, answers


def _tlx_anova(folder) -> pd.DataFrame:
    anova = pd.read_csv(folder / "anova.csv")
    return anova[anova["measure"] == "tlx_ave"]


def test_answers_of_a_condition_whose_trial_failed_are_scored(tmp_path) -> None:
    reaches, trials, answers = _study()
    joined, added = merge_condition_columns(reaches, answers, "questionnaires")
    assert added == ["tlx_ave"]
    options = ScoreOptions(measures=("mt_s", "tlx_ave"))
    with_table = tmp_path / "with"
    summary = score_tables(joined, with_table, options, trials=trials, conditions=answers)
    anova = _tlx_anova(with_table)
    gamma = anova[anova["effect"] == "gamma"].iloc[0]
    # Every participant's every answer: 5 participants, df_den = (2 - 1) * (5 - 1).
    assert gamma["df_den"] == 4
    assert not [w for w in summary.warnings if "tlx_ave" in w and "left out" in w]
    # Through the reaches alone (what scoring did before), the two participants with a failed
    # trial lose that condition's answer and drop out of the ANOVA.
    without = tmp_path / "without"
    summary = score_tables(joined, without, options, trials=trials)
    gamma = _tlx_anova(without)
    assert gamma[gamma["effect"] == "gamma"].iloc[0]["df_den"] == 2
    assert [w for w in summary.warnings if "tlx_ave: 2 participant(s)" in w]
    # Movement time still drops the failed trials' movements.
    means = pd.read_csv(with_table / "means.csv")
    assert len(means) == 5 * 2 * 2 - 2


def test_a_result_folders_questionnaires_are_scored_from_their_own_table(tmp_path) -> None:
    """``fittsbench score DIR`` reads the folder's questionnaires.parquet once: joined onto
    the reaches and, as it is, for the tests of its measures."""
    from fittsbench.pipelines import score_file

    reaches, trials, answers = _study()
    folder = tmp_path / "study"
    folder.mkdir()
    reaches.to_parquet(folder / "reaches.parquet")
    trials.to_parquet(folder / "trials.parquet")
    answers.to_parquet(folder / "questionnaires.parquet")
    score_file(folder, tmp_path / "scored", measures=("tlx_ave",))
    anova = _tlx_anova(tmp_path / "scored")
    assert anova[anova["effect"] == "gamma"].iloc[0]["df_den"] == 4
