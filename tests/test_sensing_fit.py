"""Logs with sensor columns, and the fit that takes readings as evidence of engagement."""

from __future__ import annotations

import math

import pwdsim
from pwdsim.data.fitted import fit_log
from pwdsim.data.logs import read_log
from pwdsim.data.simulate import simulated_log


def _log(tmp_path, profile, sessions, seed, blank=True):
    settings = pwdsim.Settings(seed=seed)
    text, _ = simulated_log(profile, settings, sessions, engagement=not blank)
    path = tmp_path / "log.csv"
    path.write_text(text, encoding="utf-8")
    return path, settings


def test_simulate_writes_a_column_per_sensor_and_the_same_sessions(tmp_path):
    camera = pwdsim.load_profile("moderate-camera-eeg")
    plain = pwdsim.load_profile("moderate-sessions")
    with_sensors, settings = _log(tmp_path, camera, 5, 3, blank=False)
    rows = list(read_log(with_sensors, settings.rates, sensors=("camera", "eeg")).rows())
    text, _ = simulated_log(plain, settings, 5)
    assert with_sensors.read_text().splitlines()[0].endswith("response,camera,eeg")
    bare = [line.split(",")[2:] for line in text.splitlines()[1:]]
    assert [line.split(",")[2:8] for line in with_sensors.read_text().splitlines()[1:]] == bare
    assert all(r.readings[0] in ("high", "medium", "low") and r.readings[1] is None
               for r in rows)
    # The camera reads the true level about as often as its rows say (0.7-0.8 at each level):
    right = sum(r.readings[0] == r.engagement for r in rows) / len(rows)
    assert 0.5 < right < 0.95


def test_a_bad_reading_is_an_error_at_its_cell(tmp_path, run):
    path, settings = _log(tmp_path, pwdsim.load_profile("moderate-camera"), 1, 0)
    lines = path.read_text().splitlines()
    lines[2] = lines[2].rsplit(",", 1)[0] + ",sleepy"
    path.write_text("\n".join(lines) + "\n")
    result = run("fit", path, "--name", "f", "--cognition", "moderate", "--out",
                 tmp_path / "f.yaml", "--sensors", "moderate-camera")
    assert result.exit_code == 1
    assert f"{path}:3:9: error: camera: unknown reading 'sleepy'" in result.stderr


def test_fit_with_the_cameras_rows_recovers_every_cell(tmp_path):
    """On 200 sessions of moderate-camera with engagement blank, each fitted response
    probability is within 4 standard errors of the truth, where the standard error is that of
    a cell whose levels were seen, sqrt(p (1 - p) / n) (n the cell's expected count),
    inflated by 1 / a with a = 0.7, the camera's lowest accuracy: a reading right with
    probability at least a leaves at most the share 1 - a of a turn's level to the rest of
    the evidence, so it keeps at least a share a of a labelled turn's information, and the
    standard error grows by at most 1/sqrt(a) <= 1/a. Four such errors: a false alarm rate
    under 1e-4 per cell. The same log without the camera's readings is fitted worse."""
    truth = pwdsim.load_profile("moderate-camera")
    path, settings = _log(tmp_path, truth, 200, 7)
    result = fit_log(path, name="fitted", cognition="moderate", settings=settings,
                     sensors=truth)
    blind = fit_log(path, name="blind", cognition="moderate", settings=settings)
    worst = {"camera": 0.0, "blind": 0.0}
    for level in truth.levels:
        for d, (want, got, guess) in enumerate(zip(truth.table(level),
                                                  result.profile.table(level),
                                                  blind.profile.table(level), strict=True)):
            n = float(result.fit.counts[result.fit.levels.index(level), d].sum())
            for p, x, y in zip(want, got, guess, strict=True):
                tolerance = 4 * math.sqrt(p * (1 - p) / n) / 0.7
                assert abs(x - p) <= tolerance, (level, d, p, x, tolerance)
                worst["camera"] = max(worst["camera"], abs(x - p))
                worst["blind"] = max(worst["blind"], abs(y - p))
    assert worst["camera"] < worst["blind"]
    assert any("sensor readings taken as evidence" in note for note in result.notes)
    # The fitted person keeps the camera (its rows as given), and the provenance says so.
    assert result.profile.sensors == truth.sensors
    assert result.profile.provenance.sensors == "moderate-camera"
    assert blind.profile.sensors is None and blind.profile.provenance.sensors is None
