"""PDF figures embed TrueType (Type 42) fonts, which publishers' checks accept, not Type 3."""

from __future__ import annotations

import re

from matplotlib.figure import Figure

from fittsbench.report.figures import save_figure_atomic


def test_pdf_figures_embed_truetype_fonts(tmp_path) -> None:
    figure = Figure(figsize=(3, 2))
    ax = figure.add_subplot()
    ax.plot([1, 2, 3], [0.5, 0.9, 1.4], label="γ = 0.4")
    ax.set_xlabel("index of difficulty ID [bits]")
    ax.legend()
    save_figure_atomic(tmp_path / "mt.png", figure, formats=("png", "pdf"))
    pdf = (tmp_path / "mt.pdf").read_bytes()
    subtypes = set(re.findall(rb"/Subtype\s*/(Type3|TrueType|Type1|CIDFontType2|Type0)", pdf))
    assert b"Type3" not in subtypes, subtypes
    assert subtypes & {b"TrueType", b"CIDFontType2"}, subtypes
    assert b"/FontFile2" in pdf  # the TrueType program itself is embedded
