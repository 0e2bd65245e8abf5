"""Ranges in a session profile's dynamics rows (``high: 0.8..0.95``): checked like response
rows (the low ends sum to at most 1, the high ends to at least 1, at FILE:LINE:COL), drawn
uniformly on the rows that sum to 1, and ``pwdsim recommend`` solving each draw exactly,
checked draw by draw against ``pwdsim solve --json`` of that drawn profile written as a file;
the same on a caregiver profile with a safety limit, whose price the plan states from the
library's safety references."""

from __future__ import annotations

import json
from collections import Counter

import numpy as np
import pytest

from pwdsim.data.dynamics_draws import draw_dynamics, row_polytope
from pwdsim.data.recommend_sessions import drawn_profile, recommend_sessions
from pwdsim.data.uncertain import draw_profiles, uniform_points
from pwdsim.profiles.builtin import builtin_profiles
from pwdsim.profiles.check import load_profile
from pwdsim.profiles.template import profile_template
from pwdsim.report.notation import label
from pwdsim.sim.engine.seeding import replica_generator
from pwdsim.sim.settings_file import load_settings

FOLDER = builtin_profiles()["mci"].parent / "sessions"
SESSIONS = (FOLDER / "mci-sessions.yaml").read_text()
#: Three ranged rows: two levels, three levels with one fixed, and a row by difficulty; and a
#: response range.
RANGED = (SESSIONS
          .replace("no_follow_up: {high: 0.9, medium: 0.1}",
                   "no_follow_up: {high: 0.8..0.95, medium: 0.05..0.2}", 1)
          .replace("none:       {high: 0.3, medium: 0.4, low: 0.3}",
                   "none:       {high: 0.2..0.4, medium: 0.3..0.5, low: 0.3}", 1)
          .replace("difficult: {high: 0.15, medium: 0.55, low: 0.3}",
                   "difficult: {high: 0.0..0.3, medium: 0.4..0.7, low: 0.2..0.4}", 1)
          .replace("difficult: {relevant: 0.5, irrelevant: 0.18, none: 0.32}",
                   "difficult: {relevant: 0.2..0.6, irrelevant: 0.18}"))
CAREGIVER = (FOLDER / "moderate-caregiver.yaml").read_text().replace(
    "no_follow_up: {medium: 0.6, low: 0.4}", "no_follow_up: {medium: 0.5..0.8, low: 0.2..0.5}")


def _write(tmp_path, text, name="k.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_ranged_row_whose_low_ends_sum_over_1_is_an_error_at_its_line(run, tmp_path):
    text = RANGED.replace("high: 0.2..0.4, medium: 0.3..0.5, low: 0.3",
                          "high: 0.4..0.5, medium: 0.4..0.5, low: 0.3")
    path = _write(tmp_path, text)
    line = next(n for n, row in enumerate(text.splitlines(), 1) if "0.4..0.5, medium" in row)
    result = run("validate", path)
    assert result.exit_code == 1
    assert f"{path}:{line}:" in result.output
    assert "the low ends sum to 1.1, more than 1" in " ".join(result.output.split())
    assert "lower one of the low ends" in " ".join(result.output.split())


def test_a_ranged_row_whose_high_ends_sum_under_1_is_an_error_naming_the_highs(run, tmp_path):
    path = _write(tmp_path, RANGED.replace("high: 0.8..0.95, medium: 0.05..0.2",
                                           "high: 0.6..0.7, medium: 0.05..0.2"))
    result = run("validate", path)
    out = " ".join(result.output.split())
    assert result.exit_code == 1
    assert "dynamics.engagement.high.no_follow_up: the high ends sum to 0.9, less than 1" in out
    assert "raise one of the high ends" in out


def test_a_valid_ranged_row_validates_and_runs_at_its_point(run, tmp_path):
    path = _write(tmp_path, RANGED)
    assert run("validate", path).exit_code == 0
    row = load_profile(path).dynamics.engagement.high.no_follow_up
    # the point: low + t (high - low), t = (1 - 0.85) / 0.3 = 0.5: the midpoints, summing to 1
    assert row.given() == pytest.approx({"high": 0.875, "medium": 0.125})
    assert row.written() == {"high": "0.8..0.95", "medium": "0.05..0.2"}


def test_every_drawn_row_is_inside_its_ranges_and_sums_to_1(tmp_path):
    profile = load_profile(_write(tmp_path, RANGED))
    drawn = draw_dynamics(profile, 500, replica_generator(0, 1))
    assert len(drawn.rows) == 3
    for row, levels, values in zip(drawn.rows, drawn.levels, drawn.values, strict=True):
        level, outcome, difficulty = row
        dist = getattr(profile.dynamics.engagement, level)
        dist = getattr(dist, outcome).after(difficulty or "easy")
        ranges = dist.ranges()
        np.testing.assert_allclose(values.sum(axis=1), 1.0, atol=1e-12)
        for j, lvl in enumerate(levels):
            assert (values[:, j] >= float(ranges[lvl].low) - 1e-12).all()
            assert (values[:, j] <= float(ranges[lvl].high) + 1e-12).all()


def test_a_row_free_on_the_whole_simplex_is_drawn_uniformly():
    """All three levels 0..1: uniform on the simplex, so one level's probability has the
    Beta(1, 2) law: mean 1/3, P(p < 1/2) = 1 - (1/2)^2 = 3/4 (exact). With N = 4,000 draws the
    standard errors are sqrt(1/18 / N) = 0.0037 for the mean and sqrt(3/16 / N) = 0.0068 for
    the share; 4.5 standard errors (a false alarm about once in 150,000 runs; the seed is
    fixed) are the tolerances."""
    n = 4000
    d, poly = row_polytope(np.zeros(3), np.ones(3))
    x, _, _ = uniform_points(poly, n, replica_generator(5, 1))
    p = np.insert(x, d, 1 - x.sum(axis=1), axis=1)
    for j in range(3):
        assert abs(p[:, j].mean() - 1 / 3) < 4.5 * np.sqrt(1 / 18 / n)
        assert abs((p[:, j] < 0.5).mean() - 0.75) < 4.5 * np.sqrt(3 / 16 / n)


def test_a_row_pinned_by_its_sums_is_a_point():
    # lows sum to 1: every probability is its low end
    d, poly = row_polytope(np.array([0.5, 0.4, 0.1]), np.array([0.6, 0.5, 0.1]))
    assert (poly.hi == poly.lo).all()


def _solved(run, path):
    result = run("solve", str(path), "--json")
    assert result.exit_code == 0, result.output
    document = json.loads(result.stdout)
    session = document["session"]
    first = {p["engagement"]: label((p["rate"], p["difficulty"]))
             for p in session["oracle"]["policy"] if p["turn"] == 1}
    rule = (tuple(label((p["rate"], p["difficulty"])) for p in session["last_outcome"]["policy"])
            if "last_outcome" in session else None)
    return first, rule, session, document.get("safety")


def test_each_draw_of_ranged_dynamics_is_what_solve_says_of_that_drawn_profile(run, tmp_path):
    profile = load_profile(_write(tmp_path, RANGED))
    rec = recommend_sessions(profile, load_settings(None), draws=4, seed=3, hidden_draws=2)
    drawn = draw_profiles(profile, 4, replica_generator(3, 0))
    rows = draw_dynamics(profile, 4, replica_generator(3, 1))
    names = [label(a) for a in rec.actions]
    firsts: dict[str, Counter] = {}
    rules: Counter = Counter()
    for d, table in enumerate(drawn.tables):
        one = drawn_profile(profile, table, drawn.cells, rows.draw(d))
        assert one.dynamics.engagement.high.no_follow_up.given() == pytest.approx(
            rows.draw(d)[("high", "no_follow_up", None)])
        path = _write(tmp_path, profile_template(f"draw-{d}", one), f"draw-{d}.yaml")
        first, rule, session, _ = _solved(run, path)
        for level, action in first.items():
            firsts.setdefault(level, Counter())[action] += 1
        rules[rule] += 1
        assert rec.oracle_values[d] == pytest.approx(session["oracle"]["value"], abs=1e-9)
        assert rec.memoryless_values[d] == pytest.approx(session["last_outcome"]["value"],
                                                         abs=1e-9)
        if d < 2:
            assert rec.hidden["lower"][d] == pytest.approx(session["hidden"]["lower"], abs=1e-9)
            assert rec.hidden["sensing"][d] == pytest.approx(session["value_of_sensing"],
                                                             abs=1e-9)
    assert {lvl: Counter({names[a]: n for a, n in c.items()}) for lvl, c in rec.first.items()} \
        == firsts
    assert Counter({tuple(names[a] for a in p): n for p, n in rec.rules.items()}) == rules
    assert rec.hidden_draws == 2 and sum(rec.hidden["first"].values()) == 2
    # the drawn rows differ between draws: the dynamics really are drawn
    values = rows.values[0][:, 0]
    assert np.ptp(values) > 0


def test_the_command_says_how_the_rows_were_drawn_and_which_optimum_is_used(run, tmp_path):
    result = run("recommend", _write(tmp_path, RANGED), "--draws", "4", "--hidden-draws", "2")
    assert result.exit_code == 0, result.output
    out = " ".join(result.stdout.split())
    assert "changes of engagement: rejection from the ranges, each row summing to 1" in out
    assert "taken as written" not in out
    assert "(solved on the first 2 draws only" in out


def test_a_caregiver_profile_gets_the_constrained_optimum_per_draw(run, tmp_path):
    """Each draw's constrained optimum (engagement seen, the LP) is ``solve``'s of that draw;
    the price stated is the safety references' of the profile as written."""
    path = _write(tmp_path, CAREGIVER, "cg.yaml")
    profile = load_profile(path)
    rec = recommend_sessions(profile, load_settings(None), draws=3, seed=1, hidden_draws=0)
    assert rec.caregiver and rec.rules == Counter() and rec.hidden is None
    drawn = draw_profiles(profile, 3, replica_generator(1, 0))
    rows = draw_dynamics(profile, 3, replica_generator(1, 1))
    assert rec.safety.infeasible == 0
    for d, table in enumerate(drawn.tables):
        one = drawn_profile(profile, table, drawn.cells, rows.draw(d))
        drawn_path = _write(tmp_path, profile_template(f"cg-{d}", one), f"cg-{d}.yaml")
        _, _, session, safety = _solved(run, drawn_path)
        assert rec.oracle_values[d] == pytest.approx(session["oracle"]["value"], abs=1e-9)
        assert rec.safety.values[d] == pytest.approx(safety["oracle"]["value"], abs=1e-7)
        assert rec.safety.price[d] == pytest.approx(safety["price"]["oracle"], abs=1e-7)
        assert rec.safety.calls[d] == pytest.approx(safety["oracle"]["calls"], abs=1e-7)
    # as written: the ranges' point, solved by pwdsim solve on the same file
    _, _, _, safety = _solved(run, path)
    assert rec.safety.point.free_interval[0] - rec.safety.point.hidden.lower == pytest.approx(
        safety["price"]["hidden"], abs=1e-9)


def test_the_caregiver_plan_states_the_price_of_the_limit_in_plain_words(run):
    result = run("recommend", "moderate-caregiver", "--draws", "1")
    assert result.exit_code == 0, result.output
    out = " ".join(result.stdout.split())
    solved = json.loads(run("solve", "moderate-caregiver", "--json").stdout)["safety"]
    price = solved["price"]["hidden"]
    assert (f"Keeping moderate-caregiver at low engagement for at most 3 turns a session costs "
            f"{price:.1f} points a session") in out
    assert "the robot calls the caregiver about 1.8 times a session" in out
    assert f"{solved['hidden']['calls']:.1f}" == "1.8"
    assert "not computed with a caregiver" in out
    document = json.loads(run("recommend", "moderate-caregiver", "--draws", "1", "--json").stdout)
    assert document["safety"]["as_written"]["price"]["hidden"] == pytest.approx(price, abs=1e-9)


def test_the_care_plan_of_a_caregiver_profile_states_the_price(tmp_path, run):
    out = tmp_path / "plan.html"
    result = run("report", "moderate-caregiver", "--out", out)
    assert result.exit_code == 0, result.output
    page = " ".join(out.read_text().split())
    assert "<h2>In a session</h2>" in page
    assert "Keeping moderate-caregiver at low engagement for at most 3 turns a session costs" \
        in page
    assert "calls the caregiver about 1.8 times a session" in page
