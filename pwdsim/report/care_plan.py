"""A one-page plan for the care team: what the robot will do with this person, in plain words.

``care_plan`` gathers it from the library (the exact optimum per engagement level, as
``pwdsim solve``; how settled it is, as ``pwdsim recommend`` with its defaults); ``plan_html``
writes it as one self-contained HTML page (inline CSS and SVG, nothing fetched, no script)
laid out to print on one A4 page; ``print_pdf`` prints that page with the installed Chromium.
``pwdsim report`` and the page's "Plan for the care team" button are faces on these.
"""

from __future__ import annotations

import datetime as _dt
import html
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pwdsim.errors import DependencyError, PwdsimError, ResultsError

#: Browsers that print a page to PDF headless, tried in this order.
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
_LEVEL = {"high": "High", "medium": "Medium", "low": "Low"}


@dataclass
class LevelPlan:
    """One engagement level: the best follow-up in words and label, every follow-up's
    expected reward (``values``: label -> Q*), the margin to the next best, and the verdict."""

    engagement: str
    best: list[str]
    words: list[str]
    values: list[tuple[str, float, bool]]
    gap: float | None
    settled: bool | None = None
    share: float | None = None
    advice: str | None = None


@dataclass
class CarePlan:
    """What the plan shows (``plan_html``), gathered by ``care_plan``."""

    profile: Any
    levels: list[LevelPlan]
    how_settled: str
    date: str
    version: str
    source_file: str | None = None
    notes: list[str] = field(default_factory=list)
    sessions: list[str] = field(default_factory=list)  # a session profile's plan, in words


def care_plan(profile: Any, settings: Any, *, source_file: str | None = None,
              today: _dt.date | None = None, draws: int | None = None,
              seed: int = 0) -> CarePlan:
    """The plan of ``profile``: its exact best follow-up per level (``solve``), and how settled
    that advice is over its ranges or counts (``recommend``, ``draws`` profiles, root
    ``seed``); a profile with sessions gets the one-exchange optimum and says so."""
    from pwdsim import __version__
    from pwdsim.data.recommend import DRAWS, recommend
    from pwdsim.report.notation import label
    from pwdsim.report.recommend import action_words, advice
    from pwdsim.sim.exact.solve import solve

    levels = []
    for s in solve(profile, settings):
        best = [label(s.actions[a]) for a in s.optimal]
        levels.append(LevelPlan(
            s.engagement, best, [action_words(s.actions[a]) for a in s.optimal],
            [(label(act), float(s.q[a]), a in s.optimal) for a, act in enumerate(s.actions)],
            None if s.gap == float("inf") else float(s.gap)))
    notes = []
    rec = None
    if profile.dynamics is None:  # a session profile's own plan: _session_words
        try:
            rec = recommend(profile, settings, draws=DRAWS if draws is None else draws,
                            seed=seed)
        except PwdsimError as exc:
            notes.append(f"How settled: not computed ({exc}).")
    if rec is not None:
        exact = rec.draws.source == "point"
        by_level = {v.engagement: v for v in rec.verdicts}
        for lp in levels:
            verdict = by_level.get(lp.engagement)
            if verdict is None:
                continue
            lp.settled = bool(verdict.settled)
            lp.share = float(verdict.share[verdict.best])
            lp.advice = advice(verdict)
        drawn = len(rec.draws.tables)
        how = ("The numbers are exact (no ranges, no counts): the advice is the best follow-up "
               "for them." if exact else
               f"The advice is checked over {drawn:,} profiles the numbers allow "
               f"({rec.draws.sampler}; seed {rec.seed}): settled where it is the best in at "
               f"least {verdict.threshold:.0%} of them.")
    else:
        how = ("This profile has sessions: the bars are the best follow-up for one exchange at "
               "each engagement level; the session's own plan is under \u201cIn a session\u201d.")
    sessions = []
    if profile.dynamics is not None:
        try:
            sessions = _session_words(profile, settings, draws, seed)
        except PwdsimError as exc:
            notes.append(f"The session plan: not computed ({exc}).")
    return CarePlan(profile, levels, how, (today or _dt.date.today()).isoformat(),
                    __version__, source_file, notes, sessions)


#: A session profile's plan: profiles drawn (as the page's), and hidden solves among them.
SESSION_DRAWS = 20
SESSION_HIDDEN = 3


def _session_words(profile: Any, settings: Any, draws: int | None, seed: int) -> list[str]:
    """The session plan in a few sentences (``pwdsim recommend`` on the profile, its
    ``session_plan_lines``): the first question, the robot that cannot see engagement, and the
    price of the safety limit."""
    from pwdsim.data.dynamics_draws import has_dynamics_ranges
    from pwdsim.data.recommend_sessions import recommend_sessions
    from pwdsim.data.uncertain import counts_of
    from pwdsim.profiles.ranges import has_ranges
    from pwdsim.report.recommend import session_plan_lines

    exact = (counts_of(profile) is None and not has_ranges(profile)
             and not has_dynamics_ranges(profile))
    n = 1 if exact else (SESSION_DRAWS if draws is None else min(draws, SESSION_DRAWS))
    rec = recommend_sessions(profile, settings, draws=n, seed=seed,
                             hidden_draws=1 if exact else SESSION_HIDDEN)
    return session_plan_lines(rec)


def _bars(level: LevelPlan) -> str:
    """An inline SVG bar chart of every follow-up's expected reward, the best dark."""
    width, height, left, bottom, top = 300, 92, 30, 24, 6
    values = [v for _, v, _ in level.values]
    lo, hi = min(0.0, *values), max(0.0, *values)
    span = (hi - lo) or 1.0

    def y(v: float) -> float:
        return top + (height - top - bottom) * (hi - v) / span

    step = (width - left) / len(values)
    parts = [f'<svg viewBox="0 0 {width} {height}" width="{width}" height="{height}" '
             f'role="img" aria-label="Expected reward of every follow-up at '
             f'{level.engagement} engagement">',
             f'<line x1="{left}" x2="{width}" y1="{y(0):.1f}" y2="{y(0):.1f}" class="axis"/>',
             f'<text x="{left - 3}" y="{y(hi) + 7:.1f}" text-anchor="end">{hi:.2f}</text>',
             f'<text x="{left - 3}" y="{y(lo):.1f}" text-anchor="end">{lo:.2f}</text>']
    for i, (name, value, best) in enumerate(level.values):
        x = left + i * step + 1.5
        top_y, bottom_y = sorted((y(value), y(0)))
        parts.append(f'<rect x="{x:.1f}" y="{top_y:.1f}" width="{step - 3:.1f}" '
                     f'height="{max(1.0, bottom_y - top_y):.1f}" class="{"best" if best else "bar"}">'
                     f'<title>{html.escape(name)}: {value:.3f}</title></rect>')
        parts.append(f'<text x="{x + (step - 3) / 2:.1f}" y="{height - bottom + 10}" '
                     f'text-anchor="middle">{html.escape(name[1:4])}</text>')
        parts.append(f'<text x="{x + (step - 3) / 2:.1f}" y="{height - bottom + 19}" '
                     f'text-anchor="middle">{html.escape(name[6:7])}{"★" if best else ""}</text>')
    parts.append("</svg>")
    return "".join(parts)


_CSS = """
@page { size: A4; margin: 10mm 12mm; }
* { box-sizing: border-box; }
body { font: 10pt/1.32 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: #1d2330;
       margin: 0 auto; max-width: 186mm; padding: 4mm 0; }
h1 { font-size: 14pt; margin: 0 0 1mm; }
h2 { font-size: 11.5pt; margin: 4mm 0 1.5mm; border-bottom: 1px solid #ccd; }
p { margin: 0 0 1.5mm; }
.meta { color: #5b6475; font-size: 9pt; }
.levels { display: grid; grid-template-columns: repeat(3, 1fr); gap: 3mm; }
.level { border: 1px solid #d5d9e0; border-radius: 2mm; padding: 2mm; break-inside: avoid; }
.level h3 { font-size: 10.5pt; margin: 0 0 1mm; }
.do { font-weight: 600; }
.verdict { font-size: 9pt; }
.settled { color: #1e6b34; } .unsettled { color: #8a5a00; }
svg { max-width: 100%; height: auto; }
svg text { font: 7px system-ui, sans-serif; fill: #1d2330; }
svg .bar { fill: #8aa4c8; } svg .best { fill: #1e6b34; } svg .axis { stroke: #9aa3b2; }
dl { display: grid; grid-template-columns: max-content 1fr; gap: 0.5mm 3mm; margin: 0; font-size: 9.5pt; }
dt { font-weight: 600; } dd { margin: 0; }
.small { font-size: 8.5pt; color: #5b6475; }
.why { font-size: 8.5pt; line-height: 1.28; margin-bottom: 1mm; }
ul.session { margin: 0 0 1.5mm; padding-left: 5mm; font-size: 9.5pt; }
"""


def plan_html(plan: CarePlan) -> str:
    """The plan as one self-contained HTML page (UTF-8; nothing is fetched), for one A4 page."""
    p = plan.profile
    e = html.escape
    who = p.description or p.name
    levels = []
    for lp in plan.levels:
        if lp.settled is None:
            verdict = ""
        elif plan.how_settled.startswith("The numbers are exact"):
            verdict = '<p class="verdict settled">✓ Settled: the numbers are exact.</p>'
        else:
            word = "✓ Settled" if lp.settled else "⚠ Not settled"
            verdict = (f'<p class="verdict {"settled" if lp.settled else "unsettled"}">{word}: '
                       f'best in {lp.share:.0%} of the profiles the numbers allow.</p>')
        gap = ("" if lp.gap is None else
               f" It earns {lp.gap:.3f} points per question more than the next best.")
        levels.append(
            f'<div class="level"><h3>{_LEVEL.get(lp.engagement, lp.engagement)} engagement</h3>'
            f'<p class="do">{e(" Or: ".join(lp.words))}</p>'
            f'<p class="small">In the paper\'s notation {e(" or ".join(lp.best))}.{gap}</p>'
            f'{verdict}{_bars(lp)}</div>')
    unsettled = [lp for lp in plan.levels if lp.settled is False and lp.advice]
    why = "".join(f"<p class=\"why\"><strong>{_LEVEL.get(lp.engagement, lp.engagement)} engagement.</strong> "
                  f"{e(lp.advice)}</p>" for lp in unsettled)
    facts = [("Cognition", p.cognition), ("Source of the numbers", p.source or "not given")]
    if p.clinical is not None:
        scores = [f"{k.upper()} {v}" for k, v in (("mmse", p.clinical.mmse), ("moca", p.clinical.moca),
                                                   ("cdr", p.clinical.cdr)) if v is not None]
        if scores:
            facts.append(("Clinical scores", ", ".join(scores)))
        if p.clinical.notes:
            facts.append(("Clinical notes", p.clinical.notes))
    for rule, reason in (p.waivers or {}).items():
        facts.append((f"Rule waived: {rule}", reason))
    if getattr(p, "provenance", None) is not None:
        facts.append(("Fitted from", f"{p.provenance.log} ({p.provenance.date})"))
    if p.dynamics is not None:
        facts.append(("Sessions", f"{p.dynamics.turns} turns"))
    rows = "".join(f"<dt>{e(k)}</dt><dd>{e(str(v))}</dd>" for k, v in facts)
    made = f"from {e(plan.source_file)} " if plan.source_file else ""
    notes = "".join(f'<p class="small">{e(n)}</p>' for n in plan.notes)
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>Conversation plan: {e(who)}</title>
<style>{_CSS}</style></head>
<body>
<h1>Conversation plan for {e(who)}</h1>
<p class="meta">Profile {e(p.name)} · {e(p.cognition)} · made {plan.date} {made}with pwdsim {e(plan.version)}</p>
<h2>What the robot will do</h2>
<p>After the person answers, the robot may ask a follow-up question, chosen by how engaged the
person is at the time. For each level: the best follow-up, computed exactly from this profile's
numbers, and the expected reward of every follow-up (bars; the best dark and starred; E easy,
M moderate, D difficult).</p>
<div class="levels">{''.join(levels)}</div>
{_sessions_html(plan)}<h2>How settled it is</h2>
<p>{e(plan.how_settled)}</p>{why}{notes}
<h2>About this person and the numbers</h2>
<dl>{rows}</dl>
<p class="small">The expected reward is the paper's score per question asked (a relevant answer
earns most; no response costs). Settled: the advice stays the best if the numbers move within
what they allow. pwdsim simulates a robot's follow-up questions to people living with dementia
(Yuan et al.); it is an aid to discussion, not a clinical instrument.</p>
</body></html>
"""


def _sessions_html(plan: CarePlan) -> str:
    """The session plan's sentences, or nothing for a profile without sessions."""
    if not plan.sessions:
        return ""
    items = "".join(f"<li>{html.escape(line)}</li>" for line in plan.sessions)
    return f'<h2>In a session</h2><ul class="session">{items}</ul>\n'


def chromium() -> str | None:
    """The path of an installed Chromium (or Chrome), or None."""
    return next((found for name in CHROMIUM_NAMES if (found := shutil.which(name))), None)


def print_pdf(page: str, pdf: Path, *, browser: str | None = None, timeout: float = 120) -> None:
    """Print the HTML ``page`` to ``pdf`` (A4, no header or footer) with headless Chromium,
    written atomically; ``DependencyError`` when no Chromium is installed, ``ResultsError``
    when it fails."""
    browser = browser or chromium()
    if browser is None:
        raise DependencyError("--pdf prints with Chromium, which is not installed (apt-get "
                              "install chromium); open the HTML page and print it instead")
    pdf = Path(pdf)
    with tempfile.TemporaryDirectory(prefix="pwdsim-plan-") as scratch:
        source = Path(scratch) / "plan.html"
        source.write_text(page, encoding="utf-8")
        out = Path(scratch) / "plan.pdf"
        try:
            subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu",
                            "--no-pdf-header-footer", f"--user-data-dir={Path(scratch) / 'profile'}",
                            f"--print-to-pdf={out}", source.as_uri()],
                           check=True, capture_output=True, timeout=timeout)
        except (subprocess.CalledProcessError, subprocess.TimeoutExpired, OSError) as exc:
            raise ResultsError(f"{pdf}: Chromium could not print the plan ({type(exc).__name__}); "
                               "open the HTML page and print it instead") from None
        if not out.is_file():
            raise ResultsError(f"{pdf}: Chromium wrote no PDF; open the HTML page and print it")
        from pwdsim.results.atomic import write_atomic

        write_atomic(pdf, out.read_bytes(), overwrite=True)
