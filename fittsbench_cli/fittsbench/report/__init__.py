"""Presentation: the markdown and HTML reports, figures, rendering, trajectory plots, docgen."""
