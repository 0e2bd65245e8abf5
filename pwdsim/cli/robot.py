"""The robot's face on the command line: ``export`` (a strategy as a policy file), ``robot``
(the JSON-lines bridge a robot's software drives), ``talk`` (the rehearsal in a terminal)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from pwdsim.cli.app import (
    AgentOption,
    EpisodesOption,
    ExperimentOption,
    ObserveOption,
    SeedOption,
    _default,
    _fail,
    _one_agent,
    _reports_errors,
    app,
    stdout,
)

PolicyArgument = Annotated[str, typer.Argument(metavar="POLICY", help="A policy file "
                                               "(NAME.policy.json, from pwdsim export).")]
QuestionsOption = Annotated[Optional[list[str]], typer.Option(
    "--questions", metavar="FILE", help="A question bank (questions.yaml; 'general' is the "
    "bank shipped with pwdsim); repeat for several, such as a person's own topics.",
    show_default=False)]
LogOption = Annotated[Optional[Path], typer.Option(
    "--log", metavar="FILE", help="The session log to append each turn to: .csv, or .jsonl "
    "(docs/logs.md).", show_default=False)]
RobotSeedOption = Annotated[int, typer.Option(
    "--seed", metavar="S", help="The seed of the robot's draws (exploration, whether it follows "
    "up, which question).")]


@app.command(short_help="Write a strategy as a policy file a robot loads.")
@_reports_errors
def export(
    profile: Annotated[str, typer.Argument(metavar="PROFILE", help="A profile with sessions "
                                           "(file or built-in name).")],
    out: Annotated[Path, typer.Option("--out", metavar="FILE", help="The policy file to write "
                                      "(NAME.policy.json).", show_default=False)],
    policy: Annotated[Optional[str], typer.Option(
        "--policy", metavar="POLICY", help="oracle (the best plan, seeing engagement: needs a "
        "sensor), myopic (the one-step optimum at the level seen: needs a sensor), belief (the "
        "best plan on a belief, for a blind robot), last-outcome (the best on the last outcome "
        "alone), or an action such as '[1.0, M]'.", show_default=False)] = None,
    agent: AgentOption = None,
    explore: Annotated[float, typer.Option(
        "--explore", metavar="E", help="Exploration written in the file: with probability E the "
        "robot picks an action at random, so each keeps probability E / 12 at least.")] = 0.0,
    policy_id: Annotated[Optional[str], typer.Option(
        "--id", metavar="ID", help="The policy's id in logs. Default: PROFILE-POLICY.",
        show_default=False)] = None,
    seed: SeedOption = None,
    trained_for: Annotated[Optional[int], typer.Option(
        "--trained-for", metavar="EPOCHS", help="Epochs the --agent trains (replica 0 of "
        "`pwdsim train` with the same seed; its greedy policy is exported). "
        + _default("epochs"), show_default=False)] = None,
    episodes_per_epoch: EpisodesOption = None,
    observe: ObserveOption = None,
    experiment: ExperimentOption = None,
    force: Annotated[bool, typer.Option("--force", help="Replace the file if it exists.")] = False,
) -> None:
    """Write a strategy as a policy file a robot loads (docs/robot.md), with its exact value."""
    from pwdsim.policy.export import exported
    from pwdsim.report.robot import exported_text
    from pwdsim.results.atomic import write_atomic
    from pwdsim.sim.settings_file import load_settings

    if (agent is None) == (policy is None):
        raise typer.BadParameter("give --policy or --agent (one of them)", param_hint="--policy")
    if out.exists() and not force:
        raise typer.BadParameter(f"{out} already exists; choose another name, or pass --force",
                                 param_hint="--out")
    agent_name = _one_agent(agent, "export")
    settings = load_settings(experiment, agent=agent_name, seed=seed, epochs=trained_for,
                             episodes_per_epoch=episodes_per_epoch, observe=observe)
    text, loaded, value, name = exported(profile, settings, policy, agent=agent_name,
                                         explore=explore, policy_id=policy_id)
    write_atomic(out, text, overwrite=force)
    _fail(exported_text(out, loaded, value, name))


@app.command(short_help="The bridge: a robot's software drives a policy through a pipe.")
@_reports_errors
def robot(
    policy: PolicyArgument,
    log: LogOption = None,
    questions: QuestionsOption = None,
    seed: RobotSeedOption = 0,
    sensor: Annotated[Optional[list[str]], typer.Option(
        "--sensor", metavar="NAME", help="A reading the robot sends each turn (repeat for "
        "several); the bridge then waits for each turn's readings.", show_default=False)] = None,
    blind: Annotated[bool, typer.Option(
        "--blind", help="The robot has no sensor: a policy that needs one is refused.")] = False,
    fsync: Annotated[bool, typer.Option(
        "--fsync", help="Force each turn to the disk before answering, so that a power cut "
        "loses no recorded turn (about 5 ms a turn).")] = False,
) -> None:
    """Run the bridge: one JSON object a line on stdin, the robot's actions on stdout."""
    from pwdsim.robot.bridge import run_bridge
    from pwdsim.robot.runtime import Robot

    sensors = () if blind else (tuple(sensor) if sensor else None)
    loaded = Robot.load(policy, seed=seed, log=log, questions=questions, sensors=sensors,
                        fsync=fsync)
    for note in loaded.notes:
        _fail(f"note: {note}")
    run_bridge(loaded, sys.stdin, sys.stdout)


@app.command(short_help="Rehearse a policy in the terminal: you play the person.")
@_reports_errors
def talk(
    policy: PolicyArgument,
    questions: QuestionsOption = None,
    profile: Annotated[Optional[str], typer.Option(
        "--profile", metavar="PROFILE", help="Show beside each turn how this profile's simulated "
        "person would answer.", show_default=False)] = None,
    log: LogOption = None,
    seed: RobotSeedOption = 0,
) -> None:
    """Rehearse a policy: type what the person does (r, i, n, Enter), see what the robot asks."""
    from pwdsim.robot.runtime import Robot
    from pwdsim.robot.talk import rehearse

    loaded = Robot.load(policy, seed=seed, log=log, questions=questions or ["general"])
    person = None
    if profile is not None:
        from pwdsim.policy.exact import policy_settings
        from pwdsim.policy.play import SimulatedPerson
        from pwdsim.profiles.check import load_profile

        person = SimulatedPerson(load_profile(profile), policy_settings(loaded.policy))

    def read(prompt: str) -> str | None:
        stdout.print(prompt, end="", markup=False)
        line = sys.stdin.readline()
        if not line:
            stdout.print()
            return None
        if not sys.stdin.isatty():
            stdout.print(line.rstrip("\n"), markup=False)
        return line

    try:
        rehearse(loaded, stdout.print, read, person)
    finally:
        loaded.close()


def validate_policies(paths: list[str], as_json: bool) -> bool:
    """``pwdsim validate POLICY...``: each file checked; whether any failed."""
    from pwdsim.cli.app import _print_json
    from pwdsim.errors import PolicyError
    from pwdsim.policy.format import load_policy
    from pwdsim.report.robot import validated_text

    failed, results = False, []
    for path in paths:
        try:
            policy = load_policy(path)
        except PolicyError as exc:
            failed = True
            for line in exc.lines():
                _fail(line)
            results.append({"path": str(path), "status": "error", "problems": exc.lines()})
            continue
        results.append({"path": str(path), "status": "ok", "ref": policy.ref})
        if not as_json:
            sys.stdout.write(validated_text(policy) + "\n")
    if as_json:
        _print_json({"policies": results})
    return failed


def show_policy(path: str, profile: str | None, as_json: bool) -> None:
    """``pwdsim show POLICY [--profile PROFILE]``."""
    from pwdsim.cli.app import _print_json
    from pwdsim.policy.format import load_policy
    from pwdsim.report.robot import policy_json, policy_view

    policy = load_policy(path)
    value = name = None
    if profile is not None:
        from pwdsim.policy.exact import exact_value
        from pwdsim.profiles.check import load_profile

        loaded = load_profile(profile)
        value, name = exact_value(policy, loaded), loaded.name
    if as_json:
        _print_json(policy_json(policy, value, name or ""))
    else:
        stdout.print(policy_view(policy, value, name or ""))
