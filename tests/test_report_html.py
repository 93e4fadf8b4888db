"""report.html: one self-contained page, the verdict first; in a real headless browser it loads without
console errors and every figure decodes."""

from __future__ import annotations

import base64
import os
import re
import shutil

import pytest
from report_logs import sim_log

from mplog.report.degradation import DegradationConfig
from mplog.report.pipeline import make_report
from mplog.robot import Robot

ROBOT = Robot.load()
BROWSER_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    folder = tmp_path_factory.mktemp("report")
    config = DegradationConfig(bootstrap=20)
    return make_report(sim_log("left_cap5"), folder, ROBOT, reference=sim_log("healthy"), config=config)


def _browser() -> str | None:
    found = os.environ.get("MPLOG_BROWSER")
    return found or next((p for p in map(shutil.which, ("chromium", "chromium-browser")) if p), None)


def test_the_page_holds_everything_and_says_the_verdict_first(report):
    page = report.html.read_text()
    assert page.startswith("<!DOCTYPE html>") and "<script" not in page
    verdict = page.index('<p class="verdict degraded"><strong>Verdict.</strong> Degraded')
    assert verdict < page.index("<h2>Estimates</h2>") < page.index("<h2>Figures</h2>")
    assert "<table>" in page and "<th>quantity</th>" in page
    sources = re.findall(r'<img[^>]*src="([^"]+)"', page)
    assert len(sources) == len(report.figures) >= 3
    for src in sources:
        assert src.startswith("data:image/png;base64,"), src[:40]
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    assert not re.search(r'(src|href)="(?!data:)', page), "nothing may be fetched from elsewhere"


@pytest.mark.tooling
def test_a_real_browser_loads_it_without_errors_and_decodes_every_image(report, tmp_path):
    browser = _browser()
    if browser is None:
        pytest.skip("no chromium installed (apt-get install chromium, or set MPLOG_BROWSER)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright (the test extra) drives the browser")
    problems: list[str] = []
    with sync_api.sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            str(tmp_path / "profile"), executable_path=browser, headless=True, args=BROWSER_ARGS
        )
        try:
            page = context.new_page()
            page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
            page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
            page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url[:60]}"))
            page.goto(report.html.resolve().as_uri(), wait_until="load")
            sizes = page.evaluate(
                "Promise.all([...document.images].map(i => i.decode().then(() => [i.naturalWidth, i.naturalHeight])))"
            )
            title = page.title()
            first = page.evaluate("document.querySelector('p.verdict').innerText")
        finally:
            context.close()
    assert problems == []
    assert len(sizes) == len(report.figures) and all(w > 100 and h > 100 for w, h in sizes), sizes
    assert title == "Degradation report: left_cap5 (seed 0)"
    assert first.startswith("Verdict. Degraded")
