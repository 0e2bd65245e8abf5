"""The fit that estimates a sensor's reading rows with the rest (``fit --estimate-sensors``),
from the readings and the turns whose engagement is annotated."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pwdsim
from pwdsim.data.fitted import fit_log
from pwdsim.data.hidden import annotated_readings, em, posterior_rows, turns_of
from pwdsim.data.logs import log_text
from pwdsim.data.simulate import simulate_log
from pwdsim.vocab import ENGAGEMENT_LEVELS

CAMERA = "moderate-camera"


def _rows(sessions: int, seed: int, annotated: float, blank_seed: int = 0):
    """Simulated rows of ``CAMERA``, each turn's engagement kept with probability
    ``annotated`` (independently, from ``blank_seed``)."""
    rows = list(simulate_log(pwdsim.load_profile(CAMERA), pwdsim.Settings(seed=seed), sessions))
    keep = np.random.default_rng(blank_seed).random(len(rows)) < annotated
    return [r if k else r._replace(engagement=None) for r, k in zip(rows, keep, strict=True)]


def _write(tmp_path, rows, name="log.csv"):
    path = tmp_path / name
    path.write_text(log_text(rows, "csv", ("camera",)), encoding="utf-8")
    return path


def test_estimated_camera_rows_are_within_a_derived_tolerance_of_the_truth(tmp_path):
    """200 sessions of moderate-camera (4,000 turns), 30% of the turns annotated; the
    camera's rows estimated. The tolerance of each probability p of row e: 4 standard errors
    sqrt(p (1 - p) / a_e), a_e the annotated turns at level e. Why: the annotated turns'
    (level, reading) pairs are a function of the data, and the information a statistic holds
    about a parameter is never more than the data's; their counting estimate, the multinomial
    MLE, has asymptotic variance p (1 - p) / a_e, so the joint estimate's is at most that.
    Four of them: a false alarm rate below 1e-4 per number (normal tail). Plus the prior's
    pull, at most prior * (L - 1) / n_e (the row's posterior mean moves by at most that from
    its MLE, n_e its expected readings). Exact properties beside it: the expected counts of
    each reading, summed over the levels, are the log's count of that reading (each turn's
    level posterior sums to 1); the written rows and provenance are the fit's."""
    truth = pwdsim.load_profile(CAMERA)
    rows = _rows(200, 7, 0.3)
    path = _write(tmp_path, rows)
    result = fit_log(path, name="fitted", cognition="moderate", settings=pwdsim.Settings(),
                     estimate=("camera",))
    (camera,) = result.fit.sensors
    assert camera.estimated and camera.when == "every-turn"
    levels = truth.levels
    true_rows = np.array(truth.sensors["camera"].rows(levels))
    annotated = np.zeros(3)
    for r in rows:
        if r.engagement is not None:
            annotated[levels.index(r.engagement)] += 1
    for e in range(3):
        n_e = camera.counts[e].sum()
        for k in range(3):
            p = true_rows[e, k]
            tolerance = 4 * math.sqrt(p * (1 - p) / annotated[e]) + 0.5 * 2 / n_e
            assert abs(camera.rows[e, k] - p) <= tolerance, (e, k, camera.rows[e, k], p)
    read = np.array([sum(r.readings[0] == lvl for r in rows) for lvl in levels])
    assert np.allclose(camera.counts.sum(axis=0), read, rtol=0, atol=1e-6)
    assert np.allclose(camera.rows, posterior_rows(camera.counts, 0.5), rtol=0, atol=1e-15)
    written = result.profile.sensors["camera"]
    assert np.allclose(np.array(written.rows(levels)), camera.rows, rtol=0, atol=1e-4)
    assert written.when == "every-turn" and written.cost == 0
    prov = result.profile.provenance.readings["camera"]
    assert np.allclose([[prov[a][b] for b in levels] for a in levels], camera.counts,
                       rtol=0, atol=1e-6)
    assert any("estimated with the rest" in note for note in result.notes)


def test_em_with_estimated_rows_stops_at_a_fixed_point_and_never_lowers_its_objective():
    # At convergence the rows EM used are the M-step of their own expected counts (up to the
    # last iterations' moves: the objective's relative gain is below 1e-7 by then); an EM
    # that never re-estimated the rows would keep the annotated turns' counting estimate,
    # about 0.02 away on 1,200 annotated turns.
    rows = _rows(200, 7, 0.3)
    turns = turns_of(iter(rows))
    estimated = np.array([True])
    result = em(turns, ENGAGEMENT_LEVELS, 0.5, None, estimated)
    assert result.converged
    assert np.abs(posterior_rows(result.readings, 0.5) - result.sensor_rows).max() < 2e-3
    start = posterior_rows(annotated_readings(turns, ENGAGEMENT_LEVELS), 0.5)
    assert np.abs(result.sensor_rows - start).max() > 5e-3
    objective = np.array(result.objective)
    # a GEM step: the cvxpy M-step is exact to about 1e-6 of the total weight (~4,000 here)
    assert (np.diff(objective) >= -1e-6 * 4000).all()


def test_a_fully_annotated_log_gives_the_counting_estimate_exactly(tmp_path):
    rows = _rows(20, 3, 1.0)
    result = fit_log(_write(tmp_path, rows), name="fitted", cognition="moderate",
                     settings=pwdsim.Settings(), estimate=("camera",))
    (camera,) = result.fit.sensors
    levels = result.fit.levels
    counted = np.zeros((3, 3))
    for r in rows:  # counted here from the rows, independently of the fit's own counting
        counted[levels.index(r.engagement), levels.index(r.readings[0])] += 1
    assert (camera.counts == counted).all()
    for e in range(3):
        for k in range(3):
            assert camera.rows[e, k] == (counted[e, k] + 0.5) / (counted[e].sum() + 1.5)
    assert "hidden" not in result.fit.notes
    assert any("counted from the annotated turns" in note for note in result.notes)
    prov = result.profile.provenance.readings["camera"]
    assert all(isinstance(prov[a][b], int) for a in levels for b in levels)
    # EM on the same turns: every level known, so its expected counts are these counts
    em_fit = em(turns_of(iter(rows)), levels, 0.5, None, np.array([True]))
    assert np.allclose(em_fit.readings, counted[None], rtol=0, atol=1e-9)


def test_given_rows_are_kept_and_estimated_ones_need_no_annotation_beside_them(tmp_path):
    # A sensor with its rows given names the levels for the others: a second sensor (right
    # 70% of the time, wrong readings shared evenly, drawn here at the true level), its rows
    # estimated, with every engagement blank, is not refused. Its rows come out within 0.1 of
    # its truth: a loose check (about 5 of the standard errors, 0.018, of the ~670 readings a
    # level has if the levels were seen); the point is what is written, and that it runs.
    truth = pwdsim.load_profile(CAMERA)
    second = np.full((3, 3), 0.15) + np.eye(3) * 0.55
    rng = np.random.default_rng(11)
    rows = []
    for r in _rows(100, 5, 1.0):
        band = ENGAGEMENT_LEVELS[rng.choice(3, p=second[ENGAGEMENT_LEVELS.index(r.engagement)])]
        rows.append(r._replace(engagement=None, readings=(*r.readings, band)))
    path = tmp_path / "two.csv"
    path.write_text(log_text(rows, "csv", ("camera", "band")), encoding="utf-8")
    result = fit_log(path, name="fitted", cognition="moderate", settings=pwdsim.Settings(),
                     sensors=truth, estimate=("band",))
    given, band = result.fit.sensors
    assert not given.estimated and given.source == CAMERA and band.estimated
    assert result.profile.sensors["camera"] == truth.sensors["camera"]
    assert result.profile.provenance.sensors == CAMERA
    assert list(result.profile.provenance.readings) == ["band"]
    assert np.abs(band.rows - second).max() < 0.1


def _fit_args(path, tmp_path, *more):
    return ("fit", path, "--name", "f", "--cognition", "moderate", "--out", tmp_path / "f.yaml",
            *more)


def test_rows_to_estimate_without_any_annotation_are_refused(run, tmp_path):
    path = _write(tmp_path, _rows(5, 0, 0.0))
    result = run(*_fit_args(path, tmp_path, "--estimate-sensors", "camera"))
    assert result.exit_code == 1
    message = " ".join(result.stderr.split())
    assert (f"{path}: engagement is blank on every row, so the rows of camera cannot be "
            "estimated") in message
    assert "annotate the engagement of some turns" in message and "--sensors PROFILE" in message
    assert "Traceback" not in result.output
    assert not (tmp_path / "f.yaml").exists()


@pytest.mark.parametrize(("more", "message"), [
    (("--estimate-sensors", "camera", "--sensors", CAMERA),
     "sensor 'camera' is both in --sensors (its rows given) and in --estimate-sensors"),
    (("--estimate-sensors", "camera,camera"), "--estimate-sensors names 'camera' twice"),
    (("--estimate-sensors", "engagement"), "'engagement' is one of a log's own columns"),
    (("--estimate-sensors", "ca_mera"), "'ca_mera' is not a sensor's name"),
])
def test_bad_sensor_names_are_refused(run, tmp_path, more, message):
    path = _write(tmp_path, _rows(2, 0, 0.5))
    result = run(*_fit_args(path, tmp_path, *more))
    assert result.exit_code == 1
    assert message in " ".join(result.stderr.split())


def test_a_missing_column_and_a_reading_of_a_level_not_annotated_are_refused(run, tmp_path):
    rows = _rows(5, 0, 0.5)
    path = _write(tmp_path, rows)
    result = run(*_fit_args(path, tmp_path, "--estimate-sensors", "band"))
    assert result.exit_code == 1
    assert f"{path}:1:1: error: missing column 'band'" in result.stderr
    # annotated only at high and medium: the fit has those two levels, the camera reads low
    only = [r if r.engagement != "low" else r._replace(engagement=None) for r in rows]
    path = _write(tmp_path, only, "two-levels.csv")
    result = run(*_fit_args(path, tmp_path, "--estimate-sensors", "camera"))
    assert result.exit_code == 1
    assert ("sensor camera reads low, a level the fit does not have (it fits high, medium, the "
            "levels annotated)") in " ".join(result.stderr.split())


def test_simulate_annotated_keeps_a_share_of_the_turns_from_its_own_stream(tmp_path, run):
    """``--annotated 0.3`` on 100 sessions (2,000 turns): the sessions are those of the full
    log, only engagement blanked; the share kept is within 4 binomial standard errors
    (sqrt(0.3 * 0.7 / 2000) = 0.010) of 0.3; the same seed keeps the same turns, and session
    k's choice does not depend on how many sessions follow it."""
    from pwdsim.data.simulate import simulated_log

    profile, settings = pwdsim.load_profile(CAMERA), pwdsim.Settings(seed=4)
    full = list(simulate_log(profile, settings, 100))
    part = list(simulate_log(profile, settings, 100, annotated=0.3))
    assert [r._replace(engagement=None) for r in full] == [
        r._replace(engagement=None) for r in part]
    assert all(p.engagement in (None, f.engagement) for f, p in zip(full, part, strict=True))
    share = sum(p.engagement is not None for p in part) / len(part)
    assert abs(share - 0.3) <= 4 * math.sqrt(0.3 * 0.7 / len(part))
    fewer = list(simulate_log(profile, settings, 10, annotated=0.3))
    assert fewer == part[:len(fewer)]
    assert simulated_log(profile, settings, 5, annotated=0.3) == simulated_log(
        profile, settings, 5, annotated=0.3)
    out = tmp_path / "x.csv"
    both = run("simulate", CAMERA, "--sessions", "2", "--out", out, "--annotated", "0.5",
               "--blank-engagement")
    assert both.exit_code == 2 and "give --blank-engagement or --annotated, not both" in " ".join(
        both.stderr.split())
    bad = run("simulate", CAMERA, "--sessions", "2", "--out", out, "--annotated", "1.5")
    assert bad.exit_code == 1 and "--annotated must be a share from 0 to 1" in bad.stderr
    assert not out.exists()
