"""The page's sensors section and its dynamics rows, saved as the user wrote them: a sensor's
rows edited with the same live checks as the dynamics rows and saved with the file's comments
(API and Chromium), and a number added to (or removed from) a ``{...}`` row spliced inside
its braces, so that the file's aligned columns and every other line stay as written."""

from __future__ import annotations

import difflib
import shutil

import pytest

from test_serve_api import client_for, opened  # noqa: F401
from test_serve_clinician import Page, browser, expect  # noqa: F401

from pwdsim.profiles.builtin import builtin_profiles
from pwdsim.serve import api

SESSIONS = builtin_profiles()["mci"].parent / "sessions"
CAMERA = SESSIONS / "moderate-camera-eeg.yaml"
CAREGIVER = SESSIONS / "moderate-caregiver.yaml"


def _changed(before: str, after: str) -> list[tuple[str, str]]:
    assert len(before.splitlines()) == len(after.splitlines())
    return [(a, b) for a, b in zip(before.splitlines(), after.splitlines(), strict=True) if a != b]


def _saved(tmp_path, source, edits):
    shutil.copy(source, tmp_path / "k.yaml")
    before = (tmp_path / "k.yaml").read_text()
    client = client_for(tmp_path)
    view = opened(client, "k.yaml")
    response = client.post("/api/save", json={"path": "k.yaml", "text": view["text"],
                                              "edits": edits, "sha256": view["sha256"],
                                              "mtime_ns": view["mtime_ns"]})
    assert response.status_code == 200, response.text
    return before, (tmp_path / "k.yaml").read_text(), response.json()


def test_a_number_added_to_a_dynamics_row_keeps_the_files_columns(tmp_path):
    before, after, answer = _saved(tmp_path, CAREGIVER, {
        "dynamics.engagement.high.no_follow_up.low": "0",
        "dynamics.engagement.medium.none.high": "0",
        "dynamics.engagement.low.relevant.easy.high": "0",
        "caregiver.otherwise.high": "0"})
    assert answer["validation"]["files"][0]["status"] == "ok"
    assert _changed(before, after) == [
        ("      no_follow_up: {high: 0.9, medium: 0.1}",
         "      no_follow_up: {high: 0.9, medium: 0.1, low: 0}"),
        ("      none:       {medium: 0.4, low: 0.6}",
         "      none:       {high: 0, medium: 0.4, low: 0.6}"),
        ("        easy:      {medium: 0.3, low: 0.7}",
         "        easy:      {high: 0, medium: 0.3, low: 0.7}"),
        # the comment after the row keeps its column: the spaces before it give way
        ("  otherwise: {medium: 0.5, low: 0.5}  # the engagement after a call nobody answered",
         "  otherwise: {high: 0, medium: 0.5, low: 0.5} # the engagement after a call nobody "
         "answered")]


def test_a_number_removed_from_a_row_leaves_the_rest_as_written(tmp_path):
    before, after, _ = _saved(tmp_path, CAREGIVER, {
        "dynamics.engagement.high.irrelevant.low": None,
        "dynamics.engagement.high.irrelevant.medium": "0.5",
        "caregiver.after.medium": None, "caregiver.after.high": "1"})
    assert _changed(before, after) == [
        ("      irrelevant: {high: 0.5, medium: 0.4, low: 0.1}",
         "      irrelevant: {high: 0.5, medium: 0.5}"),
        ("  after: {high: 0.6, medium: 0.4}     # the person's engagement after a visit",
         "  after: {high: 1}                    # the person's engagement after a visit")]


def test_a_sensors_rows_are_in_the_form_and_saved_with_the_comments(tmp_path):
    client = client_for(shutil.copy(CAMERA, tmp_path / "k.yaml").parent)
    form = opened(client, "k.yaml")["form"]
    assert [s["name"] for s in form["sensors"]] == ["camera", "eeg"]
    assert form["values"]["sensors.camera.reads.low.low"] == "0.75"
    assert form["values"]["sensors.eeg.when"] == "on-request"
    before, after, answer = _saved(tmp_path, CAMERA, {
        "sensors.camera.reads.low.high": "0.1", "sensors.camera.reads.low.low": "0.7",
        "sensors.eeg.cost": "0.1"})
    assert answer["validation"]["files"][0]["status"] == "ok"
    assert _changed(before, after) == [
        ("      low:    {high: 0.05, medium: 0.2, low: 0.75}",
         "      low:    {high: 0.1, medium: 0.2, low: 0.7}"),
        ("    cost: 0.05", "    cost: 0.1")]


def test_a_sensor_row_that_does_not_sum_to_1_is_named_as_a_clinician_names_it(tmp_path):
    shutil.copy(CAMERA, tmp_path / "k.yaml")
    client = client_for(tmp_path)
    view = opened(client, "k.yaml")
    checked = client.post("/api/check", json={"path": "k.yaml", "text": view["text"],
                                              "edits": {"sensors.camera.reads.low.high": "0.2"}})
    diagnostics = checked.json()["validation"]["files"][0]["diagnostics"]
    assert [d["where"] for d in diagnostics] == ["sensors.camera.reads.low"]
    assert checked.json()["places"]["sensors.camera.reads.low"] == \
        "Sensor camera: what it reads when the person is at low engagement"


@pytest.mark.parametrize("key", ["sensors.camera.reads.low.x", "sensors.camera.colour",
                                 "sensors.bad name.cost", "sensors.camera.reads.low"])
def test_a_field_no_sensor_has_is_refused(tmp_path, key):
    assert api.kind_of(tuple(key.split("."))) is None
    shutil.copy(CAMERA, tmp_path / "k.yaml")
    client = client_for(tmp_path)
    view = opened(client, "k.yaml")
    answer = client.post("/api/check", json={"path": "k.yaml", "text": view["text"],
                                             "edits": {key: "1"}})
    assert answer.status_code == 400


def test_the_sensors_are_edited_checked_and_saved_on_the_page(browser, tmp_path):  # noqa: F811
    shutil.copy(CAMERA, tmp_path / "k.yaml")
    before = (tmp_path / "k.yaml").read_text()
    wrapper = Page(browser, tmp_path, "k.yaml")
    try:
        page = wrapper.open()
        expect(page.locator("#sensors")).to_be_visible()
        cell = "#f-sensors-camera-reads-low-high"
        expect(page.locator(cell)).to_have_value("0.05")
        expect(page.locator("#f-sensors-eeg-when")).to_have_value("on-request")
        page.fill(cell, "0.1")  # the row now sums to 1.05
        box = page.locator("#m-sensors-camera-reads-low")
        expect(box).to_contain_text("Error")
        expect(box).to_contain_text("Sensor camera: what it reads when the person is at low "
                                    "engagement")
        expect(page.locator(cell)).to_have_attribute("aria-invalid", "true")
        expect(page.locator("#summary")).to_contain_text("1 error")
        page.fill("#f-sensors-camera-reads-low-low", "0.7")
        expect(box).to_be_empty()
        expect(page.locator("#summary")).to_contain_text("no problems")
        page.click("#save")
        expect(page.locator("#save-message")).to_contain_text("Saved k.yaml: it validates.")
        after = (tmp_path / "k.yaml").read_text()
        assert _changed(before, after) == [
            ("      low:    {high: 0.05, medium: 0.2, low: 0.75}",
             "      low:    {high: 0.1, medium: 0.2, low: 0.7}")]
        assert "# What the camera reads when the person is at each level" in after
    finally:
        wrapper.close()


def test_the_diff_helper_sees_a_difference():
    # _changed is what the tests above compare: it must report a changed line
    assert _changed("a\nb\n", "a\nc\n") == [("b", "c")]
    assert list(difflib.unified_diff(["a"], ["a"])) == []
