"""Commands on data: simulate a log, fit a profile to it, recommend over uncertain numbers."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from pwdsim.cli.app import (
    AgentOption,
    EngagementOption,
    ExperimentOption,
    JsonOption,
    ProfileArgument,
    SeedOption,
    _default,
    _fail,
    _levels,
    _one_agent,
    _print_json,
    _reports_errors,
    app,
    stdout,
)


@app.command(short_help="The best follow-up, and how settled it is over uncertain numbers.")
@_reports_errors
def recommend(
    profile: ProfileArgument,
    engagement: EngagementOption = "all",
    draws: Annotated[Optional[int], typer.Option(
        "--draws", metavar="N", help="Profiles to draw from the ranges or the fitted counts. "
        + _default("draws"), show_default=False)] = None,
    seed: SeedOption = None,
    settled: Annotated[Optional[float], typer.Option(
        "--settled", metavar="X", help="The share of draws in which the advice must be best to "
        "count as settled. " + _default("settled"), show_default=False)] = None,
    hidden_draws: Annotated[Optional[int], typer.Option(
        "--hidden-draws", metavar="N", help="Sessions: the draws (the first N) on which the "
        "robot that cannot see engagement is solved, about half a second each. Default 10.",
        show_default=False)] = None,
    experiment: ExperimentOption = None,
    as_json: JsonOption = False,
) -> None:
    """The best follow-up per engagement level, and how settled it is: the share of the
    profiles a profile's ranges (or a fitted profile's counts) allow in which it is best,
    and what would settle it (docs/data.md). On a session profile, each drawn profile's
    session solved exactly, with its safety limit's price (docs/sessions.md)."""
    from pwdsim.data.recommend import DRAWS, SETTLED_SHARE
    from pwdsim.data.recommend import recommend as recommend_profile
    from pwdsim.profiles.check import load_profile
    from pwdsim.report.recommend import recommendation_json, recommendation_view
    from pwdsim.sim.defaults import DEFAULTS
    from pwdsim.sim.settings_file import load_settings

    settings = load_settings(experiment)
    loaded = load_profile(profile)
    if loaded.dynamics is not None:  # sessions: each draw solved exactly (docs/data.md)
        from pwdsim.data.recommend_sessions import (
            HIDDEN_DRAWS,
            SESSION_DRAWS,
            recommend_sessions,
        )
        from pwdsim.report.recommend import (
            session_recommendation_json,
            session_recommendation_view,
        )

        found = recommend_sessions(loaded, settings, draws=SESSION_DRAWS if draws is None
                                   else draws, seed=DEFAULTS["seed"] if seed is None else seed,
                                   hidden_draws=HIDDEN_DRAWS if hidden_draws is None
                                   else hidden_draws)
        if as_json:
            _print_json(session_recommendation_json(found))
            return
        stdout.print(session_recommendation_view(
            found, SETTLED_SHARE if settled is None else settled))
        return
    rec = recommend_profile(loaded, settings, _levels(loaded, engagement),
                            draws=DRAWS if draws is None else draws,
                            seed=DEFAULTS["seed"] if seed is None else seed,
                            threshold=SETTLED_SHARE if settled is None else settled)
    if as_json:
        _print_json(recommendation_json(rec))
        return
    stdout.print(recommendation_view(rec))


@app.command(short_help="Write a session log simulated from a profile.")
@_reports_errors
def simulate(
    profile: ProfileArgument,
    sessions: Annotated[int, typer.Option("--sessions", metavar="N", help="Sessions to simulate "
                                          "(one turn each for a one-step profile).",
                                          show_default=False)] = ...,  # type: ignore[assignment]
    out: Annotated[Path, typer.Option(
        "--out", metavar="FILE", help="The log to write: .csv, or .jsonl for JSON Lines "
        "(docs/logs.md).", show_default=False)] = ...,  # type: ignore[assignment]
    policy: Annotated[Optional[str], typer.Option(
        "--policy", metavar="POLICY", help="random (every action equally likely: every cell "
        "observed), optimal (the exact best action at the true engagement), myopic or belief "
        "(sessions only), an action such as '[1.0, M]', or a policy file (NAME.policy.json: "
        "the log gets its policy and propensity columns). Default: random.",
        show_default=False)] = None,
    agent: AgentOption = None,
    seed: SeedOption = None,
    trained_for: Annotated[Optional[int], typer.Option(
        "--trained-for", metavar="EPOCHS", help="Epochs the --agent trains first. "
        + _default("epochs"), show_default=False)] = None,
    blank_engagement: Annotated[bool, typer.Option(
        "--blank-engagement", help="Leave the engagement column blank: an unannotated log, as "
        "a robot in a care home would keep.")] = False,
    annotated: Annotated[Optional[float], typer.Option(
        "--annotated", metavar="SHARE", help="Keep each turn's engagement with this "
        "probability (0.1: about one turn in ten), blank on the others: a log annotated in "
        "part.", show_default=False)] = None,
    experiment: ExperimentOption = None,
    force: Annotated[bool, typer.Option("--force", help="Replace the file if it exists.")] = False,
) -> None:
    """Write a session log simulated from a profile, for testing a fit or planning a study
    (with a column per sensor for a profile with sensors)."""
    from pwdsim.data.logs import log_format
    from pwdsim.data.simulate import DEFAULT_POLICY, simulated_log
    from pwdsim.profiles.check import load_profile
    from pwdsim.report.fit import simulate_text
    from pwdsim.results.atomic import write_atomic
    from pwdsim.sim.settings_file import load_settings

    if agent is not None and policy is not None:
        raise typer.BadParameter("give --agent or --policy, not both", param_hint="--policy")
    if blank_engagement and annotated is not None:
        raise typer.BadParameter("give --blank-engagement or --annotated, not both "
                                 "(--blank-engagement is --annotated 0)",
                                 param_hint="--annotated")
    settings = load_settings(experiment, agent=_one_agent(agent, "simulate"), seed=seed,
                             epochs=trained_for)
    loaded = load_profile(profile)
    if out.exists() and not force:  # before simulating, so that a long run is not wasted
        raise typer.BadParameter(f"{out} already exists; choose another name, or pass --force",
                                 param_hint="--out")
    text, rows = simulated_log(loaded, settings, sessions, policy, agent is not None,
                               log_format(out), engagement=not blank_engagement,
                               annotated=annotated)
    write_atomic(out, text, overwrite=force)
    who = f"{settings.agent} (trained)" if agent is not None else (policy or DEFAULT_POLICY)
    _fail(simulate_text(out, rows, sessions, loaded.name, who))


@app.command(short_help="Fit a profile to a session log: numbers, intervals, what moved.")
@_reports_errors
def fit(
    log: Annotated[Path, typer.Argument(metavar="LOG", help="A session log, .csv or .jsonl "
                                        "(docs/logs.md).")],
    name: Annotated[str, typer.Option("--name", metavar="NAME", help="The fitted profile's name.",
                                      show_default=False)] = ...,  # type: ignore[assignment]
    cognition: Annotated[str, typer.Option(
        "--cognition", metavar="LEVEL", help="The person's cognition: unimpaired, mci, moderate "
        "or severe.", show_default=False)] = ...,  # type: ignore[assignment]
    out: Annotated[Path, typer.Option("--out", metavar="FILE", help="The profile to write "
                                      "(commented YAML; it validates).",
                                      show_default=False)] = ...,  # type: ignore[assignment]
    prior: Annotated[Optional[float], typer.Option(
        "--prior", metavar="X", help="Dirichlet pseudo-count per response. Default: 0.5 "
        "(Jeffreys').", show_default=False)] = None,
    sensors: Annotated[Optional[str], typer.Option(
        "--sensors", metavar="PROFILE", help="A profile with a sensors section: the log's "
        "columns named as its sensors are read, and each reading is evidence of engagement "
        "(its rows given) in the fit over hidden engagement.", show_default=False)] = None,
    estimate_sensors: Annotated[Optional[str], typer.Option(
        "--estimate-sensors", metavar="NAMES", help="The log's columns (comma-separated) that "
        "hold a sensor's readings whose rows are not known: estimated with the rest, from the "
        "annotated turns and the readings, and written in the fitted profile's sensors "
        "section.", show_default=False)] = None,
    experiment: ExperimentOption = None,
    force: Annotated[bool, typer.Option("--force", help="Replace the file if it exists.")] = False,
    as_json: JsonOption = False,
) -> None:
    """Fit a profile to a session log, keeping the paper's rules; report what moved."""
    from pwdsim.data.fit import DEFAULT_PRIOR
    from pwdsim.data.fitted import fit_log
    from pwdsim.report.fit import fit_json, fit_view
    from pwdsim.results.atomic import write_atomic
    from pwdsim.sim.settings_file import load_settings

    if out.exists() and not force:
        raise typer.BadParameter(f"{out} already exists; choose another name, or pass --force",
                                 param_hint="--out")
    settings = load_settings(experiment)
    from pwdsim.profiles.check import load_profile

    result = fit_log(log, name=name, cognition=cognition, settings=settings,
                     prior=DEFAULT_PRIOR if prior is None else prior, display=str(log),
                     sensors=load_profile(sensors) if sensors is not None else None,
                     estimate=tuple(n.strip() for n in (estimate_sensors or "").split(",")
                                    if n.strip()))
    write_atomic(out, result.text, overwrite=force)
    if as_json:
        _print_json(fit_json(result, str(out)))
    else:
        stdout.print(fit_view(result))
    _fail(f"wrote {out}; check it with: pwdsim validate {out}")
