"""`pwdsim serve` end to end: a real uvicorn server on a loopback port, driven in headless
Chromium (Debian's, through Playwright's sync API; never `playwright install`). The tests take
the screenshots docs/serve.md shows (written there with PWDSIM_SCREENSHOTS=docs)."""

from __future__ import annotations

import os
import shutil
import socket
import tempfile
import threading
from pathlib import Path

import pytest

from pwdsim.profiles.builtin import builtin_profiles

pytest.importorskip("starlette")
pytest.importorskip("uvicorn")
pytest.importorskip("ruamel.yaml")
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed "
                               "(pip install '.[test]')")
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
if not os.access(CHROMIUM, os.X_OK):
    pytest.skip("Chromium not found: install Debian's chromium (apt-get install chromium), "
                "as .ci/run does", allow_module_level=True)

from pwdsim.serve.app import create_app  # noqa: E402
from pwdsim.serve.server import server_for  # noqa: E402

#: Where the screenshots go: docs/ when PWDSIM_SCREENSHOTS=docs (to refresh docs/serve.md's
#: pictures), else a scratch folder, so that a test run leaves the source tree as it was.
DOCS = (Path(__file__).resolve().parent.parent / "docs"
        if os.environ.get("PWDSIM_SCREENSHOTS") == "docs"
        else Path(tempfile.gettempdir()) / "pwdsim-screenshots")
DOCS.mkdir(exist_ok=True)
TOKEN = "browser-test-token"
MCI = builtin_profiles()["mci"]
ROW = "    difficult: {relevant: 0.5, irrelevant: 0.18, none: 0.32}"
EDITED_ROW = "    difficult: {relevant: 0.3, irrelevant: 0.18, none: 0.52}"
CELL = "#f-responses-low-difficult-relevant"
VIEWPORT = {"width": 1400, "height": 1000}


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield browser
        browser.close()


class Served:
    """A server in a thread on a free loopback port, serving ``folder``."""

    def __init__(self, folder: Path, **app_kwargs):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(64)
        self.server = server_for(create_app(folder, TOKEN, **app_kwargs))
        self.thread = threading.Thread(target=self.server.run, kwargs={"sockets": [self.sock]},
                                       daemon=True)
        self.thread.start()
        self.url = f"http://127.0.0.1:{self.sock.getsockname()[1]}/?token={TOKEN}"

    def stop(self):
        self.server.should_exit = True
        self.thread.join(10)
        self.sock.close()


@pytest.fixture
def folder(tmp_path):
    shutil.copy(MCI, tmp_path / "mci.yaml")
    return tmp_path


@pytest.fixture
def page(browser, folder, request):
    """The page on ``mci.yaml``, every request outside the server refused and recorded."""
    served = Served(folder, initial="mci.yaml", **getattr(request, "param", {}))
    page = browser.new_page(viewport=VIEWPORT)
    page.outside = []
    errors = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))

    def only_loopback(route):
        if route.request.url.startswith(served.url.split("/?")[0]):
            route.continue_()
        else:
            page.outside.append(route.request.url)
            route.abort()

    page.route("**/*", only_loopback)
    page.goto(served.url)
    sync_api.expect(page.locator("#best-low")).to_have_text("[1.0, D]")
    yield page
    page.close()
    served.stop()
    assert errors == [], errors  # no script error on the page
    assert page.outside == []  # nothing asked of the network: the page works offline


def test_type_an_invalid_number_fix_it_see_the_optimum_change_and_save(page, folder):
    expect = sync_api.expect
    before = (folder / "mci.yaml").read_text()
    page.fill(CELL, "1.5")
    message = page.locator("#m-responses-low-difficult-relevant")
    expect(message).to_contain_text("out of range: it must be at most 1")
    expect(message).to_contain_text("Error")  # a word and a symbol, not a colour alone
    expect(page.locator(CELL)).to_have_attribute("aria-invalid", "true")
    expect(page.locator("#status")).to_contain_text("out of range")  # announced (aria-live)
    expect(page.locator("#solutions")).to_contain_text("fix the errors first")
    page.screenshot(path=DOCS / "serve-error.png", full_page=True)

    page.fill(CELL, "0.3")
    expect(page.locator("#best-low")).to_have_text("[1.0, M]")
    expect(message).to_be_empty()
    expect(page.locator(CELL)).not_to_have_attribute("aria-invalid", "true")
    expect(page.locator("#none-responses-low-difficult")).to_have_text("0.52")
    expect(page.locator("#summary")).to_contain_text("no problems")
    page.screenshot(path=DOCS / "serve-form.png", full_page=True)

    page.click("#save")
    expect(page.locator("#save-message")).to_contain_text("Saved mci.yaml: it validates.")
    after = (folder / "mci.yaml").read_text()
    changed = [(a, b) for a, b in zip(before.splitlines(), after.splitlines()) if a != b]
    assert changed == [(ROW, EDITED_ROW)]
    assert len(after.splitlines()) == len(before.splitlines())
    assert after.splitlines()[:2] == before.splitlines()[:2]  # the comments

    from pwdsim.profiles.check import check_file

    report = check_file(folder / "mci.yaml")
    assert report.diagnostics == [] and report.profile.level("low").rates("difficult").triple() \
        == pytest.approx((0.3, 0.18, 0.52))


def test_a_file_changed_on_disk_meanwhile_is_not_overwritten(page, folder):
    expect = sync_api.expect
    page.fill(CELL, "0.3")
    expect(page.locator("#best-low")).to_have_text("[1.0, M]")
    elsewhere = (folder / "mci.yaml").read_text().replace("relevant: 0.75,", "relevant: 0.74,")
    (folder / "mci.yaml").write_text(elsewhere)
    page.click("#save")
    conflict = page.locator("#conflict")
    expect(conflict).to_be_visible()
    expect(conflict).to_contain_text("changed on disk since it was opened")
    expect(page.locator("#reload")).to_be_focused()
    assert (folder / "mci.yaml").read_text() == elsewhere
    page.screenshot(path=DOCS / "serve-conflict.png", full_page=True)

    page.keyboard.press("Enter")  # the reload button, with the keyboard
    expect(conflict).to_be_hidden()
    expect(page.locator("#f-responses-low-easy-relevant")).to_have_value("0.74")
    expect(page.locator(CELL)).to_have_value("0.5")


def test_new_from_a_built_in_user_by_keyboard_then_paste_rows_from_a_spreadsheet(page, folder):
    expect = sync_api.expect
    page.focus("#new-name")
    page.keyboard.type("mrs-k")
    page.keyboard.press("Enter")  # submits the form: from the default, moderate
    expect(page.locator("#form-heading")).to_have_text("Profile mrs-k.yaml")
    expect(page.locator("#profiles")).to_contain_text("mrs-k.yaml")
    assert (folder / "mrs-k.yaml").is_file()

    # Two rows of relevant, irrelevant and none, as a spreadsheet copies them.
    page.evaluate("""() => {
        const data = new DataTransfer();
        data.setData("text/plain", "0.5\\t0.3\\t0.2\\n0.4\\t0.35\\t0.25\\n");
        const cell = document.getElementById("f-responses-low-easy-relevant");
        cell.focus();
        cell.dispatchEvent(new ClipboardEvent("paste", {clipboardData: data, bubbles: true,
                                                        cancelable: true}));
    }""")
    expect(page.locator("#f-responses-low-easy-irrelevant")).to_have_value("0.3")
    expect(page.locator("#f-responses-low-moderate-relevant")).to_have_value("0.4")
    expect(page.locator("#f-responses-low-moderate-irrelevant")).to_have_value("0.35")
    expect(page.locator("#status")).to_contain_text("pasted 4 values")
    expect(page.locator("#summary")).to_be_visible()
    page.keyboard.press("Control+s")
    expect(page.locator("#save-message")).to_contain_text("Saved mrs-k.yaml")

    from pwdsim.profiles.check import load_profile

    saved = load_profile(folder / "mrs-k.yaml")
    assert saved.level("low").rates("moderate").triple() == pytest.approx((0.4, 0.35, 0.25))
    assert "# A pwdsim user profile, started from 'moderate'." in (folder / "mrs-k.yaml").read_text()


def _small_training():
    from pwdsim.sim.settings_file import load_settings

    return {"train_settings": load_settings(None, epochs=25)}  # 100 replicas, fewer epochs


@pytest.mark.parametrize("page", [_small_training()], indirect=True)
def test_train_shows_progress_then_curves_and_shares(page):
    expect = sync_api.expect
    page.click("#train")
    expect(page.locator("#train-status")).to_contain_text("Trained 100 replicas of q-learning",
                                                          timeout=120_000)
    for level in ("high", "medium", "low"):
        block = page.locator(f"#trained-{level}")
        expect(block).to_contain_text("% of replicas")
        expect(block.locator("svg")).to_have_count(2)
    value = page.eval_on_selector("#train-progress", "p => [p.value, p.max]")
    assert value[0] == value[1] == 3 * 100 * 25
    page.screenshot(path=DOCS / "serve-train.png", full_page=True)


def test_a_range_typed_into_a_cell_unsettles_the_recommendation_and_says_so(page):
    expect = sync_api.expect
    low = page.locator("#rec-low")
    expect(low).to_contain_text("Settled: the numbers are exact (no ranges), so the "
                                "recommendation is the best follow-up, [1.0, D]. Ask a difficult "
                                "question after every answer.")
    expect(page.locator("#rec-status")).to_be_empty()  # opening a file announces no change
    page.fill(CELL, "0.45..0.55")  # a text input: the range is typed as it is written
    expect(page.locator(CELL)).to_have_value("0.45..0.55")
    expect(low).to_contain_text("⚠ Not settled: [1.0, D] is best in")  # a word and a symbol
    share = page.locator("#share-low").inner_text()
    # Below the 0.9 settled share: 74% with 1,000 draws and seed 0 (tests/test_serve_api.py
    # checks the page's numbers are pwdsim recommend's exactly).
    assert share == "74%", share
    expect(low).to_contain_text("Not settled: asking a difficult question after every answer "
                                "is best in only 74%")
    expect(page.locator("#rec-high")).to_contain_text("Settled")
    expect(page.locator("#rec-high")).not_to_contain_text("Not settled")
    expect(page.locator("#rec-note")).to_contain_text(
        "pwdsim recommend mci.yaml --draws 1000 --seed 0 gives the same")
    expect(page.locator("#none-responses-low-difficult")).to_have_text("the rest")
    expect(page.locator("#summary")).to_contain_text("no errors")  # none left out of the row
    expect(page.locator("#rec-status")).to_have_text(  # announced, and only the change
        "Recommendation now Low engagement: not settled, [1.0, D] best in 74% of the drawn "
        "profiles.")
    page.screenshot(path=DOCS / "serve-recommend.png", full_page=True)

    page.fill(CELL, "0.5")  # back to the exact number: settled again, announced
    expect(low).to_contain_text("Settled: the numbers are exact")
    expect(page.locator("#rec-status")).to_have_text(
        "Recommendation now Low engagement: settled, [1.0, D].")


def test_a_profile_with_sessions_is_told_plainly_why_it_has_no_recommendation(page, folder):
    expect = sync_api.expect
    shutil.copy(MCI.parent / "sessions" / "mci-sessions.yaml", folder / "with-sessions.yaml")
    page.evaluate("openProfile('with-sessions.yaml')")  # as a click in the list would
    expect(page.locator("#form-heading")).to_have_text("Profile with-sessions.yaml")
    expect(page.locator("#dynamics")).to_be_visible()
    expect(page.locator("#best-low")).to_have_text("[1.0, D]")  # the one-step optimum stays
    # The plan of a whole session, in words: the numbers are exact, so one draw, the profile.
    plan = page.locator("#session-plan")
    expect(plan).to_contain_text("The first question of a session, engagement seen:",
                                 timeout=60_000)  # each draw solved exactly, the hidden too
    expect(plan).to_contain_text("at low engagement: Ask a moderate question after every answer "
                                 "([1.0, M]): best in 100% of the draws, settled.")
    expect(plan).to_contain_text("The robot that acts on the last outcome alone:")
    expect(page.locator("#rec-note")).to_contain_text(
        "pwdsim recommend with-sessions.yaml --draws 1 --seed 0 gives the same.")
    expect(page.locator(".recommendation .verdict")).to_have_count(0)
