"""pwdsim report: the one-page plan for the care team. Printed by Debian's Chromium (through
Playwright, as the page's browser tests) to A4, it is one page and asks nothing of the network;
its words are the library's (solve's optimum, recommend's verdict)."""

from __future__ import annotations

import datetime as dt
import re
import shutil
from pathlib import Path

import pytest

from pwdsim.profiles.builtin import builtin_profiles
from pwdsim.profiles.check import load_profile
from pwdsim.report.care_plan import care_plan, plan_html
from pwdsim.sim.settings_file import load_settings

USERS = builtin_profiles()["mci"].parent
FITTED = Path(__file__).resolve().parent / "data" / "fitted-moderate.yaml"
RANGED = USERS / "mci.yaml"
PROFILES = sorted([*USERS.glob("*.yaml"), *(USERS / "sessions").glob("*.yaml"), FITTED])
DAY = dt.date(2026, 12, 18)


def _plan(path: Path, **kwargs) -> str:
    return plan_html(care_plan(load_profile(path), load_settings(None), source_file=path.name,
                               today=DAY, draws=400, **kwargs))


def test_the_plan_says_what_the_robot_will_do_in_plain_words_and_when():
    page = _plan(USERS / "mci.yaml")
    assert "Conversation plan for Simulated user 2, mild cognitive impairment" in page
    assert page.count("Ask a difficult question after every answer.") == 3
    assert "made 2026-12-18 from mci.yaml" in page
    assert "Settled: the numbers are exact" in page
    assert "Yuan et al., A Simulated Experiment" in page  # the source of the numbers
    assert page.count("<svg") == 3  # a chart per level, inline
    assert not re.search(r"(src|href)=|<script|@import|url\(", page)  # nothing to fetch


def test_an_unsettled_plan_says_so_with_recommends_words(tmp_path):
    text = (USERS / "mci.yaml").read_text().replace(
        "difficult: {relevant: 0.5, irrelevant: 0.18, none: 0.32}",
        "difficult: {relevant: 0.45..0.55, irrelevant: 0.18}")
    (tmp_path / "k.yaml").write_text(text)
    page = _plan(tmp_path / "k.yaml")
    assert "⚠ Not settled: best in" in page and "Low engagement.</strong> Not settled:" in page
    assert "400 profiles the numbers allow" in page


def test_a_session_profile_says_which_optimum_it_shows():
    page = _plan(USERS / "sessions" / "mci-sessions.yaml")
    assert "This profile has sessions" in page and "20 turns" in page


def test_waivers_and_clinical_scores_are_on_the_plan(tmp_path):
    text = (USERS / "mci.yaml").read_text() + (
        "clinical:\n  mmse: 22\n  notes: Prefers mornings\n"
        "waivers:\n  cognition-irrelevant: Her irrelevant answers are rarer than expected\n")
    (tmp_path / "k.yaml").write_text(text)
    page = _plan(tmp_path / "k.yaml")
    assert "MMSE 22" in page and "Prefers mornings" in page
    assert "Rule waived: cognition-irrelevant" in page


sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"


@pytest.fixture(scope="module")
def browser():
    import os

    if not os.access(CHROMIUM, os.X_OK):
        pytest.skip("Chromium not found: install Debian's chromium (apt-get install chromium)")
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield browser
        browser.close()


def _pages(pdf: bytes) -> int:
    return len(re.findall(rb"/Type\s*/Page(?![s\w])", pdf))


@pytest.mark.parametrize("path", PROFILES, ids=lambda p: p.name)
def test_every_plan_prints_on_one_a4_page_and_asks_nothing_of_the_network(browser, path):
    page = browser.new_page()
    asked = []
    page.route("**/*", lambda route: (asked.append(route.request.url), route.abort()))
    page.set_content(_plan(path))
    pdf = page.pdf(format="A4", print_background=True)
    page.close()
    assert pdf.startswith(b"%PDF") and _pages(pdf) == 1, _pages(pdf)
    assert asked == []


def test_pages_are_counted_truly(browser):
    """The page count above can fail: a plan with its text repeated prints on several pages."""
    page = browser.new_page()
    page.set_content(_plan(USERS / "mci.yaml").replace("<h2>How settled", "<div>" + "<p>x</p>" * 80
                                                       + "</div><h2>How settled"))
    assert _pages(page.pdf(format="A4")) >= 2
    page.close()


def test_the_command_writes_the_page_and_its_pdf(run, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shutil.copy(USERS / "mci.yaml", tmp_path / "mrs-k.yaml")
    result = run("report", "mrs-k.yaml", "--out", "mrs-k.html", "--pdf")
    if shutil.which("chromium") is None:
        pytest.skip("no chromium on PATH for --pdf")
    assert result.exit_code == 0, result.output
    assert "Ask a difficult question after every answer." in (tmp_path / "mrs-k.html").read_text()
    pdf = (tmp_path / "mrs-k.pdf").read_bytes()
    assert pdf.startswith(b"%PDF") and _pages(pdf) == 1
    again = run("report", "mrs-k.yaml", "--out", "mrs-k.html")
    assert again.exit_code == 1 and "already exists" in again.output


def test_without_chromium_pdf_says_so_in_one_line(run, tmp_path, monkeypatch):
    import pwdsim.report.care_plan as module

    monkeypatch.setattr(module, "chromium", lambda: None)
    result = run("report", "mci", "--out", str(tmp_path / "k.html"), "--pdf")
    assert result.exit_code == 1
    assert "--pdf prints with Chromium, which is not installed" in result.output
    assert (tmp_path / "k.html").is_file()  # the page itself is written
