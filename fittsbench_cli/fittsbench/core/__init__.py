"""The lowest layer: errors, the plug-in registry, atomic file writes, Fitts' law facts and the
result schema. Depends on the standard library, NumPy and pandas only."""
