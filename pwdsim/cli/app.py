"""The command line's common parts: the typer app, its help format, the consoles, the
error-to-exit-status mapping (``_reports_errors``) and the options several faces share."""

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
from pwdsim.sim.defaults import WORK_LIMIT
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
    """Map the project's own errors to exit status 1, Ctrl-C to 130, SIGTERM to 143 (after the
    same cleanup as a Ctrl-C's), in one place."""

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from pwdsim.sim.engine.interrupts import Terminated, terminate_as_interrupt

        try:
            with terminate_as_interrupt():  # SIGTERM cleans up as Ctrl-C does
                return command(*args, **kwargs)
        except PwdsimError as exc:
            from pwdsim.profiles.inputs import capped

            for line in capped(exc.lines()):  # the first 20, and how many more
                _fail(line)
            raise typer.Exit(1) from None
        except BrokenPipeError:
            raise typer.Exit(1) from None  # the reader of stdout went away: nothing to say to it
        except OSError as exc:
            where = f"{exc.filename}: " if exc.filename else ""
            _fail(f"error: {where}{exc.strerror or exc}")
            raise typer.Exit(1) from None
        except MemoryError:
            _fail("error: not enough memory for this command (for a training run: lower "
                  "--seeds or --epochs)")
            raise typer.Exit(1) from None
        except Terminated:
            _fail("terminated")
            raise typer.Exit(143) from None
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
         quiet: bool, *, agents: list[str] | None = None, keep_curves: bool = False,
         confirm: bool = False) -> Any:
    """Train every profile source with every agent under one progress bar: a ``Run``.
    ``confirm`` (``--yes``): run it even above ``WORK_LIMIT`` turns."""
    from pwdsim.sim.run import run_experiment

    names = ", ".join(s.name for s in sources)
    with _progress(quiet, f"{command} {names[:40]}") as progress:
        return run_experiment(sources, settings, agents=agents, engagement=_levels(None, engagement),
                              command=command, argv=_argv(), workers=workers,
                              keep_curves=keep_curves, progress=progress, confirm=confirm)


def _confirmed(yes: bool, experiment: Any) -> bool:
    """``--yes``, or ``large_run: true`` in the experiment file."""
    from pwdsim.sim.work import consented

    return yes or consented(experiment)


YesOption = Annotated[bool, typer.Option(
    "--yes", help=f"Run even when the estimate is over {WORK_LIMIT:,} turns (replicas x epochs "
    "x episodes x turns x levels x learners); without it such a run is refused, with the "
    "estimate.")]


def _write_results(out: Path, run: Any, summary: Any, force: bool,
                   extra: dict[str, bytes] | None = None) -> None:
    """Write the run's results folder, and say so on stderr."""
    from pwdsim.results.folder import result_files, write_results

    files = result_files(run, summary, extra)
    write_results(out, files, force=force)
    _fail(f"wrote {out}: {', '.join(files)}; replay it with: pwdsim rerun {out}")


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
