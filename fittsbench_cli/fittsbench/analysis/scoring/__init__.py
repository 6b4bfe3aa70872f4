"""Scoring statistics, one module per stage: :mod:`.study_data` (read any supported table into
the reaches schema) -> :mod:`.means` (participant x condition means, explicit first-movement
rule) -> :mod:`.adapted_fitts` (mixed model), :mod:`.fitts_line` (lines per gamma, effective
ID), :mod:`.anova` (RM-ANOVA, post-hoc, normality), :mod:`.iso` (throughput), :mod:`.effort`.

The pipeline that runs them and writes the files is :mod:`fittsbench.pipelines`.
"""
