"""Sensors of engagement: the ``sensors`` section of a session profile, its checks, and how
``show``, ``new`` and the schema cover it (the solver's tests are in test_sensing.py)."""

from __future__ import annotations

import json

import pytest
from conftest import ROOT

import pwdsim

SESSIONS = ROOT / "users" / "sessions"
BOTH = (SESSIONS / "moderate-camera-eeg.yaml").read_text(encoding="utf-8")
TWO_LEVELS = """name: two
cognition: moderate
responses:
  high:
    easy:      {relevant: 0.8, irrelevant: 0.1, none: 0.1}
    moderate:  {relevant: 0.6, irrelevant: 0.2, none: 0.2}
    difficult: {relevant: 0.5, irrelevant: 0.2, none: 0.3}
  low:
    easy:      {relevant: 0.3, irrelevant: 0.1, none: 0.6}
    moderate:  {relevant: 0.2, irrelevant: 0.1, none: 0.7}
    difficult: {relevant: 0.1, irrelevant: 0.1, none: 0.8}
dynamics:
  turns: 2
  start: {high: 0.6, low: 0.4}
  engagement:
    high: {no_follow_up: {high: 1}, relevant: {high: 0.8, low: 0.2},
           irrelevant: {high: 0.5, low: 0.5}, none: {low: 1}}
    low: {no_follow_up: {high: 0.7, low: 0.3}, relevant: {high: 0.2, low: 0.8},
          irrelevant: {low: 1}, none: {low: 1}}
sensors:
  band:
    reads:
      high: {high: 0.7, low: 0.3}
      low: {high: 0.2, low: 0.8}
"""


def test_shipped_sensor_profiles_validate_and_say_where_their_numbers_come_from(run):
    for name in ("moderate-camera", "moderate-camera-eeg"):
        result = run("validate", "--strict", SESSIONS / f"{name}.yaml")
        assert result.exit_code == 0, result.stderr
        profile = pwdsim.load_profile(name)
        assert profile.sensors and all("illustrative" in s.source
                                       for s in profile.sensors.values())
    camera = pwdsim.load_profile("moderate-camera").sensors["camera"]
    rows = camera.rows(("high", "medium", "low"))
    start = (0.5, 0.3, 0.2)
    accuracy = sum(p * rows[e][e] for e, p in enumerate(start))
    assert 0.7 <= accuracy <= 0.8 and camera.when == "every-turn" and camera.cost == 0
    eeg = pwdsim.load_profile("moderate-camera-eeg").sensors["eeg"]
    assert eeg.when == "on-request" and eeg.cost > 0


def test_a_profile_without_sensors_has_none():
    assert pwdsim.load_profile("moderate-sessions").sensors is None


@pytest.mark.parametrize("edit, where, fragment", [
    (("camera:\n", "Camera_1:\n"), ":53:3:", "a sensor's name is letters, digits and '-'"),
    (("      low:    {high: 0.05, medium: 0.2, low: 0.75}\n", ""), ":57:5:",
     "missing the row of the low level"),
    (("{high: 0.05, medium: 0.2, low: 0.75}", "{high: 0.05, medium: 0.2, low: 0.7}"),
     ":60:15:", "sum to 0.95, not 1"),
    (("{high: 0.05, medium: 0.2, low: 0.75}", "{high: 0.05, medium: 0.2, lowest: 0.75}"),
     ":60:41:", "unknown key 'lowest'"),
    (("{high: 0.05, medium: 0.2, low: 0.75}", "{high: -0.05, medium: 0.3, low: 0.75}"),
     ":60:22:", "it must be at least 0"),
    (("{high: 0.05, medium: 0.2, low: 0.75}", "{high: lots, medium: 0.2, low: 0.75}"),
     ":60:22:", "expected a number, found the text 'lots'"),
    (("{high: 0.05, medium: 0.2, low: 0.75}", "{high: true, medium: 0.2, low: 0.75}"),
     ":60:22:", "expected a number"),
    (("cost: 0.05", "cost: -1"), ":69:11:", "it must be at least 0"),
    (("cost: 0.05", "cost: free"), ":69:11:", "expected a number, found the text 'free'"),
    (("when: on-request", "when: sometimes"), ":70:11:", "use one of every-turn, on-request"),
    (("    reads:\n      high:   {high: 0.9", "    read:\n      high:   {high: 0.9"), ":63:3:",
     "missing required key 'reads'"),
    (("      high:   {high: 0.8, medium: 0.15, low: 0.05}\n",
      "      high:   {high: 0.8, medium: 0.15, low: 0.05}\n      higher: {high: 1}\n"),
     ":59:7:", "unknown key 'higher'"),
    (("cost: 0\n", "cost: 0\n    price: 2\n"), ":62:5:", "unknown key 'price'"),
])
def test_every_sensor_mistake_is_an_error_at_its_line(run, write, edit, where, fragment):
    assert edit[0] in BOTH
    path = write(BOTH.replace(*edit, 1), "bad.yaml")
    result = run("validate", path)
    assert result.exit_code == 1
    lines = [line for line in result.stderr.splitlines() if ": error: " in line]
    assert any(line.startswith(f"{path}{where}") and fragment in line for line in lines), lines


def test_sensor_rows_need_the_profiles_levels_and_sessions(run, write):
    result = run("validate", write(TWO_LEVELS, "two.yaml"))
    assert result.exit_code == 0, result.stderr
    medium_row = write(TWO_LEVELS.replace("      low: {high: 0.2, low: 0.8}\n",
                                          "      low: {high: 0.2, low: 0.8}\n"
                                          "      medium: {low: 1}\n"), "m.yaml")
    result = run("validate", medium_row)
    assert result.exit_code == 1
    assert f"{medium_row}:25:7: error: sensors.band.reads.medium: the profile has no medium" \
        in result.stderr
    reads_medium = write(TWO_LEVELS.replace("high: {high: 0.7, low: 0.3}",
                                            "high: {high: 0.7, medium: 0.3}"), "r.yaml")
    result = run("validate", reads_medium)
    assert result.exit_code == 1
    assert f"{reads_medium}:23:25: error: sensors.band.reads.high.medium: reads medium" \
        in result.stderr
    empty = write(TWO_LEVELS[:TWO_LEVELS.index("sensors:")] + "sensors: {}\n", "e.yaml")
    result = run("validate", empty)
    assert result.exit_code == 1 and f"{empty}:20:1: error: sensors: give at least one" \
        in result.stderr
    one_step = TWO_LEVELS[:TWO_LEVELS.index("dynamics:")] + TWO_LEVELS[
        TWO_LEVELS.index("sensors:"):]
    path = write(one_step, "o.yaml")
    result = run("validate", path)
    assert result.exit_code == 1
    assert f"{path}:12:1: error: sensors: sensors read engagement as it changes in sessions" \
        in result.stderr


def test_show_prints_each_sensor_as_a_table_and_in_json(run):
    result = run("show", "moderate-camera-eeg")
    assert result.exit_code == 0, result.stderr
    assert "sensor camera: what it reads" in result.stdout
    assert "read when the robot asks, costs 0.05 a reading" in result.stdout
    document = json.loads(run("show", "moderate-camera", "--json").stdout)
    assert document["sensors"]["camera"]["reads"]["low"] == {"high": 0.05, "medium": 0.2,
                                                             "low": 0.75}
    assert document["sensors"]["camera"]["when"] == "every-turn"


@pytest.mark.parametrize("args", [(), ("--from", "moderate-camera-eeg"), ("--from", "severe")])
def test_new_with_sensors_writes_a_commented_section_that_validates(run, tmp_path, args):
    out = tmp_path / "mine.yaml"
    result = run("new", "mine", "--sensors", "--out", out, *args)
    assert result.exit_code == 0, result.stderr
    text = out.read_text(encoding="utf-8")
    assert "sensors:" in text and "dynamics:" in text and "the camera says low 3 times in 4" in text
    assert run("validate", out).exit_code == 0
    profile = pwdsim.load_profile(out)
    assert profile.sensors
    if args:
        base = pwdsim.load_profile(args[1])
        if base.sensors:
            assert profile.sensors == base.sensors


def test_the_schema_describes_the_sensors_section():
    from pwdsim.profiles.schema import profile_schema

    schema = profile_schema()
    sensors = schema["properties"]["sensors"]
    assert sensors["propertyNames"]["pattern"] == "^[A-Za-z0-9][A-Za-z0-9-]*$"
    assert schema["definitions"]["Sensor"]["properties"]["when"]["enum"] == ["every-turn",
                                                                            "on-request"]
