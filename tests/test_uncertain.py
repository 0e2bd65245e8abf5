"""Uncertain numbers: ranges in profiles, the sampler, the vectorised Q*, and recommend."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from pwdsim.data import uncertain
from pwdsim.data.recommend import q_values, recommend
from pwdsim.data.uncertain import draw_profiles
from pwdsim.profiles.builtin import builtin_profiles
from pwdsim.profiles.check import check_data, check_file, load_profile
from pwdsim.profiles.diagnostics import Positions
from pwdsim.profiles.model import Profile
from pwdsim.profiles.ranges import polytope
from pwdsim.report.recommend import advice
from pwdsim.sim.model.mdp import compile_model
from pwdsim.sim.settings import Settings
from pwdsim.sim.exact.solve import solve
from pwdsim.vocab import DIFFICULTIES

FITTED = Path(__file__).parent / "data" / "fitted-moderate.yaml"


def widened(profile, width: float, name: str = "moderate-pm") -> dict:
    """``profile`` as a document whose every relevant and irrelevant is ``x-w..x+w`` (cut to
    [0, 1]): the +-0.05 profile of docs/data.md."""
    def text(x: float) -> str:
        return f"{max(0.0, round(x - width, 10))!r}..{min(1.0, round(x + width, 10))!r}"
    return {"name": name, "cognition": profile.cognition, "responses": {
        lvl: {d: {"relevant": text(profile.level(lvl).rates(d).relevant),
                  "irrelevant": text(profile.level(lvl).rates(d).irrelevant)}
              for d in DIFFICULTIES} for lvl in profile.levels}}


def checked(document: dict):
    return check_data(document, Positions(), "p.yaml")


ROWS = """\
name: r
cognition: moderate
responses:
  high:
    easy:      {relevant: 0.65..0.75, irrelevant: 0.15..0.25}
    moderate:  {relevant: MOD, irrelevant: 0.17..0.27}
    difficult: {relevant: 0.45..0.55, irrelevant: 0.18..0.28}
"""


@pytest.mark.parametrize("cell, where", [
    ("0.7..0.6", "responses.high.moderate.relevant: the range 0.7..0.6 is reversed; write the "
                 "lower number first: 0.6..0.7"),
    ("0.6..1.2", "responses.high.moderate.relevant: 0.6..1.2 is out of range: both ends must be "
                 "from 0 to 1"),
    ("60..70", "responses.high.moderate.relevant: 60..70 is out of range: both ends must be from "
               "0 to 1; it looks like percentages: write 0.6..0.7"),
    ("0.6-0.7", "responses.high.moderate.relevant: expected a number, found the text '0.6-0.7'"),
    ("0.6...0.7", "responses.high.moderate.relevant: write a range as two numbers"),
    ("0.8..0.9", "responses.high.moderate.relevant: the relevant rate is at least 0.8 here but "
                 "at most 0.75 for easy questions"),
])
def test_a_bad_range_is_told_at_its_line_and_column(write, cell, where):
    path = write(ROWS.replace("MOD", cell))
    errors = check_file(path).errors
    assert len(errors) == 1
    assert errors[0].format().startswith(f"{path}:6:27: error: {where}")


def test_lows_over_one_and_none_beside_a_range_are_refused_at_the_cell(write):
    path = write(ROWS.replace("MOD", "0.6..0.7").replace(
        "irrelevant: 0.17..0.27}", "irrelevant: 0.45..0.5}").replace(
        "{relevant: 0.45..0.55, irrelevant: 0.18..0.28}",
        "{relevant: 0.45..0.55, irrelevant: 0.2, none: 0.3}"))
    lines = [d.format() for d in check_file(path).errors]
    assert lines == [
        f"{path}:6:16: error: responses.high.moderate: the lowest relevant and irrelevant rates "
        "sum to 1.05, more than 1, so no point of these ranges is a probability; lower one of "
        "the lows",
        f"{path}:7:16: error: responses.high.difficult: leave none out when relevant or "
        "irrelevant is a range: no response is then the rest, 1 - relevant - irrelevant"]


#: Each pair of cells can keep the rules, but not all at once: medium.moderate's response rate
#: must be under high.moderate's, which r + i ties under high.easy's (0.7 at most), while its
#: own low end is 0.71 (the chain high.easy -> high.moderate -> medium.moderate).
JOINT = """\
name: joint
cognition: moderate
responses:
  high:
    easy:      {relevant: 0.5..0.6, irrelevant: 0.1}
    moderate:  {relevant: 0.45..0.55, irrelevant: 0.2}
    difficult: {relevant: 0.1..0.2, irrelevant: 0.1}
  medium:
    easy:      {relevant: 0.6..0.8, irrelevant: 0.1}
    moderate:  {relevant: 0.6..0.7, irrelevant: 0.11}
    difficult: {relevant: 0.05..0.1, irrelevant: 0.1}
"""


def test_ranges_no_single_point_of_which_keeps_the_rules_are_an_error(write):
    path = write(JOINT)
    report = check_file(path)
    assert [d.format() for d in report.errors] == [
        f"{path}:3:1: error: responses: each pair of cells can keep the rules, but no single "
        "choice of numbers inside all these ranges keeps them all at once; widen or move some "
        "ranges (pwdsim validate on the midpoints, written as single numbers, shows where they "
        "clash)"]
    waived = write(JOINT + "waivers:\n  engagement-order: Talks more when less engaged, as "
                   "her daughter says\n")
    assert not check_file(waived).errors


def test_a_valid_range_profile_warns_that_other_commands_run_its_midpoints(write):
    report = check_file(write(ROWS.replace("MOD", "0.58..0.68")))
    assert not report.errors
    assert [d.where for d in report.warnings] == ["responses"]
    assert "midpoint of each range" in report.warnings[0].message
    rates = report.profile.level("high").rates("moderate")
    assert rates.triple() == pytest.approx((0.63, 0.22, 0.15), abs=1e-15)


def test_overlapping_ranges_are_valid_even_where_their_midpoints_break_a_rule(write):
    """moderate's relevant 0.7..0.74 overlaps easy's 0.65..0.75: some point keeps the rule
    (0.7 <= 0.75), so no error; but the midpoints (0.72 > 0.70) break it, which the warning
    names."""
    report = check_file(write(ROWS.replace("MOD", "0.7..0.74")))
    assert not report.errors
    (warning,) = report.warnings
    assert "the midpoints break a rule at high.moderate.relevant (difficulty-order)" \
        in warning.message


@pytest.mark.parametrize("name", list(builtin_profiles()))
def test_width_zero_ranges_are_todays_numbers_bit_for_bit(name):
    """Every built-in user with each number written as a range of width 0 (``0.7..0.7``, none
    left out) reads to the same tables and solves to the same Q*, bit for bit."""
    profile = load_profile(name)

    def same(x: float) -> str:
        return f"{x!r}..{x!r}"
    report = checked({"name": name, "cognition": profile.cognition, "responses": {
        lvl: {d: {"relevant": same(profile.level(lvl).rates(d).relevant),
                  "irrelevant": same(profile.level(lvl).rates(d).irrelevant)}
              for d in DIFFICULTIES} for lvl in profile.levels}})
    assert not report.diagnostics  # no range of width above 0: no warning either
    settings = Settings()
    for lvl in profile.levels:
        assert report.profile.table(lvl) == profile.table(lvl)
        assert np.array_equal(solve(report.profile, settings, lvl)[0].q,
                              solve(profile, settings, lvl)[0].q)


def test_single_numbers_read_exactly_as_written():
    profile = load_profile("moderate")
    rates = profile.level("high").rates("moderate")
    assert (rates.relevant, rates.irrelevant, rates.no_response) == (0.63, 0.22, 0.15)
    assert not rates.is_range


def _keeps_rules(tables: np.ndarray, cells) -> np.ndarray:
    """The rules checked directly on tables (N, K, 3), independently of the polytope."""
    index = {cell: k for k, cell in enumerate(cells)}
    ok = np.ones(len(tables), bool)
    tol = 1e-9
    levels = [lvl for lvl in ("high", "medium", "low") if (lvl, "easy") in index]
    for lvl in levels:
        for e, h in zip(DIFFICULTIES, DIFFICULTIES[1:]):
            a, b = tables[:, index[(lvl, e)]], tables[:, index[(lvl, h)]]
            ok &= (b[:, 0] <= a[:, 0] + tol) & (b[:, 2] >= a[:, 2] - tol)
    for d in DIFFICULTIES:
        for more, less in zip(levels, levels[1:]):
            a, b = tables[:, index[(more, d)]], tables[:, index[(less, d)]]
            ok &= b[:, :2].sum(1) <= a[:, :2].sum(1) + tol
    ok &= (tables >= -tol).all(axis=(1, 2)) & (np.abs(tables.sum(axis=2) - 1) < 1e-12).all(axis=1)
    return ok


def test_every_draw_keeps_the_rules_and_the_ranges():
    profile = checked(widened(load_profile("moderate"), 0.1)).profile
    drawn = draw_profiles(profile, 3000, np.random.default_rng(1))
    assert _keeps_rules(drawn.tables, drawn.cells).all()
    poly = polytope(profile)
    pairs = drawn.tables[:, :, :2].reshape(len(drawn.tables), -1)
    assert ((pairs >= poly.lo - 1e-12) & (pairs <= poly.hi + 1e-12)).all()
    # the rules do cut the box here: some points of the box break them
    box = np.random.default_rng(2).uniform(poly.lo, poly.hi, size=(3000, poly.lo.size))
    assert not poly.contains(box).all()


#: One free number: high.moderate.relevant in 0.5..0.8; the rules cut it to [0.5, 0.7]
#: (at most easy's 0.7; at least difficult's 0.5), so uniform on the rules is U(0.5, 0.7) and
#: rejection keeps 2/3 of the box.
ONE_D = {"name": "one", "cognition": "moderate", "responses": {"high": {
    "easy": {"relevant": 0.7, "irrelevant": 0.2},
    "moderate": {"relevant": "0.5..0.8", "irrelevant": 0.1},
    "difficult": {"relevant": 0.5, "irrelevant": 0.1}}}}


@pytest.mark.parametrize("sampler", ["rejection", "hit-and-run"])
def test_draws_are_uniform_on_the_set_the_rules_allow(monkeypatch, sampler):
    if sampler == "hit-and-run":
        monkeypatch.setattr(uncertain, "MIN_ACCEPTANCE", 1.01)
    profile = checked(ONE_D).profile
    drawn = draw_profiles(profile, 4000, np.random.default_rng(3))
    x = drawn.level("high")[:, 1, 0]
    assert sampler.split("-")[0] in drawn.sampler
    # Kolmogorov-Smirnov against U(0.5, 0.7): a fixed seed, refused below p = 0.001 (a uniform
    # sample fails this one time in a thousand; a sampler ignoring the rules, U(0.5, 0.8), fails
    # with p below 1e-300 at this size)
    assert stats.kstest(x, stats.uniform(0.5, 0.2).cdf).pvalue > 1e-3
    assert x.min() >= 0.5 and x.max() <= 0.7 + 1e-12
    if sampler == "rejection":
        # the pilot of 20,000 keeps 2/3 of them: binomial sd sqrt(2/9 / 20000) = 0.0033; 5 sd
        assert abs(drawn.acceptance - 2 / 3) < 5 * np.sqrt(2 / 9 / uncertain.PILOT)


@pytest.mark.parametrize("rewards", [None, {"no_follow_up": {"base": 0.3},
                                      "irrelevant": {"base": 0.1, "per_difficulty": 0.2}}])
def test_vectorised_q_equals_solve_draw_by_draw(rewards):
    """Under the paper's rewards, and under rewards where every outcome's term counts (the
    paper's no-follow-up reward is 0, which would hide a wrong rate factor)."""
    profile = checked(widened(load_profile("moderate"), 0.05)).profile
    settings = Settings() if rewards is None else Settings(rewards=rewards)
    drawn = draw_profiles(profile, 25, np.random.default_rng(4))
    for lvl in profile.levels:
        q = q_values(drawn.level(lvl), compile_model(profile, lvl, settings))
        for k in range(len(q)):
            table = drawn.level(lvl)[k]
            one = Profile.model_validate({"name": "d", "cognition": "moderate", "responses": {
                lvl: {d: {"relevant": float(table[j, 0]), "irrelevant": float(table[j, 1])}
                      for j, d in enumerate(DIFFICULTIES)}}})
            np.testing.assert_allclose(q[k], solve(one, settings, lvl)[0].q, rtol=0, atol=1e-12)


def test_moderate_high_plus_minus_005_shares_are_stable_across_seeds():
    profile = checked(widened(load_profile("moderate"), 0.05)).profile
    n = 4000
    shares = []
    for seed in range(4):
        verdict = recommend(profile, Settings(), "high", draws=n, seed=seed).verdicts[0]
        labels = list(verdict.labels)
        d, m = verdict.share[labels.index("[1.0, D]")], verdict.share[labels.index("[1.0, M]")]
        assert d + m == pytest.approx(1.0)  # only the paper's "D or M" cell is ever optimal
        assert verdict.labels[verdict.best] == "[1.0, D]" and not verdict.settled
        shares.append(d)
    p = float(np.mean(shares))
    # two seeds' shares are independent binomial proportions: their difference has sd
    # sqrt(2 p (1 - p) / n) (0.0075 here); 4.5 sd bounds every pair of four with room to spare
    bound = 4.5 * np.sqrt(2 * p * (1 - p) / n)
    assert max(shares) - min(shares) < bound
    assert 0.80 < p < 0.93


def test_the_same_seed_gives_the_same_draws_and_another_seed_others():
    profile = checked(widened(load_profile("moderate"), 0.05)).profile
    a = recommend(profile, Settings(), "high", draws=500, seed=7)
    b = recommend(profile, Settings(), "high", draws=500, seed=7)
    c = recommend(profile, Settings(), "high", draws=500, seed=8)
    assert np.array_equal(a.draws.tables, b.draws.tables)
    assert not np.array_equal(a.draws.tables, c.draws.tables)


def test_an_unsettled_fitted_profile_says_how_much_more_data_would_settle_it():
    profile = load_profile(FITTED)
    rec = recommend(profile, Settings(), "high", draws=2000, seed=0)
    verdict = rec.verdicts[0]
    assert rec.draws.source == "posterior" and rec.observed == 270
    assert _keeps_rules(rec.draws.tables, rec.draws.cells).all()
    assert not verdict.settled
    shares = [row[2] for row in verdict.more_data]
    assert verdict.settles_at == verdict.more_data[-1][1]
    assert shares[-1] >= 0.5 > max(shares[:-1], default=0)
    assert verdict.sensitivity[0][0].startswith("high.")


def test_a_profile_that_records_its_sessions_is_told_how_many_more_sessions(tmp_path):
    """With ``provenance.sessions`` (pwdsim fit writes it), the data that would settle the
    advice is also said in sessions: the preposterior's factor times the log's sessions."""
    text = FITTED.read_text(encoding="utf-8").replace("  prior: 0.5", "  prior: 0.5\n  sessions: 90")
    path = tmp_path / "fitted.yaml"
    path.write_text(text, encoding="utf-8")
    rec = recommend(load_profile(path), Settings(), "high", draws=2000, seed=0)
    verdict = rec.verdicts[0]
    factor = verdict.more_data[-1][0]
    assert verdict.settles_at_sessions == math.ceil(factor * 90)
    assert f"about {verdict.settles_at_sessions:,} more sessions like the log's" in advice(verdict)
    plain = recommend(load_profile(FITTED), Settings(), "high", draws=2000, seed=0).verdicts[0]
    assert plain.settles_at_sessions is None and "sessions" not in advice(plain)


def test_posterior_draws_are_the_dirichlet_posterior_given_the_rules():
    """The sampler's draws against an independent reference: numpy's own Dirichlet per cell,
    kept where the rules (checked directly) hold. Every cell's mean relevant rate agrees within
    5 standard errors of the difference of two independent means (sqrt(v/n1 + v/n2))."""
    profile = load_profile(FITTED)
    drawn = draw_profiles(profile, 4000, np.random.default_rng(5))
    counts = uncertain.counts_of(profile) + 0.5
    rng = np.random.default_rng(6)
    reference = np.stack([rng.dirichlet(alpha, size=40_000) for alpha in counts], axis=1)
    reference = reference[_keeps_rules(reference, drawn.cells)]
    assert len(reference) > 2000
    a, b = drawn.tables[:, :, 0], reference[:, :, 0]
    se = np.sqrt(a.var(axis=0) / len(a) + b.var(axis=0) / len(b))
    assert (np.abs(a.mean(axis=0) - b.mean(axis=0)) < 5 * se).all()
    # and the truncation matters here: the unconstrained posterior mean of high.easy differs
    assert abs(a.mean(axis=0)[0] - 23.5 / 31.5) > 10 * se[0]


def test_counts_for_a_level_the_profile_lacks_are_an_error(write):
    text = FITTED.read_text().replace("    low:\n      easy:      {relevant: 10",
                                      "    lowe:\n      easy:      {relevant: 10")
    report = check_file(write(text))
    assert report.errors and "provenance.counts.lowe" in report.errors[0].format()


def test_the_one_step_recommendation_refuses_a_session_profile():
    """The closed form needs values linear in the numbers; sessions go to recommend_sessions
    (tests/test_recommend_sessions.py), which `pwdsim recommend` calls for them."""
    from pwdsim.data.recommend import recommend
    from pwdsim.errors import SettingsError

    with pytest.raises(SettingsError, match="recommend_sessions"):
        recommend(load_profile("moderate-sessions"), Settings())


def test_recommend_cli_prints_the_plain_words_and_json(run, write):
    path = write(json.dumps(widened(load_profile("moderate"), 0.05)), "pm.yaml")
    result = run("recommend", path, "-e", "high", "--draws", "2000")
    assert result.exit_code == 0, result.stderr
    assert "Not settled: asking a difficult question after every answer is best in only" \
        in " ".join(result.stdout.split())
    document = json.loads(run("recommend", path, "-e", "high", "--json", "--draws", "500").stdout)
    level = document["levels"][0]
    assert level["recommended"] == "[1.0, D]" and document["source"] == "ranges"
    assert sum(a["share_optimal"] for a in level["actions"]) == pytest.approx(1.0)
    settled = run("recommend", path, "-e", "high", "--settled", "0.5", "--json", "--draws", "500")
    assert json.loads(settled.stdout)["levels"][0]["settled"] is True


def test_a_profile_without_ranges_is_settled_in_every_draw():
    rec = recommend(load_profile("moderate"), Settings(), None, draws=50)
    for verdict, exact in zip(rec.verdicts, solve(load_profile("moderate"), Settings())):
        assert verdict.share[verdict.best] == 1.0 and verdict.best == exact.optimal[0]
        assert verdict.runner_up is None


#: Two free numbers, high.easy.relevant and high.moderate.relevant, each in 0.5..0.7; the rule
#: r_moderate <= r_easy cuts the square to a triangle, on which r_easy has the density
#: 2 (x - 0.5) / 0.2^2: CDF ((x - 0.5) / 0.2)^2.
TRIANGLE = {"name": "tri", "cognition": "moderate", "responses": {"high": {
    "easy": {"relevant": "0.5..0.7", "irrelevant": 0.1},
    "moderate": {"relevant": "0.5..0.7", "irrelevant": 0.1},
    "difficult": {"relevant": 0.4, "irrelevant": 0.1}}}}


@pytest.mark.parametrize("sampler", ["rejection", "hit-and-run"])
def test_draws_are_uniform_on_a_triangle_the_rules_cut(monkeypatch, sampler):
    if sampler == "hit-and-run":
        monkeypatch.setattr(uncertain, "MIN_ACCEPTANCE", 1.01)
    drawn = draw_profiles(checked(TRIANGLE).profile, 2000, np.random.default_rng(9))
    easy, moderate = drawn.level("high")[:, 0, 0], drawn.level("high")[:, 1, 0]
    assert (moderate <= easy + 1e-12).all()
    # KS against the triangle's marginal; hit-and-run's kept draws are 20 steps apart, nearly
    # independent, so the same p > 0.001 (a fixed seed) holds; ignoring the rule (uniform on
    # the square) gives p ~ 1e-120 here
    def cdf(x):
        return np.clip((x - 0.5) / 0.2, 0, 1) ** 2
    assert stats.kstest(easy, cdf).pvalue > 1e-3
    assert stats.kstest(0.7 - moderate + 0.5, cdf).pvalue > 1e-3


def test_a_range_profile_dumps_as_it_is_written_and_trains_at_its_midpoints(write):
    """A profile made in Python is recorded as its dump (``sim.run.profile_source``): ranges
    dump as ``0.6..0.8`` and numbers as numbers, and the dump reads back to the same profile."""
    from pwdsim.sim.run import profile_source

    profile = load_profile(write(ROWS.replace("MOD", "0.58..0.68")))
    dumped = profile.model_dump(mode="json", exclude_none=True)["responses"]["high"]
    assert dumped["moderate"] == {"relevant": "0.58..0.68", "irrelevant": "0.17..0.27"}
    assert profile_source(profile).profile == profile
    assert load_profile("moderate").model_dump()["responses"]["high"]["easy"] == {
        "relevant": 0.7, "irrelevant": 0.2, "none": 0.1}


def test_show_prints_ranges_as_written_and_json_gives_them_beside_the_midpoints(run, write):
    path = write(ROWS.replace("MOD", "0.58..0.68"))
    shown = run("show", path)
    assert shown.exit_code == 0
    assert "0.65..0.75" in shown.stdout and "0.05..0.25" in shown.stdout  # none's range
    document = json.loads(run("show", path, "--json").stdout)
    assert document["ranges"]["high"]["moderate"] == {"relevant": [0.58, 0.68],
                                                       "irrelevant": [0.17, 0.27]}
    assert document["responses"]["high"]["moderate"]["relevant"] == pytest.approx(0.63)
    assert "ranges" not in json.loads(run("show", "moderate", "--json").stdout)


def test_cohort_rules_compare_ranges_by_their_ends(write):
    """A severe profile whose relevant range reaches above mci's number is not a finding (some
    numbers in it keep the rule); one whose whole range lies above it is."""
    from pwdsim.profiles.check import check_paths

    def severe(cell: str) -> Path:
        return write(f"name: s\ncognition: severe\nresponses:\n  high:\n"
                     f"    easy:      {{relevant: {cell}, irrelevant: 0.05}}\n"
                     "    moderate:  {relevant: 0.1, irrelevant: 0.05}\n"
                     "    difficult: {relevant: 0.1, irrelevant: 0.05}\n")
    mci_easy = load_profile("mci").level("high").rates("easy").relevant  # 0.9
    overlapping = check_paths([severe(f"0.5..{mci_easy + 0.05:g}"), "mci"], cohort=True)[0]
    assert not [d for d in overlapping.diagnostics if d.rule == "cognition-relevant"]
    above = check_paths([severe(f"{mci_easy + 0.01:g}..0.95"), "mci"], cohort=True)[0]
    (finding,) = [d for d in above.diagnostics if d.rule == "cognition-relevant"]
    assert finding.severity == "error" and "relevant rate 0.91..0.95 is higher than 0.9" \
        in finding.message


def test_a_level_gets_the_same_answer_alone_or_with_the_others():
    """Draws use stream 0 of the seed and a level's preposterior futures stream 1 + its index,
    so asking for one level repeats what asking for all gives for it."""
    profile = load_profile(FITTED)
    alone = recommend(profile, Settings(), "medium", draws=600, seed=3).verdicts[0]
    together = recommend(profile, Settings(), None, draws=600, seed=3).verdicts[1]
    assert together.engagement == "medium"
    assert np.array_equal(alone.share, together.share)
    assert alone.more_data == together.more_data and alone.more_data


@pytest.mark.parametrize("option, message", [
    (("--draws", "0"), "error: --draws must be at least 1, not 0"),
    (("--settled", "1.5"), "error: --settled must be more than 0 and at most 1, not 1.5"),
    (("-e", "middle"), "error: unknown engagement level 'middle'"),
])
def test_recommend_refuses_bad_options_with_one_line(run, option, message):
    result = run("recommend", "moderate", *option)
    assert result.exit_code == 1
    assert result.stderr.startswith(message) and "Traceback" not in result.stderr
