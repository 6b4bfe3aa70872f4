"""Runs: trial expansion and executors, the run session, result folders and their manifest."""
