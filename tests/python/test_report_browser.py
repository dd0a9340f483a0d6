"""The HTML reports in a real browser: Debian's Chromium (``make debs``), driven by Playwright with its executable
path (Playwright may not download a browser here). A run report (a 0.5-s off-nominal funnel run, with its
animation) and a campaign report (4 runs of 0.2 s on a one-worker local cluster) are opened from disk and checked
as a person would see them: no console error, no request leaving the file, every image decoded, the video loaded
with the run's duration, the five claims. Screenshots for a person: ``build/report-browser/*.png``.

Costs ≈ 25–40 s of ``make test`` (most of it the run's figures and animation, the cluster and Chromium's start).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from sim import cli

REPO = Path(__file__).resolve().parents[2]
FMU = REPO / "build" / "FunnelMRAC.fmu"
CHROMIUM = Path("/usr/bin/chromium")
SCREENSHOTS = REPO / "build" / "report-browser"
RUN_SECONDS = 0.5
# Chromium as root, headless, with nothing that reaches for the network (this machine has none).
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
CAMPAIGN = """
controllers = ["funnel", "classical"]
[base]
duration = 0.2
[design]
kind = "grid"
[design.fields]
ball_mass = [0.0, 0.53]
"""


@dataclass
class Seen:
    """What the browser showed of one page."""

    errors: list[str] = field(default_factory=list)
    """Console errors and uncaught exceptions."""
    requests: list[str] = field(default_factory=list)
    """Every URL the page asked for beyond itself."""
    images: list[tuple[str, bool, int]] = field(default_factory=list)
    """(alt, complete, naturalWidth) of every <img>."""


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    if not CHROMIUM.is_file():
        pytest.fail(
            f"{CHROMIUM} is missing: `make debs` installs Debian's chromium",
            pytrace=False,
        )
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


def open_page(
    browser: Any, path: Path, screenshot: str | None = None
) -> tuple[Any, Seen]:
    """Load ``path`` from disk, wait until every image has settled; the page stays open for more questions."""
    page = browser.new_page(viewport={"width": 1400, "height": 900})
    seen = Seen()
    page.on(
        "console", lambda m: seen.errors.append(m.text) if m.type == "error" else None
    )
    page.on("pageerror", lambda e: seen.errors.append(str(e)))
    page.on(
        "request",
        lambda r: (
            None
            if r.url in (path.as_uri(),) or r.url.startswith("data:")
            else seen.requests.append(r.url)
        ),
    )
    page.goto(path.as_uri(), wait_until="load")
    page.wait_for_function(
        "Array.from(document.images).every(i => i.complete)", timeout=20_000
    )
    seen.images = [
        tuple(x)
        for x in page.evaluate(
            "Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth])"
        )
    ]
    if screenshot is not None:
        SCREENSHOTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(SCREENSHOTS / screenshot), full_page=True)
    return page, seen


@pytest.fixture(scope="module")
def run_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if not FMU.is_file():
        pytest.fail(f"{FMU} is missing: run `make fmu`", pytrace=False)
    out = tmp_path_factory.mktemp("results")
    args = ["--out", str(out), "--no-progress"]
    fly = [
        "run",
        "--condition",
        "offnominal",
        "--controller",
        "funnel",
        "--duration",
        str(RUN_SECONDS),
    ]
    assert cli.main([*fly, *args]) == cli.EXIT_OK
    assert cli.main(["report", *args]) == cli.EXIT_OK
    return out


@pytest.fixture(scope="module")
def campaign_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from sim.campaign.cluster import ClusterOptions
    from sim.campaign.sweep import prepare, sweep

    tmp = tmp_path_factory.mktemp("campaign")
    spec = tmp / "tiny.toml"
    spec.write_text(CAMPAIGN)
    campaign, store, fmu = prepare(spec, FMU, tmp / "out", keep_series=False)
    res = sweep(campaign, store, fmu, ClusterOptions(workers=1), progress=False)
    assert res["flown"] == 4
    return store.dir / "report.html"


def test_the_run_report_shows_everything_it_embeds(
    browser: Any, run_report: Path
) -> None:
    page, seen = open_page(browser, run_report / "report.html", "run_report.png")
    try:
        assert seen.errors == [] and seen.requests == []
        assert len(seen.images) == 6  # Figs. 3, 4, 5 (twice), 6, 7
        assert all(complete and width > 0 for _, complete, width in seen.images), (
            seen.images
        )
        assert page.locator("table.claims tbody tr").count() == 5
        assert page.locator(
            "table.claims tbody tr td:first-child"
        ).all_inner_texts() == [f"C{i}" for i in range(1, 6)]
        page.wait_for_function(
            "document.getElementById('animation').readyState >= 1", timeout=20_000
        )
        duration = page.evaluate("document.getElementById('animation').duration")
        error = page.evaluate("document.getElementById('animation').error")
        record = json.loads((run_report / "offnominal" / "funnel.json").read_text())
        # real time at 30 frames/s: one frame per 1/30 s of the run
        assert error is None and duration == pytest.approx(
            record["simulated_time"], abs=1 / 30 + 1e-3
        )
        text = page.inner_text("body")
        assert "FMU SHA-256" in text and record["fmu"]["sha256"] in text
    finally:
        page.close()


def test_the_campaign_report_shows_its_figures(
    browser: Any, campaign_report: Path
) -> None:
    page, seen = open_page(browser, campaign_report, "campaign_report.png")
    try:
        assert seen.errors == [] and seen.requests == []
        names = [alt for alt, _, _ in seen.images]
        assert names == ["metrics_vs_ball_mass", "divergence_map"]
        assert all(complete and width > 0 for _, complete, width in seen.images), (
            seen.images
        )
        assert "funnel beats classical on RMS" in page.inner_text("body")
        assert page.locator("table").count() >= 1
    finally:
        page.close()


def test_the_checks_see_a_broken_page(browser: Any, tmp_path: Path) -> None:
    """The probes above can fail: an undecodable image, a script error and a request off the page are all seen."""
    bad = tmp_path / "bad.html"
    bad.write_text(
        '<img alt="broken" src="data:image/png;base64,AAAA">'
        '<img alt="remote" src="http://127.0.0.1:9/x.png"><script>undefinedFunction()</script>'
    )
    page, seen = open_page(browser, bad)
    page.close()
    assert ("broken", True, 0) in seen.images and ("remote", True, 0) in seen.images
    assert any("undefinedFunction" in e for e in seen.errors)
    assert seen.requests == ["http://127.0.0.1:9/x.png"]
