"""``pwdsim fit`` as one library call: a log read in a stream, counted, fitted, and written as
a commented profile that validates, with its provenance and the fitted optimum per level."""

from __future__ import annotations

import datetime
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path
from typing import Any

from pwdsim.data.counts import Counts, count_rows
from pwdsim.data.fit import DEFAULT_PRIOR, PLACES, THIN, Fit, fit_counts, rounded_rates
from pwdsim.data.logs import read_log
from pwdsim.errors import SettingsError
from pwdsim.profiles.sessions import ROWS
from pwdsim.vocab import COGNITION_LEVELS, DIFFICULTIES, OUTCOMES


@dataclass
class FittedLog:
    """What fitting a log gives: the ``fit``, the written ``profile`` (validated) and its YAML
    ``text``, the log's ``counts``, its ``sha256``, the reader's ``notes``, and ``solutions``
    (the fitted profile's exact optimum per level, ``pwdsim.sim.exact.solve``)."""

    log: str
    fit: Fit
    profile: Any
    text: str
    counts: Counts
    sha256: str
    notes: list[str] = field(default_factory=list)
    solutions: list = field(default_factory=list)


def fit_log(path: Path | str, *, name: str, cognition: str, settings, prior: float = DEFAULT_PRIOR,
            solver: str = "auto", display: str | None = None,
            date: datetime.date | None = None,
            levels: tuple[str, ...] | None = None, sensors=None,
            estimate: tuple[str, ...] = ()) -> FittedLog:
    """Fit a profile called ``name`` of ``cognition`` to the log at ``path`` (its rates checked
    against ``settings.rates``). A log whose engagement is blank on some rows is fitted by EM
    over the hidden level (``pwdsim.data.hidden``), over the levels annotated, or ``levels``
    (default: all three, or ``sensors``' levels) when none is. ``sensors``: a loaded profile
    whose sensors' columns the log holds, their rows given: EM takes each reading as evidence
    of the level (``pwdsim.data.hidden``). ``estimate``: the log's sensor columns whose rows
    are not known: estimated with the rest, from the annotated turns and the readings
    (``pwdsim.data.readings``). ``SettingsError`` for a bad cognition, prior or sensor name,
    a sensors profile without sensors, or rows to estimate with nothing to name the levels
    (no annotated turn and no rows given); ``LogError`` for a bad log."""
    from pwdsim import __version__
    from pwdsim.data.readings import check_estimated_names
    from pwdsim.profiles.check import check_data
    from pwdsim.profiles.model import check_name
    from pwdsim.profiles.yamlio import parse_yaml
    from pwdsim.sim.exact.solve import solve

    check_name(name)
    if cognition not in COGNITION_LEVELS:
        raise SettingsError(f"--cognition {cognition!r} is not one of "
                            f"{', '.join(COGNITION_LEVELS)}")
    if sensors is not None and not sensors.sensors:
        raise SettingsError(f"--sensors {sensors.name!r} has no sensors section: give the "
                            "profile whose sensors wrote the log's sensor columns")
    given = tuple(sensors.sensors) if sensors is not None else ()
    estimate = tuple(estimate)
    check_estimated_names(estimate, given)
    reader = read_log(path, settings.rates, display, sensors=given + estimate)
    counts = count_rows(reader.rows())
    notes = list(reader.notes)
    if counts.rows == 0:
        raise SettingsError(f"{reader.display}: the log has a header and no rows; nothing to fit")
    if counts.annotated_rows == counts.rows:
        fit = fit_counts(counts, prior, solver)
        fit.sensors = _annotated_sensors(reader, fit.levels, prior, sensors, estimate, notes)
    else:
        fit = _fit_hidden(reader, counts, prior, solver, levels, notes, sensors, estimate)
    if estimate and fit.dynamics is None:
        notes.append("a profile without sessions has no sensors section: the estimated rows "
                     "of " + ", ".join(estimate) + " are in this report only")
    text = profile_text(fit, name=name, cognition=cognition, log=Path(str(path)).name,
                        sha256=reader.sha256,
                        date=date or datetime.datetime.now(datetime.UTC).date(),
                        version=__version__, sessions=counts.sessions or None,
                        sensors=sensors)
    data, positions = parse_yaml(text, f"{name}.yaml")
    report = check_data(data, positions, f"{name}.yaml")
    if report.errors:  # a defect of the fit, never of the log: say so plainly
        raise RuntimeError("the fitted profile does not validate: "
                           + "; ".join(d.format() for d in report.errors))
    return FittedLog(reader.display, fit, report.profile, text, counts, reader.sha256, notes,
                     solve(report.profile, settings))


def _annotated_sensors(reader, levels: tuple[str, ...], prior: float, sensors,
                       estimate: tuple[str, ...], notes: list[str]) -> list:
    """The sensors of a fully annotated log: the given ones' rows, and each estimated one's
    counting estimate (its readings counted at the annotated levels, with the prior)."""
    from pwdsim.data.fit import check_prior
    from pwdsim.data.hidden import annotated_readings, turns_of
    from pwdsim.data.readings import check_readings_levels, estimated_fit, every_turn, given_fits

    out = given_fits(sensors, levels) if sensors is not None else []
    if not estimate:
        return out
    check_prior(prior)
    turns = turns_of(reader.rows())
    names = tuple(sensors.sensors if sensors is not None else ()) + estimate
    check_readings_levels(turns, levels, names, reader.display)
    counted = annotated_readings(turns, levels)
    first = len(names) - len(estimate)
    out += [estimated_fit(n, counted[first + j], prior, every_turn(turns, first + j))
            for j, n in enumerate(estimate)]
    notes.append("the rows of " + ", ".join(estimate) + " counted from the annotated turns "
                 f"(every turn is annotated), with a prior of {prior:g} per reading")
    return out


def _fit_hidden(reader, counts: Counts, prior: float, solver: str,
                levels: tuple[str, ...] | None, notes: list[str], sensors=None,
                estimate: tuple[str, ...] = ()) -> Fit:
    """EM over the hidden engagement (a second pass over the log, held as 3 bytes a turn)."""
    import numpy as np

    from pwdsim.data.fit import check_prior, fit_dynamics, fit_table
    from pwdsim.data.hidden import em, turns_of
    from pwdsim.data.readings import check_readings_levels, estimated_fit, every_turn, given_fits
    from pwdsim.vocab import ENGAGEMENT_LEVELS

    check_prior(prior)
    if prior == 0:
        raise SettingsError("the fit over hidden engagement needs a positive --prior (a level "
                            "no turn is assigned to would have no numbers)")
    turns = turns_of(reader.rows())
    if estimate and not turns.annotated and sensors is None:
        raise SettingsError(
            f"{reader.display}: engagement is blank on every row, so the rows of "
            f"{', '.join(estimate)} cannot be estimated: nothing says which level the fit finds "
            "is the one a reading calls high, medium or low; annotate the engagement of some "
            "turns (a few dozen at each level), or give the rows with --sensors PROFILE")
    fallback = sensors.levels if sensors is not None else ENGAGEMENT_LEVELS
    chosen = turns.annotated or tuple(levels or fallback)
    given = tuple(sensors.sensors) if sensors is not None else ()
    rows = estimated = None
    if sensors is not None:
        missing = [lvl for lvl in chosen if lvl not in sensors.levels]
        if missing:
            raise SettingsError(f"the sensors of {sensors.name!r} have no rows for the "
                                f"{', '.join(missing)} level(s) the log is fitted over")
        notes.append(f"sensor readings taken as evidence of engagement, with the rows of "
                     f"{sensors.name!r}: " + ", ".join(sensors.sensors))
    if given or estimate:
        check_readings_levels(turns, chosen, given + estimate, reader.display)
        n = len(chosen)
        rows = np.array([s.rows(chosen) for s in (sensors.sensors.values() if given else ())]
                        + [np.full((n, n), 1 / n)] * len(estimate))
        estimated = np.array([False] * len(given) + [True] * len(estimate))
    if estimate:
        notes.append("the rows of " + ", ".join(estimate) + " estimated with the rest, from "
                     f"the {counts.annotated_rows:,} annotated rows and the readings, with a "
                     f"prior of {prior:g} per reading; their intervals, like the responses', "
                     "take expected counts as observed")
    result = em(turns, chosen, prior, rows, estimated)
    blank = counts.rows - counts.annotated_rows
    notes.append(
        f"engagement is blank on {blank:,} of {counts.rows:,} rows: fitted by EM over the hidden "
        f"level ({len(result.objective)} iterations"
        + ("" if result.converged else ", not converged") + "). Without annotation the levels "
        "are not identified by the data alone: the engagement-order rule names them, the start "
        "point and (in sessions) engagement's persistence do the rest. Treat the numbers as a "
        "hypothesis; the counts are expected counts, and the intervals, which take them as "
        "observed, are too narrow")
    fit = fit_table(result.responses, chosen, prior, solver)
    fit.solver = "EM, " + (solver if solver != "auto" else "cvxpy or scipy")
    if counts.is_sessions:
        fit.dynamics = fit_dynamics(result.transitions, result.start, chosen, prior,
                                    counts.turns)
    fit.sensors = given_fits(sensors, chosen) if sensors is not None else []
    fit.sensors += [estimated_fit(name, result.readings[len(given) + j], prior,
                                  every_turn(turns, len(given) + j))
                    for j, name in enumerate(estimate)]
    fit.notes.append("hidden")
    return fit


def _number(x: float) -> str:
    return repr(float(round(x, PLACES)))


def _count(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(round(float(x), 6))


def profile_text(fit: Fit, *, name: str, cognition: str, log: str, sha256: str,
                 date: datetime.date, version: str, sessions: int | None = None,
                 sensors=None) -> str:
    """The commented YAML of the fitted profile (see ``pwdsim.profiles.template`` for the
    style): each cell's counts and 95% intervals in a comment beside it, thin cells marked;
    ``sessions``: how many the log holds, recorded for ``pwdsim recommend``."""
    rates = rounded_rates(fit.fitted)
    lines = [
        f"# Fitted by pwdsim {version} from {log} on {date.isoformat()} (docs/data.md).",
        "# Each probability is the order-restricted estimate: the most likely numbers, with a",
        f"# Dirichlet prior of {fit.prior:g} per response, that keep the paper's rules",
        "# (difficulty-order, engagement-order). The comment after each cell gives its",
        "# observations (n) and each probability's 95% credible interval, taken before the",
        f"# constraint; 'thin' marks a cell with fewer than {THIN} observations, whose numbers",
        "# come mostly from the prior and its neighbours.",
        f"name: {name}",
        f"cognition: {cognition}",
        f"description: Fitted from {log}",
        f"source: pwdsim fit {log} (sha256 {sha256[:12]}...)",
        "responses:",
    ]
    for e, level in enumerate(fit.levels):
        lines.append(f"  {level}:")
        for j, difficulty in enumerate(DIFFICULTIES):
            r, i = (float(round(x, PLACES)) for x in rates[e, j, :2])
            none = 1 - Decimal(repr(r)) - Decimal(repr(i))
            pad = " " * (len("difficult") - len(difficulty))
            n = fit.answered[e, j]
            ci = ", ".join(f"{o[:3]} {fit.interval[e, j, k, 0]:.2f}-{fit.interval[e, j, k, 1]:.2f}"
                           for k, o in enumerate(OUTCOMES))
            thin = "  thin" if n < THIN else ""
            lines.append(f"    {difficulty}:{pad} {{relevant: {r!r}, irrelevant: {i!r}, "
                         f"none: {float(none)!r}}}  # n={_count(n)}; 95% {ci}{thin}")
    if fit.dynamics is not None:
        lines += _dynamics_lines(fit, log)
        lines += _sensors_lines(fit, sensors, log)
    lines += [
        "# Where these numbers come from: the log, its checksum, the prior and the counts.",
        "provenance:",
        f"  log: {_quoted(log)}",
        f"  sha256: {sha256}",
        f"  date: {date.isoformat()}",
        f"  pwdsim: {_quoted(version)}",
        f"  prior: {fit.prior!r}",
        *([f"  sessions: {sessions}           # in the log"] if sessions else []),
        *([f"  sensors: {_quoted(sensors.name)}   # the readings' rows, from this profile"]
          if sensors is not None else []),
        "  counts:",
    ]
    for e, level in enumerate(fit.levels):
        lines.append(f"    {level}:")
        for j, difficulty in enumerate(DIFFICULTIES):
            pad = " " * (len("difficult") - len(difficulty))
            cells = ", ".join(f"{o}: {_count(fit.counts[e, j, k])}" for k, o in enumerate(OUTCOMES))
            lines.append(f"      {difficulty}:{pad} {{{cells}}}")
    estimated = [f for f in fit.sensors if f.estimated]
    if estimated and fit.dynamics is not None:
        lines.append("  readings:      # each estimated sensor's readings per level (expected "
                     "counts where engagement was blank)")
        for f in estimated:
            lines.append(f"    {f.name}:")
            for e, level in enumerate(fit.levels):
                pad = " " * (len("medium") - len(level))
                cells = ", ".join(f"{r}: {_count(f.counts[e, k])}"
                                  for k, r in enumerate(fit.levels))
                lines.append(f"      {level}:{pad} {{{cells}}}")
    return "\n".join(lines) + "\n"


def _sensors_lines(fit: Fit, sensors, log: str) -> list[str]:
    """The fitted profile's ``sensors`` section: the given sensors as their profile has them
    (when it has the fit's levels), each estimated one's rows with its counts and intervals in
    a comment as the responses have them; nothing without sensors."""
    from pwdsim.data.fit import _rounded_simplex

    given = sensors is not None and tuple(fit.levels) == tuple(sensors.levels)
    estimated = [f for f in fit.sensors if f.estimated]
    if not given and not estimated:
        return []
    lines = ["# The sensors whose readings the fit used: "
             + "; ".join(([f"{', '.join(sensors.sensors)} as {sensors.name} gives them (not "
                           "fitted)"] if given else [])
                         + ([f"{', '.join(f.name for f in estimated)} estimated from {log}: each "
                             "row the posterior mean of its readings (the same prior per "
                             "reading), n the readings at that level and each probability's "
                             "95% interval"] if estimated else [])) + ".",
             "sensors:"]
    if given:
        from pwdsim.profiles.template import sensors_template

        lines += sensors_template(sensors)[8:]
    for f in estimated:
        lines += [f"  {f.name}:", f"    source: estimated by pwdsim fit from {log}", "    reads:"]
        for e, level in enumerate(fit.levels):
            row = dict(zip(fit.levels, _rounded_simplex(f.rows[e]), strict=True))
            pad = " " * (len("medium") - len(level))
            ci = ", ".join(f"{r[:3]} {f.interval[e, k, 0]:.2f}-{f.interval[e, k, 1]:.2f}"
                           for k, r in enumerate(fit.levels))
            lines.append(f"      {level}:{pad} {_flow(row)}  # n={_count(f.counts[e].sum())}; "
                         f"95% {ci}")
        lines += ["    cost: 0.0            # not in the log: the reward points a reading costs",
                  f"    when: {f.when}   # "
                  + ("read on every turn of the log" if f.when == "every-turn"
                     else "blank on some turns of the log: read when the robot decided to")]
    return lines


def _quoted(text: str) -> str:
    import json

    return json.dumps(text)


def _flow(dist: dict[str, float]) -> str:
    return "{" + ", ".join(f"{k}: {v!r}" for k, v in dist.items()) + "}"


def _dynamics_lines(fit: Fit, log: str) -> list[str]:
    dyn = fit.dynamics
    t = dyn["transitions"]
    lines = [
        "# The sessions: each row the posterior mean of the next engagement (the same prior",
        "# per level), n the turns it was seen after.",
        "dynamics:",
        f"  source: fitted from {log}",
        f"  turns: {dyn['turns']}",
        f"  start: {_flow(dyn['start'])}",
        "  engagement:",
    ]
    for e, level in enumerate(fit.levels):
        lines.append(f"    {level}:")
        for o, row in enumerate(ROWS):
            value = dyn["engagement"][level][row]
            if row == "no_follow_up":
                lines.append(f"      {row}: {_flow(value)}  # n={_count(t[e, o].sum())}")
                continue
            lines.append(f"      {row}:")
            for j, d in enumerate(DIFFICULTIES):
                pad = " " * (len("difficult") - len(d))
                lines.append(f"        {d}:{pad} {_flow(value[d])}  # n={_count(t[e, o, j].sum())}")
    return lines
