"""Commands that train and solve: solve, train, table, plot, rerun, compare."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from pwdsim.cli.app import (
    AGENTS_GIVEN,
    PLOT_AGENTS,
    AdviceOption,
    AgentOption,
    EngagementOption,
    EpisodesOption,
    EpochsOption,
    ExperimentOption,
    ForceOption,
    JsonOption,
    ObserveOption,
    OutDirOption,
    ProfileArgument,
    QuietOption,
    SeedOption,
    SeedsOption,
    WorkersOption,
    YesOption,
    _confirmed,
    _default,
    _fail,
    _levels,
    _one_agent,
    _print_json,
    _profile_names,
    _profile_sources,
    _progress,
    _reports_errors,
    _run,
    _write_results,
    app,
    stdout,
)
from pwdsim.sim.learners import NAMES_TEXT


@app.command(short_help="The exact optimum: Q*(Question, a) of every action.")
@_reports_errors
def solve(
    profile: ProfileArgument,
    engagement: EngagementOption = "all",
    experiment: ExperimentOption = None,
    export_pomdp: Annotated[Optional[Path], typer.Option(
        "--export-pomdp", metavar="FILE", help="Sessions only: also write the session model in "
        "Cassandra's .pomdp format, to cross-check with outside solvers.",
        show_default=False)] = None,
    as_json: JsonOption = False,
) -> None:
    """The exact optimum: Q*(Question, a) of every action; for sessions, the oracle's plan,
    the certified best plan with engagement hidden, and the best last-outcome robot; with
    sensors, what each sensor is worth."""
    from pwdsim.profiles.check import load_profile
    from pwdsim.report.optimum import optimum_json, optimum_view
    from pwdsim.sim.exact.optimum import optimum
    from pwdsim.sim.settings_file import load_settings

    settings = load_settings(experiment)
    loaded = load_profile(profile)
    if export_pomdp is not None and loaded.dynamics is None:
        raise typer.BadParameter("--export-pomdp needs a profile with dynamics (sessions)",
                                 param_hint="--export-pomdp")
    solved = optimum(loaded, settings, _levels(loaded, engagement))
    if export_pomdp is not None:
        from pwdsim.results.atomic import write_atomic

        write_atomic(export_pomdp, solved.cassandra_text(), overwrite=True)
        _fail(f"wrote {export_pomdp}: the session model in Cassandra's .pomdp format "
              f"(horizon {solved.session.turns}, in a comment)")
    if as_json:
        _print_json(optimum_json(solved))
    else:
        stdout.print(optimum_view(solved, settings))


@app.command(short_help="Train a learner on a simulated user: policy, curves, convergence.")
@_reports_errors
def train(
    profile: ProfileArgument,
    engagement: EngagementOption = "all",
    agent: AgentOption = None,
    seeds: SeedsOption = None,
    seed: SeedOption = None,
    epochs: EpochsOption = None,
    episodes_per_epoch: EpisodesOption = None,
    epsilon: Annotated[Optional[float], typer.Option(
        "--epsilon", metavar="X", help="Exploration rate of epsilon-greedy, in [0, 1]. "
        + _default("epsilon"),
        show_default=False)] = None,
    alpha: Annotated[Optional[float], typer.Option(
        "--alpha", metavar="X", help="Learning rate, in (0, 1]. " + _default("alpha"),
        show_default=False)] = None,
    observe: ObserveOption = None,
    advice: AdviceOption = None,
    experiment: ExperimentOption = None,
    workers: WorkersOption = None,
    out: OutDirOption = None,
    force: ForceOption = False,
    quiet: QuietOption = False,
    yes: YesOption = False,
    as_json: JsonOption = False,
) -> None:
    """Train a learner against a simulated user: learned policy, curves, convergence."""
    from pwdsim.report.runs import training_json, training_view
    from pwdsim.sim.run import profile_source
    from pwdsim.sim.settings_file import load_settings, parse_advice

    settings = load_settings(
        experiment, agent=_one_agent(agent, "train"), seeds=seeds, seed=seed, epochs=epochs,
        episodes_per_epoch=episodes_per_epoch, epsilon=epsilon, alpha=alpha, observe=observe,
        advice=parse_advice(advice),
    )
    source = profile_source(profile)
    if out is not None:
        from pwdsim.results.folder import check_results_folder  # only with --out: start-up

        check_results_folder(out, force=force)
    run = _run("train", [source], settings, engagement, workers, quiet, keep_curves=out is not None,
               confirm=_confirmed(yes, experiment))
    (result,) = run.results
    if as_json:
        _print_json(training_json(result))
    else:
        stdout.print(training_view(result))
    if out is not None:
        _write_results(out, run, training_json(result), force)


@app.command(short_help="The paper's Table VI: the policy learned per user and level.")
@_reports_errors
def table(
    profiles: Annotated[
        Optional[list[str]],
        typer.Argument(metavar="PROFILE", help="Profile files or built-in names, shown in "
                       "cognition order.", show_default=False),
    ] = None,
    all_profiles: Annotated[bool, typer.Option("--all", help="Every built-in profile.")] = False,
    agent: AgentOption = None,
    seeds: SeedsOption = None,
    seed: SeedOption = None,
    experiment: ExperimentOption = None,
    workers: WorkersOption = None,
    out: OutDirOption = None,
    force: ForceOption = False,
    quiet: QuietOption = False,
    yes: YesOption = False,
    as_json: JsonOption = False,
) -> None:
    """The paper's Table VI: the learned policy per user and engagement level."""
    from pwdsim.report.runs import policy_json, policy_table
    from pwdsim.sim.settings_file import load_settings

    names = _profile_names(profiles, all_profiles)
    settings = load_settings(experiment, agent=_one_agent(agent, "table"), seeds=seeds, seed=seed)
    sources = _profile_sources(names)
    loaded = [s.profile for s in sources]
    if out is not None:
        from pwdsim.results.folder import check_results_folder  # only with --out: start-up

        check_results_folder(out, force=force)
    run = _run("table", sources, settings, "all", workers, quiet, keep_curves=out is not None,
               confirm=_confirmed(yes, experiment))
    results = list(run.results)
    if as_json:
        _print_json(policy_json(results, loaded))
    else:
        stdout.print(policy_table(results, loaded))
    if out is not None:
        _write_results(out, run, policy_json(results, loaded), force)


@app.command(short_help="Draw the paper's Fig. 3: learning curves with 95% bands.")
@_reports_errors
def plot(
    profiles: Annotated[
        Optional[list[str]],
        typer.Argument(metavar="PROFILE", help="Profile files or built-in names, one colour each, "
                       "in cognition order.", show_default=False),
    ] = None,
    out: Annotated[Path, typer.Option(
        "--out", metavar="PATH", help="The figure: a .png, .svg or .pdf file; or a folder (a name "
        "without one of "
        "those extensions) to hold figure.png, figure.pdf and the result files.",
        show_default=False)] = ...,  # type: ignore[assignment]
    all_profiles: Annotated[bool, typer.Option("--all", help="Every built-in profile.")] = False,
    agents: Annotated[Optional[list[str]], typer.Option(
        "--agent", "--agents", metavar="NAME", help=f"The learners to draw, one line style each "
        f"(solid, dashed, ...): {AGENTS_GIVEN}. Default: q-learning and random; with --compare, "
        "every learner.", show_default=False)] = None,
    engagement: EngagementOption = "all",
    seeds: SeedsOption = None,
    seed: SeedOption = None,
    epochs: EpochsOption = None,
    episodes_per_epoch: EpisodesOption = None,
    experiment: ExperimentOption = None,
    title: Annotated[Optional[str], typer.Option(
        "--title", metavar="TEXT", help="The figure's title. Default: the users, learners and "
        "settings.",
        show_default=False)] = None,
    workers: WorkersOption = None,
    force: ForceOption = False,
    quiet: QuietOption = False,
    yes: YesOption = False,
    compare: Annotated[bool, typer.Option(
        "--compare", help="Draw learners side by side instead: cumulative regret and correct-policy "
        "rate over epochs, one line per learner (default: every learner).")] = False,
    sweep_dir: Annotated[Optional[Path], typer.Option(
        "--sweep", metavar="DIR", help="Draw a sweep's results folder instead: a heatmap of "
        "--metric over --x and --y, the values written in the cells, or lines over --x alone.",
        show_default=False)] = None,
    x_axis: Annotated[Optional[str], typer.Option(
        "--x", metavar="AXIS", help="With --sweep: the axis across (alpha, learner, ...).",
        show_default=False)] = None,
    y_axis: Annotated[Optional[str], typer.Option(
        "--y", metavar="AXIS", help="With --sweep: the axis up, for a heatmap.",
        show_default=False)] = None,
    metric: Annotated[str, typer.Option(
        "--metric", metavar="NAME", help="With --sweep: the column drawn (correct_rate, "
        "regret_mean, last_return, median_epoch_optimal, ...).")] = "correct_rate",
) -> None:
    """Draw the paper's Fig. 3: learning curves per engagement level, mean and 95% band."""
    from pwdsim.report.figures import require_matplotlib

    require_matplotlib()
    if sweep_dir is not None:
        if profiles or all_profiles:
            raise typer.BadParameter("--sweep draws a sweep's results; give no profiles",
                                     param_hint="--sweep")
        if x_axis is None:
            raise typer.BadParameter("--sweep needs --x AXIS (and --y AXIS for a heatmap)",
                                     param_hint="--x")
        _plot_sweep(sweep_dir, out, x_axis, y_axis, metric, title, force)
        return
    if x_axis is not None or y_axis is not None:
        raise typer.BadParameter("--x and --y draw a sweep: give --sweep DIR", param_hint="--x")
    from pwdsim.report.figures import figure_files, plot_target
    from pwdsim.report.figures_run import run_figure
    from pwdsim.results.folder import check_results_folder
    from pwdsim.sim.compare import default_agents, parse_agents
    from pwdsim.sim.settings_file import load_settings

    sources = _profile_sources(_profile_names(profiles, all_profiles))
    everyone = default_agents([s.profile for s in sources])
    chosen = list(parse_agents(agents, default=everyone if compare else PLOT_AGENTS))
    settings = load_settings(experiment, agent=chosen[0], seeds=seeds, seed=seed, epochs=epochs,
                             episodes_per_epoch=episodes_per_epoch)
    to_folder = plot_target(out, force=force) == "folder"
    if to_folder:
        check_results_folder(out, force=force)
    run = _run("plot", sources, settings, engagement, workers, quiet, agents=chosen,
               keep_curves=to_folder, confirm=_confirmed(yes, experiment))
    figure = run_figure(run, compare=compare, title=title)
    if to_folder:
        from pwdsim.report.runs import training_json

        _write_results(out, run, {"runs": [training_json(r) for r in run.results]}, force,
                       figure_files(figure))
    else:
        _save_figure(figure, out, force)


def _plot_sweep(folder: Path, out: Path, x: str, y: str | None, metric: str,
                title: str | None, force: bool) -> None:
    """``pwdsim plot --sweep``: the sweep's figure, written to ``out`` (a figure file)."""
    from pwdsim.report.figures import figure_format
    from pwdsim.sweep import cells_figure

    figure_format(out)  # a bad --out told before the folder is read
    _save_figure(cells_figure(folder, x=x, y=y, metric=metric, title=title), out, force)


def _save_figure(figure: object, out: Path, force: bool) -> None:
    from pwdsim.report.figures import save_figure

    save_figure(figure, out, overwrite=force)
    _fail(f"wrote {out}")


@app.command(short_help="Replay a saved run; exit 0 if every number is the same.")
@_reports_errors
def rerun(
    folder: Annotated[Path, typer.Argument(metavar="DIR", help="A results folder written by train, "
                                           "table, plot or compare with --out.")],
    workers: WorkersOption = None,
    quiet: QuietOption = False,
    as_json: JsonOption = False,
) -> None:
    """Replay a saved run from its run.json; exit 0 if every number of metrics.csv is identical."""
    from pwdsim.report.results import rerun_json, rerun_view
    from pwdsim.results.rerun import rerun as replay_folder

    with _progress(quiet, f"rerun {str(folder)[:40]}") as progress:
        report = replay_folder(folder, workers=workers, progress=progress, on_note=_fail)
    if as_json:
        _print_json(rerun_json(report))
    else:
        stdout.print(rerun_view(report), soft_wrap=True)  # lines whole, to copy and search
    if not report.identical:
        raise typer.Exit(1)


@app.command(short_help="Compare learners on the same people: policy, regret, return.")
@_reports_errors
def compare(
    profiles: Annotated[
        Optional[list[str]],
        typer.Argument(metavar="PROFILE", help="Profile files or built-in names, in cognition "
                       "order.", show_default=False),
    ] = None,
    all_profiles: Annotated[bool, typer.Option("--all", help="Every built-in profile.")] = False,
    agents: Annotated[Optional[list[str]], typer.Option(
        "--agent", "--agents", metavar="NAME", help=f"The learners to compare, of {NAMES_TEXT}: "
        f"{AGENTS_GIVEN}, e.g. --agent q-learning,thompson-structured. Default: every learner "
        "that runs on the profiles given (docs/learners.md).",
        show_default=False)] = None,
    engagement: EngagementOption = "all",
    seeds: SeedsOption = None,
    seed: SeedOption = None,
    epochs: EpochsOption = None,
    episodes_per_epoch: EpisodesOption = None,
    observe: ObserveOption = None,
    advice: AdviceOption = None,
    experiment: ExperimentOption = None,
    workers: WorkersOption = None,
    out: OutDirOption = None,
    force: ForceOption = False,
    quiet: QuietOption = False,
    yes: YesOption = False,
    as_json: JsonOption = False,
) -> None:
    """Compare learners on the same people: correct policy, regret, return, epoch optimal."""
    from pwdsim.report.compare import compare_json, compare_view
    from pwdsim.sim.compare import comparison_of, default_agents, parse_agents
    from pwdsim.sim.settings_file import load_settings, parse_advice

    names = _profile_names(profiles, all_profiles)
    sources = _profile_sources(names)
    chosen = parse_agents(agents, default=default_agents([s.profile for s in sources]))
    settings = load_settings(experiment, agent=chosen[0], seeds=seeds, seed=seed, epochs=epochs,
                             episodes_per_epoch=episodes_per_epoch, observe=observe,
                             advice=parse_advice(advice))
    if out is not None:
        from pwdsim.results.folder import check_results_folder  # only with --out: start-up

        check_results_folder(out, force=force)
    run = _run("compare", sources, settings, engagement, workers, quiet, agents=list(chosen),
               keep_curves=out is not None, confirm=_confirmed(yes, experiment))
    comparison = comparison_of(run)
    document = compare_json(comparison)
    if as_json:
        _print_json(document)
    else:
        stdout.print(compare_view(comparison))
    if out is not None:
        _write_results(out, run, document, force)
