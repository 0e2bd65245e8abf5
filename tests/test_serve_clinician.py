"""The page as a clinician meets it, in Debian's Chromium (as tests/test_serve_browser.py):
a failed request is named where it matters and never taken for success, the list and the form
agree (the folder's cohort warnings included), phones and tablets without sideways scrolling,
Enter moving between cells. Server errors are injected with Playwright's route interception."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from test_serve_browser import CELL, CHROMIUM, DOCS, MCI, Served, sync_api  # noqa: F401

USERS = MCI.parent
SHIPPED = sorted([*USERS.glob("*.yaml"), *(USERS / "sessions").glob("*.yaml")])
expect = sync_api.expect


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield browser
        browser.close()


class Page:
    """A page on a served folder, every request outside the server refused and recorded, and
    no script error allowed."""

    def __init__(self, browser, folder: Path, initial: str | None, width: int = 1400, **kwargs):
        self.served = Served(folder, initial=initial, **kwargs)
        self.page = browser.new_page(viewport={"width": width, "height": 900})
        self.outside: list[str] = []
        self.errors: list[str] = []
        self.page.on("pageerror", lambda exc: self.errors.append(str(exc)))
        base = self.served.url.split("/?")[0]

        def only_loopback(route):
            if route.request.url.startswith(base):
                route.continue_()
            else:
                self.outside.append(route.request.url)
                route.abort()

        self.page.route("**/*", only_loopback)

    def open(self):
        self.page.goto(self.served.url)
        return self.page

    def close(self):
        self.page.close()
        self.served.stop()
        assert self.errors == [], self.errors
        assert self.outside == []


@pytest.fixture
def folder(tmp_path):
    shutil.copy(MCI, tmp_path / "mci.yaml")
    return tmp_path


@pytest.fixture
def mci_page(browser, folder):
    wrapper = Page(browser, folder, "mci.yaml")
    yield wrapper
    wrapper.close()


def _fail_with(route, *_, status=500, body="Internal Server Error", kind="text/plain"):
    route.fulfill(status=status, body=body, content_type=kind)


# ---- 1. the page never claims what it did not check -------------------------------------------


def test_a_failed_check_is_named_and_nothing_stays_claimed(mci_page, folder):
    page = mci_page.open()
    expect(page.locator("#rec-low")).to_contain_text("Settled: the numbers are exact")
    page.route("**/api/check", _fail_with)
    page.fill(CELL, "0.45..0.55")
    summary = page.locator("#summary")
    expect(summary).to_contain_text('Could not check the profile: the server said "Internal '
                                    'Server Error" (status 500)')
    expect(page.locator("#main")).not_to_contain_text("no problems")
    expect(page.locator("#solutions")).not_to_contain_text("Settled")
    expect(page.locator("#solutions")).to_contain_text("could not be checked")
    expect(page.locator("#train")).to_be_disabled()
    expect(page.locator("#status")).to_contain_text("Could not check")  # announced
    expect(page.locator("#profiles [data-path='mci.yaml'] .badge")).to_have_text("✕ not checked")

    # The save checks the file as saved, and only that check lets it say "validates".
    page.click("#save")
    expect(page.locator("#save-message")).to_contain_text(
        "Saved mci.yaml: it validates, with warnings.")
    expect(summary).to_contain_text("no errors, 1 warning")
    assert 'relevant: "0.45..0.55"' in (folder / "mci.yaml").read_text()


def test_a_check_that_gets_no_answer_says_the_server_did_not_answer(mci_page):
    page = mci_page.open()
    expect(page.locator("#best-low")).to_have_text("[1.0, D]")
    page.route("**/api/check", lambda route: route.abort())
    page.fill(CELL, "0.3")
    expect(page.locator("#summary")).to_contain_text("the server did not answer")
    expect(page.locator("#best-low")).to_have_count(0)  # the old optimum is not left standing


def test_a_failed_recommendation_is_named_at_each_level(mci_page):
    page = mci_page.open()
    expect(page.locator("#rec-low")).to_contain_text("Settled")
    page.route("**/api/recommend", lambda route: _fail_with(
        route, body='{"error": "worker died"}', kind="application/json"))
    page.fill(CELL, "0.45..0.55")
    expect(page.locator("#rec-note")).to_contain_text(
        'Could not compute the recommendation: the server said "worker died" (status 500)')
    expect(page.locator(".recommendation .verdict")).to_have_count(0)
    expect(page.locator("#rec-low")).to_contain_text("No recommendation")
    expect(page.locator("#rec-status")).to_contain_text("Could not compute")
    expect(page.locator("#best-low")).to_have_text("[1.0, D]")  # the check itself succeeded


def test_a_failed_save_says_not_saved_and_keeps_the_edits(mci_page, folder):
    page = mci_page.open()
    before = (folder / "mci.yaml").read_text()
    page.route("**/api/save", lambda route: _fail_with(
        route, body='{"error": "the disk is full"}', kind="application/json"))
    page.fill(CELL, "0.3")
    expect(page.locator("#best-low")).to_have_text("[1.0, M]")
    page.click("#save")
    message = page.locator("#save-message")
    expect(message).to_contain_text('Not saved: the server said "the disk is full" (status 500)')
    expect(message).not_to_contain_text("validates")
    expect(page.locator(CELL)).to_have_value("0.3")
    assert (folder / "mci.yaml").read_text() == before


def test_a_failed_training_start_and_a_lost_progress_are_named(mci_page):
    page = mci_page.open()
    expect(page.locator("#best-low")).to_have_text("[1.0, D]")
    page.route("**/api/train", _fail_with)
    page.click("#train")
    expect(page.locator("#train-status")).to_contain_text(
        'Not trained: the server said "Internal Server Error" (status 500)')
    page.unroute("**/api/train", _fail_with)
    page.route(re.compile(r".*/api/train/[0-9a-f]+$"), lambda route: _fail_with(
        route, status=502, body="<html><body><h1>502 Bad Gateway</h1></body></html>",
        kind="text/html"))
    page.click("#train")
    expect(page.locator("#train-status")).to_contain_text(
        'could not follow its progress: the server said "502 Bad Gateway" (status 502)')
    expect(page.locator("#train")).to_be_enabled()
    expect(page.locator("#train-status")).not_to_contain_text("Trained")


# ---- the list and the form agree; warnings at their cells ------------------------------------


def _counts(text: str) -> tuple[int, int]:
    errors = re.search(r"(\d+) errors?", text)
    warnings = re.search(r"(\d+) warnings?", text)
    return (int(errors.group(1)) if errors else 0, int(warnings.group(1)) if warnings else 0)


def _agree(page, name: str) -> tuple[int, int]:
    page.evaluate(f"openProfile({name!r})")
    expect(page.locator("#form-heading")).to_have_text(f"Profile {name}")
    summary = page.locator("#summary").inner_text()
    badge = page.locator(f"#profiles [data-path='{name}'] .badge").inner_text()
    counts = _counts(summary)
    assert _counts(badge) == counts, (name, badge, summary)
    shown = (page.locator("#main .msg.error").count(), page.locator("#main .msg.warning").count())
    assert shown == counts, (name, shown, summary)  # each one shown in the form
    return counts


def test_the_list_and_the_form_agree_for_every_shipped_profile(browser, tmp_path):
    for path in SHIPPED:
        shutil.copy(path, tmp_path / path.name)
    wrapper = Page(browser, tmp_path, None)
    try:
        page = wrapper.open()
        expect(page.locator("#profiles button")).to_have_count(len(SHIPPED))
        found = {path.name: _agree(page, path.name) for path in SHIPPED}
        # The paper's own tables break cognition-irrelevant: some shipped profiles warn.
        assert any(w for _, w in found.values()), found
        assert all(e == 0 for e, _ in found.values()), found
    finally:
        wrapper.close()


MRS_K = MCI.read_text().replace("name: mci", "name: mrs-k").replace(
    "cognition: mci", "cognition: severe")


def test_mrs_k_cohort_warnings_are_shown_at_their_cells(browser, tmp_path):
    """Mrs K, severe cognition, answers as the mci user: against moderate.yaml in her folder
    she answers relevantly more often (cognition-relevant), which `pwdsim validate FOLDER`
    warns about; the form shows each warning at its cell, as the list counts them."""
    (tmp_path / "mrs-k.yaml").write_text(MRS_K)
    shutil.copy(USERS / "moderate.yaml", tmp_path / "moderate.yaml")
    wrapper = Page(browser, tmp_path, "mrs-k.yaml")
    try:
        page = wrapper.open()
        expect(page.locator("#form-heading")).to_have_text("Profile mrs-k.yaml")
        errors, warnings = _agree(page, "mrs-k.yaml")
        assert errors == 0 and warnings >= 9
        box = page.locator("#m-responses-high-easy-relevant")
        expect(box).to_contain_text("Warning")
        expect(box).to_contain_text("High engagement, easy question, relevant answers: relevant "
                                    "rate 0.9 is higher than 0.7 of moderate")
        expect(box).to_contain_text("[rule cognition-relevant]")
        expect(page.locator("#f-responses-high-easy-relevant")).to_have_class(re.compile("has-warning"))
        # an edit that ends a warning: the form and the list follow it together
        low = page.locator("#m-responses-low-difficult-relevant")
        expect(low).to_contain_text("cognition-relevant")
        page.fill(CELL, "0.08")  # low engagement, difficult: no more than moderate's 0.08
        expect(low).to_be_empty()
        expect(page.locator("#profiles [data-path='mrs-k.yaml'] .badge")).to_have_text(
            f"! {warnings - 1} warnings (not saved)")
        expect(page.locator("#summary")).to_contain_text(f"{warnings - 1} warnings")
    finally:
        wrapper.close()


# ---- 2. phones and tablets --------------------------------------------------------------------


@pytest.mark.parametrize("width", [375, 768])
def test_no_sideways_scroll_big_targets_and_enter_moves_on(browser, folder, width):
    before = (folder / "mci.yaml").read_text()
    wrapper = Page(browser, folder, "mci.yaml", width=width)
    try:
        page = wrapper.open()
        expect(page.locator("#best-low")).to_have_text("[1.0, D]")
        page.fill(CELL, "1.5")  # errors showing, with their long messages
        page.fill("#f-responses-high-easy-irrelevant", "abc")
        page.fill("#f-name", "Mrs K with a name far too long to be a profile name at all")
        expect(page.locator("#summary")).to_contain_text("3 errors")
        sizes = page.evaluate("[document.documentElement.scrollWidth, "
                              "document.documentElement.clientWidth]")
        assert sizes[0] <= sizes[1], sizes
        small = page.evaluate("""() => [...document.querySelectorAll(
                "input, select, button, summary")].filter((e) => e.offsetParent !== null)
            .map((e) => [e.id || e.textContent.trim().slice(0, 20), e.getBoundingClientRect()])
            .filter(([, r]) => r.height < 44 || r.width < 44).map(([n, r]) => [n, r.width, r.height])""")
        assert small == [], small
        page.screenshot(path=DOCS / f"serve-{'phone' if width < 500 else 'tablet'}.png",
                        full_page=True)

        # Enter moves to the next cell, and never saves
        page.focus("#f-responses-low-easy-relevant")
        page.keyboard.press("Enter")
        expect(page.locator("#f-responses-low-easy-irrelevant")).to_be_focused()
        page.keyboard.press("Enter")
        expect(page.locator("#f-responses-low-moderate-relevant")).to_be_focused()
        page.keyboard.press("Shift+Enter")
        expect(page.locator("#f-responses-low-easy-irrelevant")).to_be_focused()
        page.focus("#f-name")
        page.keyboard.press("Enter")
        expect(page.locator("#f-cognition")).to_be_focused()
        page.wait_for_timeout(400)
        expect(page.locator("#save-message")).to_be_empty()
        assert (folder / "mci.yaml").read_text() == before

        # a session profile's dynamics tables and session plan fit too
        shutil.copy(USERS / "sessions" / "mci-sessions.yaml", folder / "s.yaml")
        page.evaluate("edits = {}; openProfile('s.yaml')")
        expect(page.locator("#session-plan")).to_be_visible(timeout=60_000)  # solved exactly
        page.fill("#f-dynamics-engagement-high-relevant-easy-high", "0.9")
        expect(page.locator("#summary")).to_contain_text("1 error")
        sizes = page.evaluate("[document.documentElement.scrollWidth, "
                              "document.documentElement.clientWidth]")
        assert sizes[0] <= sizes[1], sizes
    finally:
        wrapper.close()


# ---- 4. waivers, decimal commas -----------------------------------------------------------------

REASON = "She answers the harder questions more readily: they interest her"


def test_a_waiver_is_authored_in_the_page_and_saved_with_its_reason(mci_page, folder):
    page = mci_page.open()
    expect(page.locator("#best-low")).to_have_text("[1.0, D]")
    page.fill("#f-responses-low-moderate-irrelevant", "0.1")
    page.fill("#f-responses-low-moderate-relevant", "0.78")  # above easy's 0.75
    box = page.locator("#m-responses-low-moderate-relevant")
    expect(box).to_contain_text("Low engagement, moderate question, relevant answers: relevant "
                                "rate 0.78 is higher than 0.75 for easy questions")
    expect(page.locator("#summary")).to_contain_text("error")
    box.locator("button.waive").first.click()
    waiver = page.locator("#f-waivers-difficulty-order")
    expect(waiver).to_be_focused()
    page.keyboard.type(REASON)
    expect(page.locator("#summary")).to_have_text("✓ no problems: the profile is valid; 1 rule "
                                                  "waived")
    expect(page.locator("#m-waivers-difficulty-order")).to_contain_text("Waived")
    expect(page.locator("#m-waivers-difficulty-order")).to_contain_text(REASON)
    expect(page.locator("#waivers-summary")).to_have_text(
        "Rules this person really breaks (waivers): difficulty-order")
    expect(page.locator("#best-low")).to_be_visible()
    page.screenshot(path=DOCS / "serve-waiver.png", full_page=True)
    page.click("#save")
    expect(page.locator("#save-message")).to_contain_text("Saved mci.yaml: it validates")
    text = (folder / "mci.yaml").read_text()
    assert f'waivers:\n  difficulty-order: "{REASON}"\n' in text  # quoted: it has a colon
    assert text.startswith("# yaml-language-server")  # the comments kept

    from pwdsim.profiles.check import check_file

    report = check_file(folder / "mci.yaml")
    assert report.errors == [] and {d.severity for d in report.diagnostics} == {"waived"}
    assert REASON in report.diagnostics[0].message


def _paste(page, cell: str, text: str):
    page.evaluate("""([id, text]) => {
        const data = new DataTransfer();
        data.setData("text/plain", text);
        const cell = document.getElementById(id);
        cell.focus();
        cell.dispatchEvent(new ClipboardEvent("paste", {clipboardData: data, bubbles: true,
                                                        cancelable: true}));
    }""", [cell, text])


@pytest.mark.parametrize("block, note", [
    ("relevant\tirrelevant\n0,7\t0,15\n0,6\t0,2\n", "read decimal commas"),
    ("70%\t15%\n60%\t20%\n", "read the numbers as percentages"),
    ("70\t15\r\n60\t20\r\n", "read the numbers as percentages"),
])
def test_decimal_commas_and_percentages_pasted_are_read_as_import_reads_them(mci_page, block,
                                                                              note):
    page = mci_page.open()
    expect(page.locator("#best-low")).to_have_text("[1.0, D]")
    _paste(page, "f-responses-low-easy-relevant", block)
    expect(page.locator("#f-responses-low-easy-relevant")).to_have_value("0.7")
    expect(page.locator("#f-responses-low-easy-irrelevant")).to_have_value("0.15")
    expect(page.locator("#f-responses-low-moderate-relevant")).to_have_value("0.6")
    expect(page.locator("#f-responses-low-moderate-irrelevant")).to_have_value("0.2")
    expect(page.locator("#save-message")).to_contain_text(note)  # said, and announced
    expect(page.locator("#summary")).to_contain_text("no problems")


def test_one_number_with_a_decimal_comma_pasted_into_a_cell_is_read(mci_page):
    page = mci_page.open()
    expect(page.locator("#best-low")).to_have_text("[1.0, D]")
    _paste(page, "f-responses-low-difficult-relevant", "0,3")
    expect(page.locator(CELL)).to_have_value("0.3")
    expect(page.locator("#best-low")).to_have_text("[1.0, M]")


# ---- 5. the plan for the care team ---------------------------------------------------------------


def test_the_plan_button_opens_the_one_page_plan_of_the_form_as_it_stands(browser, mci_page):
    page = mci_page.open()
    expect(page.locator("#best-low")).to_have_text("[1.0, D]")
    page.fill(CELL, "0.3")
    expect(page.locator("#best-low")).to_have_text("[1.0, M]")
    with page.expect_popup() as popup:
        page.click("#plan")
    plan = popup.value
    plan.wait_for_load_state()
    expect(plan.locator("h1")).to_have_text("Conversation plan for Simulated user 2, mild "
                                            "cognitive impairment")
    expect(plan.locator(".level").nth(2)).to_contain_text("Ask a moderate question after every "
                                                         "answer.")  # the edit, unsaved
    import re as _re

    # printed as a page of its own (a popup window's own size can add a blank second page in
    # headless Chromium's print; test_care_plan.py prints every shipped plan the same way)
    printed = browser.new_page()
    printed.set_content(plan.content())
    assert len(_re.findall(rb"/Type\s*/Page(?![s\w])", printed.pdf(format="A4"))) == 1
    printed.close()
    plan.close()
    page.route("**/api/report", _fail_with)
    page.click("#plan")
    expect(page.locator("#save-message")).to_contain_text('No plan: the server said "Internal '
                                                          'Server Error" (status 500)')


# ---- 6. sessions -----------------------------------------------------------------------------------

SESSIONS = USERS / "sessions" / "mci-sessions.yaml"
EASY_ROW = "        easy:      {high: 0.85, medium: 0.15}"


def test_a_session_profiles_dynamics_are_edited_checked_and_saved_with_comments(browser, tmp_path):
    shutil.copy(SESSIONS, tmp_path / "mci-sessions.yaml")
    before = (tmp_path / "mci-sessions.yaml").read_text()
    wrapper = Page(browser, tmp_path, "mci-sessions.yaml")
    try:
        page = wrapper.open()
        expect(page.locator("#best-low")).to_have_text("[1.0, D]")
        high = "#f-dynamics-engagement-high-relevant-easy-high"
        expect(page.locator(high)).to_have_value("0.85")
        expect(page.locator("#f-dynamics-start-low")).to_have_value("0.2")
        expect(page.locator("#f-dynamics-turns")).to_have_value("20")
        page.fill(high, "0.9")  # the row now sums to 1.05
        box = page.locator("#m-dynamics-engagement-high-relevant-easy")
        expect(box).to_contain_text("Error")
        expect(box).to_contain_text("Sessions: from high engagement, after a relevant answer to an "
                                    "easy question")
        expect(page.locator("#summary")).to_contain_text("1 error")
        page.screenshot(path=DOCS / "serve-sessions.png", full_page=True)
        page.fill("#f-dynamics-engagement-high-relevant-easy-medium", "0.1")
        expect(box).to_be_empty()
        expect(page.locator("#summary")).to_contain_text("no problems")
        page.click("#save")
        expect(page.locator("#save-message")).to_contain_text("Saved mci-sessions.yaml: it validates.")
        after = (tmp_path / "mci-sessions.yaml").read_text()
        changed = [(a, b) for a, b in zip(before.splitlines(), after.splitlines(), strict=True)
                   if a != b]
        assert changed == [(EASY_ROW, "        easy:      {high: 0.9, medium: 0.1}")]
        from pwdsim.profiles.check import load_profile

        saved = load_profile(tmp_path / "mci-sessions.yaml")
        assert saved.dynamics is not None and saved.dynamics.turns == 20
    finally:
        wrapper.close()


# ---- 7. the caregiver ------------------------------------------------------------------------------

CAREGIVER = USERS / "sessions" / "moderate-caregiver.yaml"


def test_the_caregiver_and_safety_fields_are_edited_checked_and_saved(browser, tmp_path):
    shutil.copy(CAREGIVER, tmp_path / "k.yaml")
    before = (tmp_path / "k.yaml").read_text()
    wrapper = Page(browser, tmp_path, "k.yaml")
    try:
        page = wrapper.open()
        expect(page.locator("#caregiver")).to_be_visible()
        expect(page.locator("#f-caregiver-comes")).to_have_value("0.9")
        expect(page.locator("#f-caregiver-after-high")).to_have_value("0.6")
        expect(page.locator("#f-safety-low_turns")).to_have_value("3")
        page.fill("#f-caregiver-comes", "1.2")
        box = page.locator("#m-caregiver-comes")
        expect(box).to_contain_text("Caregiver: the chance they come when called: 1.2 is out of "
                                    "range")
        page.fill("#f-caregiver-comes", "0.8")
        expect(box).to_be_empty()
        expect(page.locator("#summary")).not_to_contain_text("error")
        page.click("#save")
        expect(page.locator("#save-message")).to_contain_text("Saved k.yaml")
        after = (tmp_path / "k.yaml").read_text()
        changed = [(a, b) for a, b in zip(before.splitlines(), after.splitlines(), strict=True)
                   if a != b]
        assert changed == [("  comes: 0.9                          # the chance the caregiver "
                            "comes when called", "  comes: 0.8                          # the "
                            "chance the caregiver comes when called")]
    finally:
        wrapper.close()
