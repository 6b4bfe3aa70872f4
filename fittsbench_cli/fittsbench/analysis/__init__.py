"""Analysis of result tables: scoring statistics, comparison, calibration and validation."""
