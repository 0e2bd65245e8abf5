"""``pwdsim session``: one simulated session, turn by turn."""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from pwdsim.cli.app import (
    AgentOption,
    ExperimentOption,
    JsonOption,
    ObserveOption,
    SeedOption,
    YesOption,
    _confirmed,
    _default,
    _one_agent,
    _print_json,
    _reports_errors,
    app,
    stdout,
)


@app.command(short_help="Print one simulated session turn by turn.")
@_reports_errors
def session(
    profile: Annotated[str, typer.Argument(metavar="PROFILE",
                                           help="A profile with dynamics (file or built-in name).")],
    agent: AgentOption = None,
    policy: Annotated[Optional[str], typer.Option(
        "--policy", metavar="POLICY", help="oracle (the best plan, seeing engagement), myopic "
        "(the one-step optimum each turn), belief (the best plan on a belief, engagement "
        "hidden; the belief is shown), or an action such as '[1.0, M]' at every turn. "
        "Default: the trained --agent.", show_default=False)] = None,
    seed: SeedOption = None,
    trained_for: Annotated[Optional[int], typer.Option(
        "--trained-for", metavar="EPOCHS", help="Epochs the --agent trains before the session "
        "shown (replica 0 of `pwdsim train` with the same seed). " + _default("epochs"),
        show_default=False)] = None,
    observe: ObserveOption = None,
    experiment: ExperimentOption = None,
    yes: YesOption = False,
    as_json: JsonOption = False,
) -> None:
    """Print one simulated session turn by turn: engagement, question, response, reward."""
    from pwdsim.profiles.check import load_profile
    from pwdsim.report.sessions import play_json, play_table
    from pwdsim.sim.play import play_session
    from pwdsim.sim.settings_file import load_settings

    if agent is not None and policy is not None:
        raise typer.BadParameter("give --agent or --policy, not both", param_hint="--policy")
    settings = load_settings(experiment, agent=_one_agent(agent, "session"), seed=seed,
                             epochs=trained_for, observe=observe)
    loaded = load_profile(profile)
    shown = play_session(loaded, settings, policy, confirm=_confirmed(yes, experiment))
    if as_json:
        _print_json(play_json(shown))
    else:
        stdout.print(play_table(shown))
