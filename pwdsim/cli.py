"""The ``pwdsim`` command line: parse, call the library, render, map errors to exit statuses.

The only module that imports typer. Results go to stdout (``--json`` without markup),
diagnostics and progress to stderr. Exit statuses: 0 success, 1 a problem in the user's
input or files (each reported as one plain line), 2 a usage error (typer's), 130 interrupted.
"""

from __future__ import annotations

import contextlib
import functools
import json
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Any, Callable, Optional

import typer
from rich.console import Console

from pwdsim import __version__
from pwdsim.errors import PwdsimError
from pwdsim.serve.server import DEFAULT_PORT as _SERVE_PORT  # the standard library's alone
from pwdsim.sim.learners import NAMES_TEXT

#: What ``_PlainHelp`` shows for a value whose option names none, by the value's type.
_METAVARS = {"int": "N", "float": "X", "Path": "PATH", "str": "TEXT"}


class _PlainHelp(typer.core.TyperCommand):
    """A command whose help is written as pip's and ruff's is: ``pwdsim train [OPTIONS]
    PROFILE``, ``--seeds N``, not typer's ``{profile}`` and ``<int>``; and whose summary in
    ``pwdsim --help`` is whole (click cuts it at its first period: "Draw the paper's Fig.")."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        for param in self.params:
            bare_type = getattr(param, "bare_type", None)  # typer's name of the value's type
            takes_value = not (getattr(param, "is_flag", False) or getattr(param, "count", False))
            if (param.param_type_name == "option" and takes_value and param.metavar is None
                    and bare_type is not None):
                kind = bare_type().removeprefix("list[").removesuffix("]")
                param.metavar = _METAVARS.get(kind, "VALUE")

    @staticmethod
    def _argument(param: Any, usage: bool) -> str:
        """``PROFILE``; ``[PROFILE]...`` in the usage line for an optional list of them."""
        name = param.metavar or param.name.upper()
        if usage and not param.required:
            name = f"[{name}]"
        return name + ("..." if param.nargs != 1 else "")

    def collect_usage_pieces(self, ctx: Any) -> list[str]:
        pieces = [self.options_metavar] if self.options_metavar else []
        return pieces + [self._argument(p, usage=True) for p in self.get_params(ctx)
                         if p.param_type_name == "argument"]

    def format_options(self, ctx: Any, formatter: Any) -> None:
        sections: dict[str, list[tuple[str, str]]] = {"Arguments": [], "Options": []}
        for param in self.get_params(ctx):
            record = param.get_help_record(ctx)
            if record is None:
                continue
            if param.param_type_name == "argument":
                sections["Arguments"].append((self._argument(param, usage=False), record[1]))
            else:
                sections["Options"].append(record)
        for title, rows in sections.items():
            if rows:
                with formatter.section(title):
                    formatter.write_dl(rows)

    def get_short_help_str(self, limit: int = 45) -> str:
        """``short_help``, else the first paragraph of the help, whole, whatever ``limit``."""
        return " ".join((self.short_help or (self.help or "").split("\n\n")[0]).split())


class _App(typer.Typer):
    """typer's app, each command written with ``_PlainHelp``."""

    def command(self, *args: Any, cls: Any = None, **kwargs: Any) -> Any:
        return super().command(*args, cls=cls or _PlainHelp, **kwargs)


app = _App(
    name="pwdsim",
    help="Simulate a social robot's follow-up questions to people living with dementia, "
    "and learn how often, and how hard, to ask.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)

# Neither console reads markup or emoji codes in what it prints: file names and keys that users
# wrote ("[/x].yaml", ":smile:") are printed as written.
stdout = Console(highlight=False, soft_wrap=False, emoji=False)
stderr = Console(stderr=True, highlight=False, soft_wrap=True, emoji=False)


def _fail(message: str) -> None:
    """One plain line (or several) on stderr; never markup-interpreted."""
    stderr.print(message, markup=False)


def _reports_errors(command: Callable[..., Any]) -> Callable[..., Any]:
    """Map the project's own errors to exit status 1, Ctrl-C to 130, in one place."""

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return command(*args, **kwargs)
        except PwdsimError as exc:
            for line in exc.lines():
                _fail(line)
            raise typer.Exit(1) from None
        except BrokenPipeError:
            raise typer.Exit(1) from None  # the reader of stdout went away: nothing to say to it
        except OSError as exc:
            where = f"{exc.filename}: " if exc.filename else ""
            _fail(f"error: {where}{exc.strerror or exc}")
            raise typer.Exit(1) from None
        except MemoryError:
            _fail("error: not enough memory for this run; lower --seeds or --epochs")
            raise typer.Exit(1) from None
        except KeyboardInterrupt:
            _fail("interrupted")
            raise typer.Exit(130) from None

    return wrapper


def _print_json(document: Any) -> None:
    sys.stdout.write(json.dumps(document, indent=2, allow_nan=False) + "\n")


def _version(value: bool) -> None:
    if value:
        sys.stdout.write(f"pwdsim {__version__}\n")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option("--version", "-V", callback=_version, is_eager=True, help="Print the version and exit."),
    ] = False,
) -> None:
    """pwdsim: simulated robot dialogues for people living with dementia."""


def _default(field: str) -> str:
    """``Default: X.`` for a help text, read from where the defaults are written once
    (``pwdsim.sim.defaults``, which Settings uses too; importing it builds no model)."""
    from pwdsim.sim.defaults import DEFAULTS

    return f"Default: {DEFAULTS[field]}."


JsonOption = Annotated[bool, typer.Option("--json", help="Print a JSON document on stdout instead of tables.")]
ProfileArgument = Annotated[str, typer.Argument(metavar="PROFILE", help="A profile file or a built-in name.")]


@app.command(short_help="Check profiles: every problem, with its file, line and column.")
@_reports_errors
def validate(
    paths: Annotated[
        Optional[list[str]],
        typer.Argument(help="Profile files, folders of *.yaml/*.yml, or built-in names. "
                       "Default: ./users if it exists, else the built-in profiles.",
                       show_default=False),
    ] = None,
    strict: Annotated[bool, typer.Option("--strict", help="Treat warnings as errors.")] = False,
    cohort: Annotated[bool, typer.Option(
        "--cohort", help="The profiles given are one cohort, as the paper's four users are: a lower "
        "cognition answering relevantly more often than a higher one is an error, not a warning "
        "(docs/profiles.md, Cohorts).")] = False,
    all_profiles: Annotated[bool, typer.Option(
        "--all", help="Check every built-in profile too, beside the files given, and compare "
        "them with each other.")] = False,
    as_json: JsonOption = False,
) -> None:
    """Check user profiles: every problem, with its file, line and column."""
    from pwdsim.profiles.builtin import builtin_profiles
    from pwdsim.profiles.check import check_paths
    from pwdsim.report.profiles import validation_json, validation_summary

    if all_profiles:
        paths = [*(paths or []), *builtin_profiles().values()]
    elif not paths:
        paths = ["users"] if Path("users").is_dir() else list(builtin_profiles().values())
    reports = check_paths(paths, cohort=cohort)
    if not reports:
        _fail(f"error: no *.yaml or *.yml files in {', '.join(map(str, paths))}")
        raise typer.Exit(1)
    for report in reports:
        for diagnostic in report.diagnostics:
            if diagnostic.severity != "waived" or not as_json:
                _fail(diagnostic.format())
    if as_json:
        _print_json(validation_json(reports, strict))
    else:
        stdout.print(validation_summary(reports, strict))
    if any(r.status(strict) == "error" for r in reports):
        raise typer.Exit(1)


@app.command()
@_reports_errors
def show(
    profile: ProfileArgument,
    as_json: JsonOption = False,
    as_csv: Annotated[bool, typer.Option(
        "--csv", help="Print the response table as CSV, as pwdsim import reads it.")] = False,
) -> None:
    """Show a profile's response probabilities as the paper prints them."""
    from pwdsim.profiles.check import load_profile
    from pwdsim.report.profiles import profile_json, profile_tables

    loaded = load_profile(profile)
    if as_csv:
        from pwdsim.data.spreadsheet import table_csv

        sys.stdout.write(table_csv(loaded))
        return
    if as_json:
        _print_json(profile_json(loaded))
        return
    for table in profile_tables(loaded):
        stdout.print(table)


@app.command(name="import", short_help="Turn a spreadsheet's response table into a profile.")
@_reports_errors
def import_(
    table: Annotated[Path, typer.Argument(metavar="TABLE", help="A CSV file: columns engagement, "
                                          "difficulty, relevant, irrelevant and optionally none.",
                                          show_default=False)],
    name: Annotated[str, typer.Option("--name", metavar="NAME", help="The profile's name.",
                                      show_default=False)],
    cognition: Annotated[str, typer.Option(
        "--cognition", metavar="LEVEL", help="The person's cognition: unimpaired, mci, moderate "
        "or severe.", show_default=False)],
    out: Annotated[Path, typer.Option("--out", metavar="FILE", help="Where to write the profile.",
                                      show_default=False)],
    force: Annotated[bool, typer.Option("--force", help="Replace the file if it exists.")] = False,
) -> None:
    """Turn a spreadsheet's response table into a commented profile that validates (docs/data.md)."""
    from pwdsim.data.spreadsheet import import_table
    from pwdsim.results.atomic import write_atomic

    imported = import_table(table, name, cognition)
    write_atomic(out, imported.text, overwrite=force)
    for note in imported.notes:
        _fail(f"note: {note}")
    _fail(f"wrote {out}; check it with: pwdsim validate {out}")


@app.command(short_help="Print the JSON Schema of the profile format, for editors.")
@_reports_errors
def schema() -> None:
    """Print the JSON Schema (draft-07) of the profile format, for editors."""
    from pwdsim.profiles.schema import profile_schema_text

    sys.stdout.write(profile_schema_text())


@app.command()
@_reports_errors
def new(
    name: Annotated[str, typer.Argument(metavar="NAME", help="The new profile's name; it is written "
                                        "to NAME.yaml.")],
    base: Annotated[
        Optional[str],
        typer.Option("--from", metavar="PROFILE", help="Start from this profile's numbers (file or "
                     "built-in name). "
                     "Default: the built-in 'moderate'.", show_default=False),
    ] = None,
    out: Annotated[
        Optional[Path],
        typer.Option("--out", metavar="FILE", help="Where to write it. Default: NAME.yaml here.",
                     show_default=False),
    ] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace the file if it exists.")] = False,
    dynamics: Annotated[bool, typer.Option(
        "--dynamics", help="Add a commented dynamics section: sessions of several turns in "
        "which engagement changes (docs/sessions.md). A profile made --from one with sessions "
        "has its section without this.")] = False,
) -> None:
    """Write a commented profile to start from; it validates as written."""
    import re

    from pwdsim.profiles.check import load_profile
    from pwdsim.profiles.template import DEFAULT_BASE, profile_template
    from pwdsim.results.atomic import write_atomic

    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", name):
        _fail(f"error: '{name[:40]}' is not a valid profile name; use letters, digits, '-', '_' "
              "and '.', starting with a letter or digit")
        raise typer.Exit(1)
    target = out or Path(f"{name}.yaml")
    write_atomic(target, profile_template(name, load_profile(base or DEFAULT_BASE),
                                             dynamics=True if dynamics else None),
                 overwrite=force)
    _fail(f"wrote {target}; edit it, then run: pwdsim validate {target}")


# ---- the simulation ---------------------------------------------------------------------------

EngagementOption = Annotated[
    str,
    typer.Option("--engagement", "-e", metavar="LEVEL", help="An engagement level (high, medium, "
                 "low), or 'all' for every level the profile has."),
]
#: How every command that takes learners takes them (``--agents`` is the same option).
AGENTS_GIVEN = "repeat --agent, or give names separated by commas (a,b,c)"
AgentOption = Annotated[
    Optional[list[str]],
    typer.Option("--agent", "--agents", metavar="NAME", help=f"The learner: {NAMES_TEXT} "
                 "(docs/learners.md; q-learning is the paper's, random its baseline). "
                 + _default("agent") + " One only: to run several side by side, use pwdsim "
                 "compare.", show_default=False),
]
SeedsOption = Annotated[
    Optional[int],
    typer.Option("--seeds", metavar="N", help="Independent replicas. " + _default("seeds"),
                 show_default=False),
]
SeedOption = Annotated[
    Optional[int],
    typer.Option("--seed", metavar="N", help="Root seed. " + _default("seed"), show_default=False)
]
ExperimentOption = Annotated[
    Optional[str],
    typer.Option("--experiment", metavar="FILE", help="An experiment file of settings, or a "
                 "built-in experiment's name (paper: the paper's settings); options given here "
                 "override it.", show_default=False),
]
WorkersOption = Annotated[
    Optional[int],
    typer.Option("--workers", metavar="N", help="Processes to run replicas in (1: this "
                 "process only). Default: a thread per core, which needs no start-up.",
                 show_default=False),
]
QuietOption = Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")]
EpochsOption = Annotated[
    Optional[int], typer.Option("--epochs", metavar="N", help="Epochs per replica. "
                                + _default("epochs"), show_default=False)
]
EpisodesOption = Annotated[
    Optional[int],
    typer.Option("--episodes-per-epoch", metavar="N", help="Episodes per epoch. "
                 + _default("episodes_per_epoch"), show_default=False),
]


ObserveOption = Annotated[
    Optional[str],
    typer.Option("--observe", metavar="WHAT", help="Sessions only: what the learner sees, "
                 "'outcome' (the last outcome, engagement hidden) or 'engagement' (the turn and "
                 "the level). " + _default("observe"), show_default=False),
]


def _levels(profile: Any, engagement: str) -> str | None:
    """The library's ``engagement`` argument: None for every level the profile has."""
    return None if engagement == "all" else engagement


OutDirOption = Annotated[
    Optional[Path],
    typer.Option("--out", metavar="DIR", help="A folder to write the result files to: metrics.csv, "
                 "policy.csv, summary.json and run.json (see docs/results.md).", show_default=False),
]
ForceOption = Annotated[bool, typer.Option("--force", help="Replace the files of an existing --out.")]


@contextlib.contextmanager
def _progress(quiet: bool, description: str) -> Iterator[Callable[[int, int], None] | None]:
    """A ``progress(done, total)`` callback drawing one bar on stderr (a terminal only, and not
    with ``--quiet``): replica-epochs done, their rate, time spent and left; else ``None``."""
    if quiet or not stderr.is_terminal:
        yield None
        return
    from rich.progress import Progress

    from pwdsim.report.results import progress_columns

    with Progress(*progress_columns(), console=stderr, transient=True) as bar:
        task = bar.add_task(description, total=None)

        def advance(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield advance


def _argv() -> list[str]:
    return ["pwdsim", *sys.argv[1:]]


def _run(command: str, sources: list[Any], settings: Any, engagement: str, workers: int | None,
         quiet: bool, *, agents: list[str] | None = None, keep_curves: bool = False) -> Any:
    """Train every profile source with every agent under one progress bar: a ``Run``."""
    from pwdsim.sim.run import run_experiment

    names = ", ".join(s.name for s in sources)
    with _progress(quiet, f"{command} {names[:40]}") as progress:
        return run_experiment(sources, settings, agents=agents, engagement=_levels(None, engagement),
                              command=command, argv=_argv(), workers=workers,
                              keep_curves=keep_curves, progress=progress)


def _write_results(out: Path, run: Any, summary: Any, force: bool,
                   extra: dict[str, bytes] | None = None) -> None:
    """Write the run's results folder, and say so on stderr."""
    from pwdsim.results.folder import result_files, write_results

    files = result_files(run, summary, extra)
    write_results(out, files, force=force)
    _fail(f"wrote {out}: {', '.join(files)}; replay it with: pwdsim rerun {out}")


def _train_all(profiles: list[Any], settings: Any, engagement: str, workers: int | None,
               quiet: bool) -> list[Any]:
    """Train every profile, with one progress bar over all of them on stderr (a terminal only)."""
    from pwdsim.sim.run import profile_source

    run = _run("train", [profile_source(p) for p in profiles], settings, engagement, workers, quiet)
    return list(run.results)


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
    the certified best plan with engagement hidden, and the best last-outcome robot."""
    from pwdsim.profiles.check import load_profile
    from pwdsim.report.runs import solution_json, solution_table
    from pwdsim.sim.settings_file import load_settings
    from pwdsim.sim.solve import solve as solve_profile

    settings = load_settings(experiment)
    loaded = load_profile(profile)
    solutions = solve_profile(loaded, settings, _levels(loaded, engagement))
    references = hidden = None
    if loaded.dynamics is not None:
        from pwdsim.report.sessions import session_json, session_view
        from pwdsim.sim.oracle import hidden_references, session_references

        session, references = session_references(loaded, settings)
        hidden = hidden_references(session)
        if export_pomdp is not None:
            from pwdsim.results.atomic import write_atomic
            from pwdsim.sim.belief import cassandra_text

            write_atomic(export_pomdp, cassandra_text(session), overwrite=True)
            _fail(f"wrote {export_pomdp}: the session model in Cassandra's .pomdp format "
                  f"(horizon {session.turns}, in a comment)")
    elif export_pomdp is not None:
        raise typer.BadParameter("--export-pomdp needs a profile with dynamics (sessions)",
                                 param_hint="--export-pomdp")
    if as_json:
        document = solution_json(loaded, solutions)
        if references is not None:
            document["session"] = session_json(session, references, hidden)
        _print_json(document)
        return
    for solution in solutions:
        stdout.print(solution_table(loaded, solution, settings))
    if references is not None:
        stdout.print(session_view(loaded, session, references, hidden))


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
    experiment: ExperimentOption = None,
    as_json: JsonOption = False,
) -> None:
    """The best follow-up per engagement level, and how settled it is: the share of the
    profiles a profile's ranges (or a fitted profile's counts) allow in which it is best,
    and what would settle it (docs/data.md)."""
    from pwdsim.data.recommend import DRAWS, SETTLED_SHARE
    from pwdsim.data.recommend import recommend as recommend_profile
    from pwdsim.profiles.check import load_profile
    from pwdsim.report.recommend import recommendation_json, recommendation_view
    from pwdsim.sim.defaults import DEFAULTS
    from pwdsim.sim.settings_file import load_settings

    settings = load_settings(experiment)
    loaded = load_profile(profile)
    rec = recommend_profile(loaded, settings, _levels(loaded, engagement),
                            draws=DRAWS if draws is None else draws,
                            seed=DEFAULTS["seed"] if seed is None else seed,
                            threshold=SETTLED_SHARE if settled is None else settled)
    if as_json:
        _print_json(recommendation_json(rec))
        return
    stdout.print(recommendation_view(rec))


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
    experiment: ExperimentOption = None,
    workers: WorkersOption = None,
    out: OutDirOption = None,
    force: ForceOption = False,
    quiet: QuietOption = False,
    as_json: JsonOption = False,
) -> None:
    """Train a learner against a simulated user: learned policy, curves, convergence."""
    from pwdsim.report.runs import training_json, training_view
    from pwdsim.results.folder import check_results_folder
    from pwdsim.sim.run import profile_source
    from pwdsim.sim.settings_file import load_settings

    settings = load_settings(
        experiment, agent=_one_agent(agent, "train"), seeds=seeds, seed=seed, epochs=epochs,
        episodes_per_epoch=episodes_per_epoch, epsilon=epsilon, alpha=alpha, observe=observe,
    )
    source = profile_source(profile)
    if out is not None:
        check_results_folder(out, force=force)
    run = _run("train", [source], settings, engagement, workers, quiet, keep_curves=out is not None)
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
    as_json: JsonOption = False,
) -> None:
    """The paper's Table VI: the learned policy per user and engagement level."""
    from pwdsim.report.runs import policy_json, policy_table
    from pwdsim.results.folder import check_results_folder
    from pwdsim.sim.settings_file import load_settings

    names = _profile_names(profiles, all_profiles)
    settings = load_settings(experiment, agent=_one_agent(agent, "table"), seeds=seeds, seed=seed)
    sources = _profile_sources(names)
    loaded = [s.profile for s in sources]
    if out is not None:
        check_results_folder(out, force=force)
    run = _run("table", sources, settings, "all", workers, quiet, keep_curves=out is not None)
    results = list(run.results)
    if as_json:
        _print_json(policy_json(results, loaded))
    else:
        stdout.print(policy_table(results, loaded))
    if out is not None:
        _write_results(out, run, policy_json(results, loaded), force)


def _one_agent(agents: list[str] | None, command: str) -> str | None:
    """The one learner ``train`` and ``table`` take (``None``: the default); a usage error for
    several, pointing to ``compare``, which runs learners side by side."""
    from pwdsim.sim.compare import parse_agents

    chosen = parse_agents(agents, default=())
    if len(chosen) > 1:
        raise typer.BadParameter(
            f"{command} runs one learner, and {len(chosen)} were given; to run them side by "
            f"side, use: pwdsim compare PROFILE --agent {','.join(chosen)}", param_hint="'--agent'")
    return chosen[0] if chosen else None


def _profile_names(profiles: list[str] | None, all_profiles: bool) -> list[str]:
    """The profiles given, and every built-in one with ``--all``; a usage error for none."""
    from pwdsim.profiles.builtin import builtin_profiles

    names = list(profiles or [])
    if all_profiles:
        names += [n for n in builtin_profiles() if n not in names]
    if not names:
        raise typer.BadParameter("give one or more profiles, or --all for the built-in ones",
                                 param_hint="PROFILES")
    return names


def _profile_sources(names: list[str]) -> list[Any]:
    """The profiles, read with their text for the run record, in cognition order."""
    from pwdsim.sim.run import profile_source
    from pwdsim.vocab import COGNITION_LEVELS

    return sorted((profile_source(n) for n in names),
                  key=lambda s: COGNITION_LEVELS.index(s.profile.cognition))


#: The learners ``pwdsim plot`` draws by default: the paper's Fig. 3 shows both.
PLOT_AGENTS = ("q-learning", "random")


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
    from pwdsim.report.figures import (
        figure_bytes,
        learning_curves,
        plot_target,
        require_matplotlib,
    )
    from pwdsim.results.folder import check_results_folder
    from pwdsim.sim.settings_file import load_settings

    require_matplotlib()
    if sweep_dir is not None:
        _plot_sweep(sweep_dir, out, x_axis, y_axis, metric, title, force, bool(profiles or
                                                                             all_profiles))
        return
    if x_axis is not None or y_axis is not None:
        raise typer.BadParameter("--x and --y draw a sweep: give --sweep DIR", param_hint="--x")
    names = _profile_names(profiles, all_profiles)
    from pwdsim.sim.compare import default_agents, parse_agents

    sources = _profile_sources(names)
    everyone = default_agents([s.profile for s in sources])
    chosen = list(parse_agents(agents, default=everyone if compare else PLOT_AGENTS))
    settings = load_settings(experiment, agent=chosen[0], seeds=seeds, seed=seed, epochs=epochs,
                             episodes_per_epoch=episodes_per_epoch)
    to_folder = plot_target(out, force=force) == "folder"
    if to_folder:
        check_results_folder(out, force=force)
    run = _run("plot", sources, settings, engagement, workers, quiet, agents=chosen,
               keep_curves=to_folder)
    if compare:
        from pwdsim.report.figures_compare import compare_figure
        from pwdsim.sim.compare import comparison_of

        figure = compare_figure(comparison_of(run), title=title)
    else:
        figure = learning_curves(run.results, title=title)
    if to_folder:
        from pwdsim.report.runs import training_json

        figures = {f"figure.{fmt}": figure_bytes(figure, fmt) for fmt in ("png", "pdf")}
        _write_results(out, run, {"runs": [training_json(r) for r in run.results]}, force, figures)
    else:
        from pwdsim.report.figures import save_figure

        save_figure(figure, out, overwrite=force)
        _fail(f"wrote {out}")


def _plot_sweep(folder: Path, out: Path, x: str | None, y: str | None, metric: str,
                title: str | None, force: bool, profiles_given: bool) -> None:
    """``pwdsim plot --sweep``: the sweep's figure, written to ``out`` (a figure file)."""
    from pwdsim.report.figures import figure_format, save_figure
    from pwdsim.report.figures_sweep import sweep_figure
    from pwdsim.sweep import read_cells

    if profiles_given:
        raise typer.BadParameter("--sweep draws a sweep's results; give no profiles",
                                 param_hint="--sweep")
    if x is None:
        raise typer.BadParameter("--sweep needs --x AXIS (and --y AXIS for a heatmap)",
                                 param_hint="--x")
    figure_format(out)
    columns, rows = read_cells(folder)
    save_figure(sweep_figure(rows, columns, x=x, y=y, metric=metric, title=title), out,
                overwrite=force)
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
        "--agent", "--agents", metavar="NAME", help=f"The learners to compare: {AGENTS_GIVEN}, "
        "e.g. --agent q-learning,thompson-structured. Default: every learner that runs on the "
        "profiles given (docs/learners.md).",
        show_default=False)] = None,
    engagement: EngagementOption = "all",
    seeds: SeedsOption = None,
    seed: SeedOption = None,
    epochs: EpochsOption = None,
    episodes_per_epoch: EpisodesOption = None,
    observe: ObserveOption = None,
    experiment: ExperimentOption = None,
    workers: WorkersOption = None,
    out: OutDirOption = None,
    force: ForceOption = False,
    quiet: QuietOption = False,
    as_json: JsonOption = False,
) -> None:
    """Compare learners on the same people: correct policy, regret, return, epoch optimal."""
    from pwdsim.report.compare import compare_json, compare_view
    from pwdsim.results.folder import check_results_folder
    from pwdsim.sim.compare import comparison_of, parse_agents
    from pwdsim.sim.settings_file import load_settings

    from pwdsim.sim.compare import default_agents

    names = _profile_names(profiles, all_profiles)
    sources = _profile_sources(names)
    chosen = parse_agents(agents, default=default_agents([s.profile for s in sources]))
    settings = load_settings(experiment, agent=chosen[0], seeds=seeds, seed=seed, epochs=epochs,
                             episodes_per_epoch=episodes_per_epoch, observe=observe)
    if out is not None:
        check_results_folder(out, force=force)
    run = _run("compare", sources, settings, engagement, workers, quiet, agents=list(chosen),
               keep_curves=out is not None)
    comparison = comparison_of(run)
    document = compare_json(comparison)
    if as_json:
        _print_json(document)
    else:
        stdout.print(compare_view(comparison))
    if out is not None:
        _write_results(out, run, document, force)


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
    shown = play_session(loaded, settings, policy)
    if as_json:
        _print_json(play_json(shown))
    else:
        stdout.print(play_table(shown))


@app.command(short_help="Edit profiles in a local web page, checked as you type.")
@_reports_errors
def serve(
    target: Annotated[Optional[str], typer.Argument(
        metavar="PROFILE|FOLDER", help="A profile file to open (its folder is served), or a "
        "folder of profiles. Default: this folder.", show_default=False)] = None,
    port: Annotated[Optional[int], typer.Option(
        "--port", metavar="N", help=f"The port on 127.0.0.1 to listen on. Default: {_SERVE_PORT}.",
        show_default=False)] = None,
    no_browser: Annotated[bool, typer.Option(
        "--no-browser", help="Print the address only; do not open a browser.")] = False,
) -> None:
    """Open a local web page to edit profiles, see every problem as you type, and see what the
    robot would do; only this computer can reach it (docs/serve.md). Ctrl-C stops it."""
    from pwdsim.serve import require

    require()
    from pwdsim.serve.server import serve as serve_page

    def ready(url: str) -> None:
        _fail(f"pwdsim serve: open {url}\n(only this computer can reach it; Ctrl-C stops it)")
        if not no_browser:
            import webbrowser

            webbrowser.open(url)

    try:
        serve_page(target, _SERVE_PORT if port is None else port, on_ready=ready)
    except KeyboardInterrupt:
        _fail("stopped; run pwdsim serve again to go on (saved profiles are on disk)")
        raise typer.Exit(130) from None


# ---- data: logs and fitted profiles -------------------------------------------------------------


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
        "(sessions only), or an action such as '[1.0, M]'. Default: random.",
        show_default=False)] = None,
    agent: AgentOption = None,
    seed: SeedOption = None,
    trained_for: Annotated[Optional[int], typer.Option(
        "--trained-for", metavar="EPOCHS", help="Epochs the --agent trains first. "
        + _default("epochs"), show_default=False)] = None,
    experiment: ExperimentOption = None,
    force: Annotated[bool, typer.Option("--force", help="Replace the file if it exists.")] = False,
) -> None:
    """Write a session log simulated from a profile, for testing a fit or planning a study."""
    from pwdsim.data.logs import log_format
    from pwdsim.data.simulate import DEFAULT_POLICY, simulated_log
    from pwdsim.profiles.check import load_profile
    from pwdsim.report.fit import simulate_text
    from pwdsim.results.atomic import write_atomic
    from pwdsim.sim.settings_file import load_settings

    if agent is not None and policy is not None:
        raise typer.BadParameter("give --agent or --policy, not both", param_hint="--policy")
    settings = load_settings(experiment, agent=_one_agent(agent, "simulate"), seed=seed,
                             epochs=trained_for)
    loaded = load_profile(profile)
    if out.exists() and not force:  # before simulating, so that a long run is not wasted
        raise typer.BadParameter(f"{out} already exists; choose another name, or pass --force",
                                 param_hint="--out")
    text, rows = simulated_log(loaded, settings, sessions, policy, agent is not None,
                               log_format(out))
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
    experiment: ExperimentOption = None,
    force: Annotated[bool, typer.Option("--force", help="Replace the file if it exists.")] = False,
    as_json: JsonOption = False,
) -> None:
    """Fit a profile to a session log, keeping the paper's rules; report what moved."""
    import re

    from pwdsim.data.fit import DEFAULT_PRIOR
    from pwdsim.data.fitted import fit_log
    from pwdsim.report.fit import fit_json, fit_view
    from pwdsim.results.atomic import write_atomic
    from pwdsim.sim.settings_file import load_settings

    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", name):
        raise typer.BadParameter(f"'{name[:40]}' is not a valid profile name; use letters, "
                                 "digits, '-', '_' and '.'", param_hint="--name")
    if out.exists() and not force:
        raise typer.BadParameter(f"{out} already exists; choose another name, or pass --force",
                                 param_hint="--out")
    settings = load_settings(experiment)
    result = fit_log(log, name=name, cognition=cognition, settings=settings,
                     prior=DEFAULT_PRIOR if prior is None else prior, display=str(log))
    write_atomic(out, result.text, overwrite=force)
    if as_json:
        _print_json(fit_json(result, str(out)))
    else:
        stdout.print(fit_view(result))
    _fail(f"wrote {out}; check it with: pwdsim validate {out}")


# ---- sweeps ------------------------------------------------------------------------------

#: Seconds between the progress lines a sweep writes when stderr is not a terminal (a log).
SWEEP_LOG_SECONDS = 30.0


@contextlib.contextmanager
def _sweep_progress(quiet: bool) -> Iterator[Callable[[int, int, int, float], None] | None]:
    """A sweep's ``progress(done, total, failed, seconds)``: a bar on a terminal; else a line
    every ``SWEEP_LOG_SECONDS`` and one at the end (cells done / total, rate, time left)."""
    from pwdsim.report.sweeps import progress_text

    if quiet:
        yield None
        return
    first: list[int] = []
    if stderr.is_terminal:
        from rich.progress import BarColumn, Progress, TextColumn

        with Progress(BarColumn(), TextColumn("{task.description}"), console=stderr,
                      transient=True) as bar:
            task = bar.add_task("sweep", total=None)

            def draw(done: int, total: int, failed: int, seconds: float) -> None:
                first.append(done) if not first else None
                bar.update(task, completed=done, total=total,
                           description=progress_text(done, total, failed, seconds,
                                                     ran=done - first[0]))

            yield draw
        return
    import time

    last = [time.monotonic()]

    def log(done: int, total: int, failed: int, seconds: float) -> None:
        first.append(done) if not first else None
        now = time.monotonic()
        if done == total or now - last[0] >= SWEEP_LOG_SECONDS:
            last[0] = now
            _fail(progress_text(done, total, failed, seconds, ran=done - first[0]))

    yield log


@app.command(short_help="Run many experiments from a sweep file, here or on Dask.")
@_reports_errors
def sweep(
    sweep_file: Annotated[Path, typer.Argument(metavar="SWEEP.yaml", help="The sweep file: its "
                                               "axes or cells (docs/sweeps.md).")],
    out: Annotated[Optional[Path], typer.Option(
        "--out", metavar="DIR", help="The results folder: sweep.yaml, run.json, cells.csv. "
        "Default: the sweep file's name, in the current folder.", show_default=False)] = None,
    resume: Annotated[bool, typer.Option(
        "--resume", help="Go on with the sweep in --out: skip the cells it has finished.")] = False,
    executor: Annotated[str, typer.Option(
        "--executor", metavar="NAME", help="Where cells run: local (processes on this machine) "
        "or dask (Dask distributed: a cluster started here, or --scheduler's).")] = "local",
    scheduler: Annotated[Optional[str], typer.Option(
        "--scheduler", metavar="ADDRESS", help="With --executor dask: the scheduler of an "
        "existing cluster, such as tcp://host:8786.", show_default=False)] = None,
    workers: Annotated[Optional[int], typer.Option(
        "--workers", metavar="N", help="Processes (local) or Dask workers started here. "
        "Default: the machine's cores.", show_default=False)] = None,
    yes: Annotated[bool, typer.Option(
        "--yes", help="Run a sweep of more than 1,000 cells without asking.")] = False,
    quiet: QuietOption = False,
    as_json: JsonOption = False,
) -> None:
    """Run a sweep of experiments: a grid of profiles, learners and settings, resumable."""
    from pwdsim.report.sweeps import sweep_json, sweep_view
    from pwdsim.sweep import load_sweep, run_sweep

    folder = out if out is not None else Path(sweep_file.stem)
    loaded = load_sweep(sweep_file, confirm=yes)
    try:
        with _sweep_progress(quiet) as progress:
            result = run_sweep(loaded, folder, resume=resume, executor=executor, workers=workers,
                               scheduler=scheduler, progress=progress, argv=_argv())
    except KeyboardInterrupt:
        _fail(f"interrupted; the finished cells are in {folder}/cells.csv; go on with: pwdsim "
              f"sweep {sweep_file} --out {folder} --resume")
        raise typer.Exit(130) from None
    document = (result.rows, result.columns, result.counts)
    extra = {"folder": result.folder, "ran": result.ran, "kept": result.kept}
    if as_json:
        _print_json(sweep_json(*document, **extra))
    else:
        stdout.print(sweep_view(*document, **extra))


def main() -> None:
    """Console-script entry point."""
    app()
