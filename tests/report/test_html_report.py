"""report.html: self-contained, built from the folder's files, checked in headless Chromium."""

from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
from pathlib import Path

import pandas as pd
import pytest

from fittsbench.core.errors import ResultsError
from fittsbench.report.html_report import write_html_report

from ..result_folder import make_result_folder

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]

# Injected into a copy of the page (never into the report): after load, record every image
# that failed to decode and every error or console.error the page produced.
_PROBE = """<script>
window.__fbErrors = [];
window.addEventListener('error', function (e) {
  __fbErrors.push(String(e.message || (e.target && (e.target.src || e.target.href)) || 'error').slice(0, 120));
}, true);
(function () { var ce = console.error; console.error = function () {
  __fbErrors.push('console.error: ' + Array.prototype.join.call(arguments, ' ')); ce.apply(console, arguments); }; })();
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var r = {images: imgs.length, errors: __fbErrors,
           broken: imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); }).map(function (i) { return i.alt; })};
  var p = document.createElement('pre'); p.id = 'fb-probe'; p.textContent = JSON.stringify(r);
  document.body.appendChild(p);
});
</script>"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_result_folder(tmp_path_factory.mktemp("html"))


def test_run_folder_report_is_self_contained(folder: Path) -> None:
    path = write_html_report(folder)
    page = path.read_text(encoding="utf-8")
    pngs = sorted((folder / "plots").glob("*.png"))
    assert pngs and page.count("data:image/png;base64,") == len(pngs)
    assert not re.search(r"(src|href)=\"(?!data:|#)", page), "an external reference"
    assert 'name="viewport"' in page
    for needle in ("Adapted Fitts", "b1", "ANOVA", "Failed trials", "scenario sha256"):
        assert needle in page
    assert "<script" not in page


def test_failed_trials_are_listed(folder: Path, tmp_path: Path) -> None:
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy, ignore=shutil.ignore_patterns("parts"))
    trials = pd.read_csv(copy / "trials.csv", dtype={"reason": str}, keep_default_na=False)
    trials.loc[0, ["status", "reason"]] = ["failed", "timeout: trial exceeded 20 s <boom>"]
    trials.to_csv(copy / "trials.csv", index=False)
    page = write_html_report(copy).read_text(encoding="utf-8")
    assert "1 of 4 trials failed" in page
    assert "timeout: trial exceeded 20 s &lt;boom&gt;" in page  # escaped, not markup


def test_score_folder_without_manifest(folder: Path, tmp_path: Path) -> None:
    from fittsbench.pipelines import score_file

    out = tmp_path / "scored"
    score_file(folder / "reaches.parquet", out)
    page = write_html_report(out).read_text(encoding="utf-8")
    assert "Adapted Fitts" in page and "data:image/png;base64," in page


def test_folder_without_scoring_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ResultsError, match="score it first"):
        write_html_report(tmp_path)


def test_headless_chromium_shows_every_plot_without_errors(folder: Path, tmp_path: Path) -> None:
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("headless browser check needs Debian's chromium (apt-get install chromium)")
    page = write_html_report(folder).read_text(encoding="utf-8")
    probe = tmp_path / "probe.html"
    probe.write_text(page.replace("<head>", "<head>\n" + _PROBE, 1), encoding="utf-8")
    done = subprocess.run(
        [
            chromium,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={tmp_path / 'profile'}",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=5000",
            "--dump-dom",
            probe.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=180,
        check=False,
    )
    m = re.search(r'<pre id="fb-probe">(.*?)</pre>', done.stdout, re.S)
    assert m, f"the page did not finish loading: {done.stderr[-2000:]}"
    result = json.loads(html.unescape(m.group(1)))
    assert result["images"] == len(list((folder / "plots").glob("*.png")))
    assert result["broken"] == []
    assert result["errors"] == []
    console = [line for line in done.stderr.splitlines() if ":CONSOLE" in line]
    assert console == []
